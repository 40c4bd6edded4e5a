//! Aligned plain-text tables for the terminal.

/// Lays out `rows` (the first one is the header) in columns separated by two spaces; the
/// columns flagged in `right` are right-aligned.
pub fn aligned(rows: &[Vec<String>], right: &[bool]) -> String {
    let columns = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..columns)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    for row in rows {
        let mut line = String::new();
        for (c, cell) in row.iter().enumerate() {
            if c > 0 {
                line.push_str("  ");
            }
            let w = widths[c];
            let cell = if right.get(c).copied().unwrap_or(false) {
                format!("{cell:>w$}")
            } else {
                format!("{cell:<w$}")
            };
            line.push_str(&cell);
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// `v` to `digits` significant digits (at least 1): fixed-point when it rounds to 1e-3 up to
/// 1e6 (1.500, -0.01235, 90000), scientific notation outside (2.500e-9); 0, infinities and
/// NaN as Rust writes them. The notation follows the rounded value (9.99996 to 4 digits is
/// 10.00, 999999.7 to 6 is 1.00000e6).
pub fn significant(v: f64, digits: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = digits.max(1);
    let scientific = format!("{v:.prec$e}", prec = digits - 1);
    let exponent: i32 = scientific
        .rsplit('e')
        .next()
        .and_then(|e| e.parse().ok())
        .expect("{:e} has an exponent");
    if (-3..6).contains(&exponent) {
        let decimals = (digits as i32 - 1 - exponent).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        scientific
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_their_significant_digits() {
        assert_eq!(significant(90000.0, 4), "90000");
        assert_eq!(significant(1.5, 4), "1.500");
        assert_eq!(significant(-0.012345, 4), "-0.01235");
        assert_eq!(significant(2.5e-9, 4), "2.500e-9");
        assert_eq!(significant(0.0, 4), "0");
        assert_eq!(significant(90468.659722, 6), "90468.7");
        assert_eq!(significant(4.0577e-9, 5), "4.0577e-9");
        assert_eq!(significant(1.2e6, 3), "1.20e6");
        // The notation and the decimals follow the value as rounded.
        assert_eq!(significant(9.99996, 4), "10.00");
        assert_eq!(significant(999999.7, 6), "1.00000e6");
        assert_eq!(significant(0.00099999996, 5), "0.0010000");
        assert_eq!(significant(0.000999, 3), "9.99e-4");
    }

    #[test]
    fn columns_line_up() {
        let rows = vec![
            vec!["name".to_string(), "value".into(), "unit".into()],
            vec!["steps".to_string(), "12".into(), "".into()],
        ];
        assert_eq!(
            aligned(&rows, &[false, true, false]),
            "name   value  unit\nsteps     12\n"
        );
    }
}
