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

#[cfg(test)]
mod tests {
    use super::*;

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
