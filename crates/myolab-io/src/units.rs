//! Units in column headers, and conversion to myolab's canonical units.
//!
//! Canonical units: time in s, length in mm, force in N or mN (the file's own scale is
//! kept: N, kN → N; mN, μN → mN), velocity in mm/s. Units are case-sensitive (`mN` is not
//! `MN`).

/// What a unit measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    Time,
    Length,
    Force,
    Velocity,
    /// 0/1 pulse channels (TTL) and other dimensionless signals.
    Dimensionless,
    Voltage,
}

/// A parsed unit: `canonical = factor × value`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    pub quantity: Quantity,
    pub canonical: &'static str,
    pub factor: f64,
}

/// Parse a unit symbol as written in a header (`N`, `mN`, `mm`, `s`, `ms`, `TTL`, …).
pub fn parse_unit(symbol: &str) -> Option<Unit> {
    use Quantity::*;
    let u = |quantity, canonical, factor| {
        Some(Unit {
            quantity,
            canonical,
            factor,
        })
    };
    match symbol.trim() {
        "s" | "sec" => u(Time, "s", 1.0),
        "ms" => u(Time, "s", 1e-3),
        "mm" => u(Length, "mm", 1.0),
        "m" => u(Length, "mm", 1e3),
        "cm" => u(Length, "mm", 10.0),
        "um" | "µm" | "μm" => u(Length, "mm", 1e-3),
        "N" => u(Force, "N", 1.0),
        "kN" => u(Force, "N", 1e3),
        "mN" => u(Force, "mN", 1.0),
        "uN" | "µN" | "μN" => u(Force, "mN", 1e-3),
        "mm/s" | "mm_per_s" => u(Velocity, "mm/s", 1.0),
        "m/s" => u(Velocity, "mm/s", 1e3),
        "TTL" | "1" | "-" => u(Dimensionless, "1", 1.0),
        "V" => u(Voltage, "V", 1.0),
        "mV" => u(Voltage, "V", 1e-3),
        _ => None,
    }
}

/// Split a header into name and unit: `Force (N)` → (`Force`, `N`), `force_mN` →
/// (`force`, `mN`), `time_s` → (`time`, `s`), `F43` → (`F43`, none). A suffix after the
/// last `_` counts as a unit only if [`parse_unit`] knows it.
pub fn split_name_unit(header: &str) -> (String, Option<String>) {
    let h = header.trim();
    if let Some(open) = h.rfind(['(', '[']) {
        let close = if h[open..].starts_with('(') { ')' } else { ']' };
        if h.ends_with(close) {
            return (
                h[..open].trim().to_string(),
                Some(h[open + 1..h.len() - 1].trim().to_string()),
            );
        }
    }
    if let Some(base) = h.strip_suffix("_mm_per_s") {
        return (base.to_string(), Some("mm/s".into()));
    }
    if let Some(i) = h.rfind('_') {
        let suffix = &h[i + 1..];
        if parse_unit(suffix).is_some() && suffix != "1" && suffix != "-" {
            return (h[..i].to_string(), Some(suffix.to_string()));
        }
    }
    (h.to_string(), None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_split_into_name_and_unit() {
        assert_eq!(
            split_name_unit("Force (N)"),
            ("Force".into(), Some("N".into()))
        );
        assert_eq!(
            split_name_unit("force_mN"),
            ("force".into(), Some("mN".into()))
        );
        assert_eq!(
            split_name_unit("Length (mm)"),
            ("Length".into(), Some("mm".into()))
        );
        assert_eq!(split_name_unit("time_s"), ("time".into(), Some("s".into())));
        assert_eq!(
            split_name_unit("velocity_mm_per_s"),
            ("velocity".into(), Some("mm/s".into()))
        );
        assert_eq!(split_name_unit("F43"), ("F43".into(), None));
        assert_eq!(split_name_unit("ce_length"), ("ce_length".into(), None));
    }

    #[test]
    fn units_convert_to_canonical() {
        assert_eq!(parse_unit("m").unwrap().factor, 1e3);
        assert_eq!(parse_unit("uN").unwrap().canonical, "mN");
        assert!(parse_unit("furlong").is_none());
        assert!(parse_unit("MN").is_none());
        // an empty unit is the reader's to interpret (a CSV's `STIM [ ]` is unit-less, a
        // `.ddf` channel without one an unused input)
        assert!(parse_unit(" ").is_none());
        assert_eq!(
            split_name_unit("STIM [ ]"),
            ("STIM".into(), Some("".into()))
        );
    }
}
