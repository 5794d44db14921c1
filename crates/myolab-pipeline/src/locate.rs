//! Find the line of a key in a TOML document, so that errors found after parsing (a
//! negative time constant, say) can point at the line that set the value.
//!
//! This is a line scanner, not a TOML parser: it follows `[table]` headers and `key = value`
//! lines, which is how experiment files are written. A key set inside an inline table or
//! through a dotted key is reported at its table's header line instead.

/// 1-based line of `key` in table `table` (dotted, e.g. `model.parameters`; "" for the
/// root). A last component that is a number names an element of an array of tables:
/// `predict.2` is the third `[[predict]]`, `fit.parameter.1` the second element of
/// `[[fit.parameter]]` or of an inline `parameter = [ {…}, {…} ]` in `[fit]` (found by its
/// braces, one element a line as plans are written).
pub fn key_line(text: &str, table: &str, key: &str) -> Option<usize> {
    if let Some((base, index)) = table
        .rsplit_once('.')
        .and_then(|(b, i)| Some((b, i.parse::<usize>().ok()?)))
    {
        if let Some(l) = array_key_line(text, base, index, key) {
            return Some(l);
        }
        let (parent, name) = base.rsplit_once('.').unwrap_or(("", base));
        if let Some(start) = plain_key_line(text, parent, name) {
            let mut n = 0;
            for (i, l) in text.lines().enumerate().skip(start - 1) {
                let after = if i + 1 == start {
                    l.split_once('=').map_or("", |x| x.1)
                } else {
                    l
                };
                for _ in after.matches('{') {
                    if n == index {
                        return Some(i + 1);
                    }
                    n += 1;
                }
                if after.contains(']') && !after.contains('[') && i + 1 > start {
                    break;
                }
            }
            return Some(start);
        }
    }
    plain_key_line(text, table, key)
}

/// The line of `key` in the `index`-th `[[base]]` table (its header line if the key is not
/// there), or `None` when there are not that many.
fn array_key_line(text: &str, base: &str, index: usize, key: &str) -> Option<usize> {
    let mut seen = 0usize;
    let mut inside: Option<usize> = None;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            if inside.is_some() {
                return inside;
            }
            let name = line
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim();
            if line.starts_with("[[") && name == base {
                if seen == index {
                    inside = Some(i + 1);
                }
                seen += 1;
            }
            continue;
        }
        if inside.is_some() {
            if let Some((k, _)) = line.split_once('=') {
                if k.trim().trim_matches('"') == key {
                    return Some(i + 1);
                }
            }
        }
    }
    inside
}

fn plain_key_line(text: &str, table: &str, key: &str) -> Option<usize> {
    let mut current = String::new();
    let mut header_line = None;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            let name = line
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim();
            current = name
                .split('.')
                .map(|p| p.trim().trim_matches('"'))
                .collect::<Vec<_>>()
                .join(".");
            if current == table {
                header_line = Some(i + 1);
            }
            continue;
        }
        if current != table {
            continue;
        }
        if let Some((k, _)) = line.split_once('=') {
            if k.trim().trim_matches('"') == key {
                return Some(i + 1);
            }
        }
    }
    header_line
}

/// Sharpen a parse error that serde reports at the start of a table (tagged tables are
/// buffered, so their keys' own spans are lost): for an unknown field, find that key; for a
/// value of the wrong type, find the line holding that value. Returns (line, column, key).
pub fn refine(
    text: &str,
    line: usize,
    col: usize,
    message: &str,
) -> (usize, usize, Option<String>) {
    let quoted = |prefix: &str| -> Option<String> {
        let rest = message.strip_prefix(prefix)?;
        Some(rest.split('`').nth(1)?.to_string())
    };
    let lines: Vec<&str> = text.lines().collect();
    let start = line.saturating_sub(1);
    // the table the error was reported in ends at the next header
    let end = (start + 1..lines.len())
        .find(|&i| lines[i].trim_start().starts_with('['))
        .unwrap_or(lines.len());
    if let Some(key) = quoted("unknown field ") {
        for (i, l) in lines.iter().enumerate().skip(start) {
            if let Some((k, _)) = l.split_once('=') {
                if k.trim() == key {
                    return (i + 1, l.find(k.trim()).unwrap_or(0) + 1, Some(key));
                }
            }
        }
    }
    if let Some(rest) = message.strip_prefix("invalid type: ") {
        // e.g. `string "fast", expected f64`: the value as written in the file
        let value = rest.split(", expected").next().unwrap_or("");
        let needle = value.split_once(' ').map_or(value, |(_, v)| v).trim();
        if !needle.is_empty() {
            for (i, line) in lines.iter().enumerate().take(end).skip(start) {
                if let Some((k, v)) = line.split_once('=') {
                    if v.trim() == needle {
                        return (
                            i + 1,
                            line.find(k.trim()).unwrap_or(0) + 1,
                            Some(k.trim().to_string()),
                        );
                    }
                }
            }
        }
    }
    (line, col, None)
}

#[cfg(test)]
mod tests {
    use super::key_line;

    #[test]
    fn refines_unknown_fields_and_wrong_types() {
        let doc = "[a]\nkind = \"x\"\nrate_hz = \"fast\"\namplitude = 2\n[b]\nrate_hz = \"fast\"\n";
        let (l, _, k) = super::refine(
            doc,
            1,
            1,
            "unknown field `amplitude`, expected `amplitude_mm`",
        );
        assert_eq!((l, k.as_deref()), (4, Some("amplitude")));
        let (l, _, k) = super::refine(doc, 1, 1, "invalid type: string \"fast\", expected f64");
        assert_eq!((l, k.as_deref()), (3, Some("rate_hz")));
    }

    #[test]
    fn finds_keys_in_tables() {
        let doc = "duration_s = 1\n[model]\nkind = \"x\"\n[model.parameters]\nf_max_n = -1\n[activation]\ntau_s = 2\n";
        assert_eq!(key_line(doc, "", "duration_s"), Some(1));
        assert_eq!(key_line(doc, "model.parameters", "f_max_n"), Some(5));
        assert_eq!(key_line(doc, "activation", "tau_s"), Some(7));
        assert_eq!(key_line(doc, "activation", "scaling"), Some(6));
        assert_eq!(key_line(doc, "boundary", "x"), None);
    }

    #[test]
    fn finds_elements_of_arrays_of_tables() {
        let doc = "[fit]\nparameter = [\n  { name = \"a\" },\n  { name = \"b\" },\n]\n[[fit.window]]\ntrial = \"x\"\n[[fit.window]]\ntrial = \"y\"\nevery = 0\n[[predict]]\ntrial = \"z\"\n";
        assert_eq!(key_line(doc, "fit.parameter.0", "name"), Some(3));
        assert_eq!(key_line(doc, "fit.parameter.1", "name"), Some(4));
        assert_eq!(key_line(doc, "fit.window.1", "every"), Some(10));
        assert_eq!(key_line(doc, "fit.window.1", "weight"), Some(8));
        assert_eq!(key_line(doc, "fit.window.0", "trial"), Some(7));
        assert_eq!(key_line(doc, "predict.0", "trial"), Some(12));
    }
}
