//! CSV of curves: named columns of equal length, one row per sample (RFC 4180 quoting of
//! header names).

/// `columns`: `(name, values)`; shorter columns leave their cells empty.
pub fn write_curves_csv(columns: &[(&str, &[f64])]) -> String {
    let quote = |s: &str| {
        if s.contains([',', '"', '\n']) {
            format!("\"{}\"", s.replace('"', "\"\""))
        } else {
            s.to_string()
        }
    };
    let mut out = columns
        .iter()
        .map(|(n, _)| quote(n))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    let rows = columns.iter().map(|(_, v)| v.len()).max().unwrap_or(0);
    for r in 0..rows {
        let line: Vec<String> = columns
            .iter()
            .map(|(_, v)| v.get(r).map(|x| format!("{x:?}")).unwrap_or_default())
            .collect();
        out.push_str(&line.join(","));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn writes_header_and_rows() {
        let s = super::write_curves_csv(&[("t", &[0.0, 0.5]), ("dL, %", &[1.25])]);
        assert_eq!(s, "t,\"dL, %\"\n0.0,1.25\n0.5,\n");
    }
}
