//! Muscle properties from OpenSim `.osim` model files, so a user can use the values of an
//! existing model unchanged. A small scanner, not a general XML parser: it finds the muscle
//! element by class and name and reads its property tags (`<name>value</name>`); the
//! properties of a curve object (Millard's `<FiberForceLengthCurve>` …) are read inside that
//! object only, so equal names in different curves do not mix. A property that the file
//! omits takes OpenSim 4.6's default, and its name is listed in `defaulted`.

use crate::IoError;
use myolab_core::model::opensim::degroote::DeGrooteParams;
use myolab_core::model::opensim::millard::MillardParams;
use myolab_core::model::opensim::thelen::ThelenParams;
use std::path::{Path, PathBuf};

/// One muscle read from an `.osim` file.
#[derive(Debug, Clone, PartialEq)]
pub struct OsimMuscle<P> {
    pub name: String,
    pub params: P,
    /// Properties absent from the file, which took OpenSim's defaults.
    pub defaulted: Vec<&'static str>,
}

pub type OsimDeGroote = OsimMuscle<DeGrooteParams>;
pub type OsimThelen = OsimMuscle<ThelenParams>;
pub type OsimMillard = OsimMuscle<MillardParams>;

/// The OpenSim muscle classes myolab implements.
pub const CLASSES: [&str; 3] = [
    "Thelen2003Muscle",
    "Millard2012EquilibriumMuscle",
    "DeGrooteFregly2016Muscle",
];

/// Any of the muscles myolab implements.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyOsimMuscle {
    Thelen(OsimThelen),
    Millard(OsimMillard),
    DeGroote(OsimDeGroote),
}

impl AnyOsimMuscle {
    pub fn name(&self) -> &str {
        match self {
            Self::Thelen(m) => &m.name,
            Self::Millard(m) => &m.name,
            Self::DeGroote(m) => &m.name,
        }
    }
    pub fn class(&self) -> &'static str {
        match self {
            Self::Thelen(_) => CLASSES[0],
            Self::Millard(_) => CLASSES[1],
            Self::DeGroote(_) => CLASSES[2],
        }
    }
    pub fn defaulted(&self) -> &[&'static str] {
        match self {
            Self::Thelen(m) => &m.defaulted,
            Self::Millard(m) => &m.defaulted,
            Self::DeGroote(m) => &m.defaulted,
        }
    }
}

/// The largest `.osim` file read (OpenSim's full-body models are a few MB).
pub const MAX_OSIM_BYTES: u64 = 64 << 20;

fn read(path: &Path) -> Result<String, IoError> {
    crate::input::read_text_bounded(path, MAX_OSIM_BYTES, "an .osim model file")
}

/// Read the DeGrooteFregly2016Muscle `name` (or the only one) of an `.osim` file.
pub fn read_degroote(path: &Path, name: Option<&str>) -> Result<OsimDeGroote, IoError> {
    parse_degroote(path, &read(path)?, name)
}

/// Read the Thelen2003Muscle `name` (or the only one) of an `.osim` file.
pub fn read_thelen(path: &Path, name: Option<&str>) -> Result<OsimThelen, IoError> {
    parse_thelen(path, &read(path)?, name)
}

/// Read the Millard2012EquilibriumMuscle `name` (or the only one) of an `.osim` file.
pub fn read_millard(path: &Path, name: Option<&str>) -> Result<OsimMillard, IoError> {
    parse_millard(path, &read(path)?, name)
}

/// Read the muscle `name` (or the only muscle) of any class myolab implements.
pub fn read_any(path: &Path, name: Option<&str>) -> Result<AnyOsimMuscle, IoError> {
    parse_any(path, &read(path)?, name)
}

pub fn parse_any(path: &Path, text: &str, name: Option<&str>) -> Result<AnyOsimMuscle, IoError> {
    let mut found: Vec<(&'static str, String, usize)> = Vec::new();
    for class in CLASSES {
        for (n, start, _) in elements(path, text, class)? {
            found.push((class, n, start));
        }
    }
    found.sort_by_key(|m| m.2); // in file order
    let pick = match name {
        Some(n) => found.iter().find(|m| m.1 == n),
        None if found.len() == 1 => found.first(),
        None => None,
    };
    let list = || {
        found
            .iter()
            .map(|(c, n, _)| format!("{n} ({c})"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let Some((class, n, _)) = pick else {
        return Err(IoError::Content {
            path: path.into(),
            what: match name {
                Some(n) => format!(
                    "no muscle named `{n}` of a class myolab implements (found: {})",
                    list()
                ),
                None if found.is_empty() => format!(
                    "no muscle of a class myolab implements ({})",
                    CLASSES.join(", ")
                ),
                None => format!("{} muscles: name one ({})", found.len(), list()),
            },
        });
    };
    let n = Some(n.as_str());
    Ok(match *class {
        "Thelen2003Muscle" => AnyOsimMuscle::Thelen(parse_thelen(path, text, n)?),
        "Millard2012EquilibriumMuscle" => AnyOsimMuscle::Millard(parse_millard(path, text, n)?),
        _ => AnyOsimMuscle::DeGroote(parse_degroote(path, text, n)?),
    })
}

/// Name, start and end offsets of every `<class name="…">…</class>` element.
fn elements(path: &Path, text: &str, class: &str) -> Result<Vec<(String, usize, usize)>, IoError> {
    let content = |what: String| IoError::Content {
        path: path.into(),
        what,
    };
    let open_tag = format!("<{class} name=\"");
    let mut found = Vec::new();
    let mut at = 0;
    while let Some(i) = text[at..].find(&open_tag) {
        let start = at + i;
        let name_start = start + open_tag.len();
        let name_end = name_start
            + text[name_start..]
                .find('"')
                .ok_or_else(|| content(format!("unterminated name of a {class}")))?;
        let end = text[name_start..]
            .find(&format!("</{class}>"))
            .map(|e| name_start + e)
            .ok_or_else(|| content(format!("unterminated {class} element")))?;
        found.push((text[name_start..name_end].to_string(), start, end));
        at = end;
    }
    Ok(found)
}

/// One element's text within the file, with its nested objects set aside.
struct Element<'a> {
    path: PathBuf,
    text: &'a str,
    start: usize,
    end: usize,
    /// Ranges (absolute offsets) of nested objects whose properties are not this element's.
    nested: Vec<(usize, usize)>,
    defaulted: Vec<&'static str>,
}

impl<'a> Element<'a> {
    fn find(
        path: &Path,
        text: &'a str,
        class: &'static str,
        name: Option<&str>,
    ) -> Result<(String, Self), IoError> {
        let found = elements(path, text, class)?;
        let names = || {
            found
                .iter()
                .map(|m| m.0.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let content = |what: String| IoError::Content {
            path: path.into(),
            what,
        };
        let (muscle, start, end) =
            match name {
                Some(n) => found.iter().find(|m| m.0 == n).cloned().ok_or_else(|| {
                    content(format!("no {class} named `{n}` (found: {})", names()))
                })?,
                None if found.len() == 1 => found[0].clone(),
                None => {
                    return Err(content(format!(
                        "{} {class} elements: name one ({})",
                        found.len(),
                        names()
                    )))
                }
            };
        let mut e = Self {
            path: path.into(),
            text,
            start,
            end,
            nested: Vec::new(),
            defaulted: Vec::new(),
        };
        e.nested = e.children(&["GeometryPath"]);
        Ok((muscle, e))
    }

    /// Ranges of the first `<tag …>…</tag>` for each tag, within this element.
    fn children(&self, tags: &[&str]) -> Vec<(usize, usize)> {
        let body = &self.text[self.start..self.end];
        tags.iter()
            .filter_map(|t| {
                let open = body
                    .find(&format!("<{t} "))
                    .or_else(|| body.find(&format!("<{t}>")))?;
                let close = body[open..].find(&format!("</{t}>"))? + open;
                Some((self.start + open, self.start + close))
            })
            .collect()
    }

    /// The nested object `<tag …>` as an element of its own (None when absent).
    fn child(&self, tag: &str) -> Option<Element<'a>> {
        let (start, end) = *self.children(&[tag]).first()?;
        Some(Element {
            path: self.path.clone(),
            text: self.text,
            start,
            end,
            nested: Vec::new(),
            defaulted: Vec::new(),
        })
    }

    fn line_of(&self, offset: usize) -> u64 {
        self.text[..offset].matches('\n').count() as u64 + 1
    }

    /// Text and line of this element's own property `prop`.
    fn get(&self, prop: &str) -> Option<(String, u64)> {
        let open = format!("<{prop}>");
        let close = format!("</{prop}>");
        let mut at = self.start;
        while let Some(i) = self.text[at..self.end].find(&open) {
            let i = at + i;
            at = i + open.len();
            if self.nested.iter().any(|&(s, e)| i > s && i < e) {
                continue;
            }
            let v1 = at + self.text[at..self.end].find(&close)?;
            return Some((self.text[at..v1].trim().to_string(), self.line_of(i)));
        }
        None
    }

    fn number(&self, prop: &str, v: String, line: u64) -> Result<f64, IoError> {
        v.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or(IoError::Value {
                path: self.path.clone(),
                line,
                column: 1,
                name: prop.to_string(),
                value: v,
                reason: "not a finite number",
            })
    }

    /// Property `prop`, or `default` (recorded as defaulted) when absent.
    fn num(&mut self, prop: &'static str, default: f64) -> Result<f64, IoError> {
        match self.get(prop) {
            None => {
                self.defaulted.push(prop);
                Ok(default)
            }
            Some((v, line)) => self.number(prop, v, line),
        }
    }

    /// An optional property (OpenSim writes an unset one as absent or as `()`).
    fn opt(&self, prop: &'static str) -> Result<Option<f64>, IoError> {
        match self.get(prop) {
            None => Ok(None),
            Some((v, _)) if v.is_empty() || v == "()" => Ok(None),
            Some((v, line)) => self.number(prop, v, line).map(Some),
        }
    }

    /// Refuse a property myolab does not implement unless it has its neutral value.
    fn require(&self, class: &str, prop: &str, supported: &str) -> Result<(), IoError> {
        let Some((v, line)) = self.get(prop) else {
            return Ok(());
        };
        let same = match (v.parse::<f64>(), supported.parse::<f64>()) {
            (Ok(a), Ok(b)) => a == b,
            _ => v == supported,
        };
        if same {
            return Ok(());
        }
        Err(IoError::Format {
            path: self.path.clone(),
            line,
            message: format!("`{prop}` = {v}: myolab's {class} supports only {supported}"),
        })
    }
}

/// `p.field = e.num("field", p.field)?` for each field: the struct's field names are
/// OpenSim's property names, and the struct's value before is the default.
macro_rules! read_props {
    ($e:expr, $p:expr; $($f:ident),+ $(,)?) => {
        $( $p.$f = $e.num(stringify!($f), $p.$f)?; )+
    };
}

/// The properties every OpenSim `Muscle` has.
macro_rules! read_muscle_props {
    ($e:expr, $p:expr) => {
        read_props!($e, $p; max_isometric_force, optimal_fiber_length, tendon_slack_length,
            pennation_angle_at_optimal, max_contraction_velocity, activation_time_constant,
            deactivation_time_constant)
    };
}

pub fn parse_degroote(
    path: &Path,
    text: &str,
    name: Option<&str>,
) -> Result<OsimDeGroote, IoError> {
    const CLASS: &str = "DeGrooteFregly2016Muscle";
    let (name, mut e) = Element::find(path, text, CLASS, name)?;
    // OpenSim's defaults (Muscle and DeGrooteFregly2016Muscle constructProperties)
    let mut params = DeGrooteParams::default();
    read_muscle_props!(e, params);
    read_props!(e, params; activation_dynamics_smoothing, active_force_width_scale,
        passive_fiber_strain_at_one_norm_force, tendon_strain_at_one_norm_force);
    e.require(CLASS, "fiber_damping", "0")?;
    e.require(CLASS, "ignore_tendon_compliance", "false")?;
    e.require(CLASS, "ignore_passive_fiber_force", "false")?;
    e.require(CLASS, "tendon_compliance_dynamics_mode", "explicit")?;
    Ok(OsimMuscle {
        name,
        params,
        defaulted: e.defaulted,
    })
}

pub fn parse_thelen(path: &Path, text: &str, name: Option<&str>) -> Result<OsimThelen, IoError> {
    const CLASS: &str = "Thelen2003Muscle";
    let (name, mut e) = Element::find(path, text, CLASS, name)?;
    // Muscle's defaults for the geometry, Thelen2003Muscle's for the rest (as OpenSim 4.6
    // reports them: ThelenParams::default)
    let mut params = ThelenParams::default();
    read_muscle_props!(e, params);
    read_props!(e, params; minimum_activation, maximum_pennation_angle, FmaxTendonStrain,
        FmaxMuscleStrain, KshapeActive, KshapePassive, Af, Flen, fv_linear_extrap_threshold);
    e.require(CLASS, "ignore_tendon_compliance", "false")?;
    e.require(CLASS, "ignore_activation_dynamics", "false")?;
    Ok(OsimMuscle {
        name,
        params,
        defaulted: e.defaulted,
    })
}

pub fn parse_millard(path: &Path, text: &str, name: Option<&str>) -> Result<OsimMillard, IoError> {
    const CLASS: &str = "Millard2012EquilibriumMuscle";
    const CURVES: [&str; 4] = [
        "ActiveForceLengthCurve",
        "ForceVelocityCurve",
        "FiberForceLengthCurve",
        "TendonForceLengthCurve",
    ];
    let (name, mut e) = Element::find(path, text, CLASS, name)?;
    e.nested.extend(e.children(&CURVES));
    let mut p = MillardParams::default();
    read_muscle_props!(e, p);
    read_props!(e, p; fiber_damping, minimum_activation, maximum_pennation_angle);
    e.require(CLASS, "ignore_tendon_compliance", "false")?;
    e.require(CLASS, "ignore_activation_dynamics", "false")?;
    let mut defaulted = std::mem::take(&mut e.defaulted);
    // each curve object: absent entirely, or with some of its properties
    let curve = |tag: &'static str| {
        e.child(tag).unwrap_or(Element {
            path: path.into(),
            text,
            start: 0,
            end: 0,
            nested: Vec::new(),
            defaulted: Vec::new(),
        })
    };
    // a name used by two curves is listed with its curve's name
    let qualified = |curve: &'static str, n: &'static str| match (curve, n) {
        ("FiberForceLengthCurve", "strain_at_one_norm_force") => {
            "FiberForceLengthCurve.strain_at_one_norm_force"
        }
        ("TendonForceLengthCurve", "strain_at_one_norm_force") => {
            "TendonForceLengthCurve.strain_at_one_norm_force"
        }
        _ => n,
    };
    let mut c = curve(CURVES[0]);
    read_props!(c, p.ActiveForceLengthCurve; min_norm_active_fiber_length,
        transition_norm_fiber_length, max_norm_active_fiber_length, shallow_ascending_slope,
        minimum_value);
    defaulted.extend(c.defaulted.iter().map(|n| qualified(CURVES[0], n)));
    let mut c = curve(CURVES[1]);
    read_props!(c, p.ForceVelocityCurve; concentric_slope_at_vmax, concentric_slope_near_vmax,
        isometric_slope, eccentric_slope_at_vmax, eccentric_slope_near_vmax,
        max_eccentric_velocity_force_multiplier, concentric_curviness, eccentric_curviness);
    defaulted.extend(c.defaulted.iter().map(|n| qualified(CURVES[1], n)));
    let mut c = curve(CURVES[2]);
    let fp = &mut p.FiberForceLengthCurve;
    read_props!(c, fp; strain_at_zero_force, strain_at_one_norm_force);
    fp.stiffness_at_low_force = c.opt("stiffness_at_low_force")?;
    fp.stiffness_at_one_norm_force = c.opt("stiffness_at_one_norm_force")?;
    fp.curviness = c.opt("curviness")?;
    defaulted.extend(c.defaulted.iter().map(|n| qualified(CURVES[2], n)));
    let mut c = curve(CURVES[3]);
    let t = &mut p.TendonForceLengthCurve;
    read_props!(c, t; strain_at_one_norm_force);
    t.stiffness_at_one_norm_force = c.opt("stiffness_at_one_norm_force")?;
    t.norm_force_at_toe_end = c.opt("norm_force_at_toe_end")?;
    t.curviness = c.opt("curviness")?;
    defaulted.extend(c.defaulted.iter().map(|n| qualified(CURVES[3], n)));
    Ok(OsimMuscle {
        name,
        params: p,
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
        let damped = DOC.replace(
            "<max_isometric_force>",
            "<fiber_damping>0.2</fiber_damping>\n<max_isometric_force>",
        );
        let e = parse_degroote(Path::new("m.osim"), &damped, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.osim:4") && e.contains("fiber_damping"), "{e}");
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

    const MILLARD: &str = "<Model>\n<Millard2012EquilibriumMuscle name=\"vas\">\n<max_isometric_force>3000</max_isometric_force>\n<FiberForceLengthCurve name=\"f\">\n<strain_at_one_norm_force>0.5</strain_at_one_norm_force>\n</FiberForceLengthCurve>\n<TendonForceLengthCurve name=\"t\">\n<strain_at_one_norm_force>0.04</strain_at_one_norm_force>\n<stiffness_at_one_norm_force>40</stiffness_at_one_norm_force>\n<norm_force_at_toe_end>0.5</norm_force_at_toe_end>\n<curviness>0.6</curviness>\n</TendonForceLengthCurve>\n</Millard2012EquilibriumMuscle>\n<Thelen2003Muscle name=\"sol\">\n<Flen>1.8</Flen>\n</Thelen2003Muscle>\n</Model>\n";

    #[test]
    fn reads_each_curve_inside_its_own_object() {
        let m = parse_millard(Path::new("m.osim"), MILLARD, None).unwrap();
        let p = m.params;
        assert_eq!(p.max_isometric_force, 3000.0);
        assert_eq!(p.FiberForceLengthCurve.strain_at_one_norm_force, 0.5);
        assert_eq!(p.FiberForceLengthCurve.curviness, None);
        assert_eq!(p.TendonForceLengthCurve.strain_at_one_norm_force, 0.04);
        assert_eq!(p.TendonForceLengthCurve.curviness, Some(0.6));
        assert!(m.defaulted.contains(&"fiber_damping"));
        assert!(!m
            .defaulted
            .contains(&"TendonForceLengthCurve.strain_at_one_norm_force"));
        myolab_core::model::opensim::millard::Millard::new(p).unwrap();
        // any class, by name
        let any = parse_any(Path::new("m.osim"), MILLARD, Some("sol")).unwrap();
        assert_eq!(any.class(), "Thelen2003Muscle");
        let AnyOsimMuscle::Thelen(t) = any else {
            panic!()
        };
        assert_eq!(t.params.Flen, 1.8);
        let e = parse_any(Path::new("m.osim"), MILLARD, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(
                "2 muscles: name one (vas (Millard2012EquilibriumMuscle), sol (Thelen2003Muscle))"
            ),
            "{e}"
        );
    }
}
