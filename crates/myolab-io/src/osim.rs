//! Muscle properties from OpenSim `.osim` model files, so a user can use the values of an
//! existing model unchanged. A small scanner, not a general XML parser: it finds the muscle
//! element by class and name and reads its property tags (`<name>value</name>`).

use crate::IoError;
use myolab_core::model::degroote::DeGrooteParams;
use std::path::Path;

/// A DeGrooteFregly2016Muscle read from an `.osim` file.
#[derive(Debug, Clone, PartialEq)]
pub struct OsimDeGroote {
    pub name: String,
    pub params: DeGrooteParams,
    /// Properties absent from the file, which took OpenSim's defaults.
    pub defaulted: Vec<&'static str>,
}

/// Read the DeGrooteFregly2016Muscle `name` (or the only one) of an `.osim` file.
pub fn read_degroote(path: &Path, name: Option<&str>) -> Result<OsimDeGroote, IoError> {
    let text = std::fs::read_to_string(path).map_err(|e| IoError::io(path, e))?;
    parse_degroote(path, &text, name)
}

pub fn parse_degroote(
    path: &Path,
    text: &str,
    name: Option<&str>,
) -> Result<OsimDeGroote, IoError> {
    const CLASS: &str = "DeGrooteFregly2016Muscle";
    let content = |what: String| IoError::Content {
        path: path.into(),
        what,
    };
    let open_tag = format!("<{CLASS} name=\"");
    let mut found = Vec::new();
    let mut at = 0;
    while let Some(i) = text[at..].find(&open_tag) {
        let start = at + i;
        let name_start = start + open_tag.len();
        let name_end = name_start
            + text[name_start..]
                .find('"')
                .ok_or_else(|| content(format!("unterminated name of a {CLASS}")))?;
        let end = text[name_start..]
            .find(&format!("</{CLASS}>"))
            .map(|e| name_start + e)
            .ok_or_else(|| content(format!("unterminated {CLASS} element")))?;
        found.push((text[name_start..name_end].to_string(), start, end));
        at = end;
    }
    let (muscle, start, end) = match name {
        Some(n) => found.iter().find(|m| m.0 == n).cloned().ok_or_else(|| {
            content(format!(
                "no {CLASS} named `{n}` (found: {})",
                found
                    .iter()
                    .map(|m| m.0.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?,
        None if found.len() == 1 => found[0].clone(),
        None => {
            return Err(content(format!(
                "{} {CLASS} elements: name one ({})",
                found.len(),
                found
                    .iter()
                    .map(|m| m.0.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )))
        }
    };
    let body = &text[start..end];
    let line_of = |offset: usize| text[..start + offset].matches('\n').count() as u64 + 1;
    let get = |prop: &'static str| -> Option<(String, u64)> {
        let open = format!("<{prop}>");
        let i = body.find(&open)?;
        let v0 = i + open.len();
        let v1 = v0 + body[v0..].find(&format!("</{prop}>"))?;
        Some((body[v0..v1].trim().to_string(), line_of(i)))
    };
    let mut defaulted = Vec::new();
    let mut num = |prop: &'static str, default: f64| -> Result<f64, IoError> {
        match get(prop) {
            None => {
                defaulted.push(prop);
                Ok(default)
            }
            Some((v, line)) => {
                v.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or(IoError::Value {
                        path: path.into(),
                        line,
                        column: 1,
                        name: prop.to_string(),
                        value: v,
                        reason: "not a finite number",
                    })
            }
        }
    };
    // OpenSim's defaults (Muscle and DeGrooteFregly2016Muscle constructProperties)
    let params = DeGrooteParams {
        max_isometric_force: num("max_isometric_force", 1000.0)?,
        optimal_fiber_length: num("optimal_fiber_length", 0.1)?,
        tendon_slack_length: num("tendon_slack_length", 0.2)?,
        max_contraction_velocity: num("max_contraction_velocity", 10.0)?,
        activation_time_constant: num("activation_time_constant", 0.015)?,
        deactivation_time_constant: num("deactivation_time_constant", 0.060)?,
        activation_dynamics_smoothing: num("activation_dynamics_smoothing", 0.1)?,
        active_force_width_scale: num("active_force_width_scale", 1.0)?,
        passive_fiber_strain_at_one_norm_force: num("passive_fiber_strain_at_one_norm_force", 0.6)?,
        tendon_strain_at_one_norm_force: num("tendon_strain_at_one_norm_force", 0.049)?,
    };
    // properties myolab's DeGroote does not implement yet must be at their neutral values
    for (prop, neutral) in [("pennation_angle_at_optimal", 0.0), ("fiber_damping", 0.0)] {
        let v = num(prop, neutral)?;
        if v != neutral {
            let line = get(prop).map_or(0, |x| x.1);
            return Err(IoError::Format {
                path: path.into(),
                line,
                message: format!(
                    "`{prop}` = {v}: myolab's DeGrooteFregly2016Muscle supports only {neutral}"
                ),
            });
        }
    }
    for (prop, supported) in [
        ("ignore_tendon_compliance", "false"),
        ("tendon_compliance_dynamics_mode", "explicit"),
    ] {
        if let Some((v, line)) = get(prop) {
            if v != supported {
                return Err(IoError::Format { path: path.into(), line, message: format!("`{prop}` = {v}: myolab's DeGrooteFregly2016Muscle supports only {supported}") });
            }
        }
    }
    defaulted.retain(|p| !matches!(*p, "pennation_angle_at_optimal" | "fiber_damping"));
    Ok(OsimDeGroote {
        name: muscle,
        params,
        defaulted,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "<Model>\n<DeGrooteFregly2016Muscle name=\"m\">\n<GeometryPath name=\"path\"><location>0 0 0</location></GeometryPath>\n<max_isometric_force>500</max_isometric_force>\n<optimal_fiber_length>0.05</optimal_fiber_length>\n</DeGrooteFregly2016Muscle>\n</Model>\n";

    #[test]
    fn reads_properties_and_names_the_defaulted_ones() {
        let m = parse_degroote(Path::new("m.osim"), DOC, None).unwrap();
        assert_eq!(m.name, "m");
        assert_eq!(
            (
                m.params.max_isometric_force,
                m.params.optimal_fiber_length,
                m.params.tendon_slack_length
            ),
            (500.0, 0.05, 0.2)
        );
        assert!(
            m.defaulted.contains(&"tendon_slack_length")
                && !m.defaulted.contains(&"max_isometric_force")
        );
    }

    #[test]
    fn refuses_what_it_cannot_model_and_bad_values() {
        let pennated = DOC.replace(
            "<max_isometric_force>",
            "<pennation_angle_at_optimal>0.2</pennation_angle_at_optimal>\n<max_isometric_force>",
        );
        let e = parse_degroote(Path::new("m.osim"), &pennated, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.osim:4") && e.contains("pennation_angle_at_optimal"),
            "{e}"
        );
        let bad = DOC.replace(">500<", ">lots<");
        let e = parse_degroote(Path::new("m.osim"), &bad, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.osim:4") && e.contains("`lots`"), "{e}");
        assert!(parse_degroote(Path::new("m.osim"), DOC, Some("x"))
            .unwrap_err()
            .to_string()
            .contains("no DeGrooteFregly2016Muscle named `x` (found: m)"));
    }
}
