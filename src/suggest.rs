//! Spelling suggestions: which known name a mistyped one most likely means.
//!
//! Pure and free of I/O, so that the physics (parameter names) and the campaign files (keys)
//! both use it.

/// Which of `names` a mistyped `name` most likely means.
///
/// The rule: the only name it begins, case aside; else the nearest within a few edits
/// (at most 2, or a quarter of its length); `None` when nothing is close.
pub fn closest<'a>(name: &str, names: impl Iterator<Item = &'a str> + Clone) -> Option<&'a str> {
    let lower = name.to_ascii_lowercase();
    let begun: Vec<&str> = names.clone().filter(|n| n.starts_with(&lower)).collect();
    if !lower.is_empty() && begun.len() == 1 {
        return Some(begun[0]);
    }
    names
        .map(|n| (edit_distance(&lower, n), n))
        .filter(|&(d, _)| d <= 2.max(lower.len() / 4))
        .min()
        .map(|(_, n)| n)
}

/// Levenshtein distance: single-character insertions, deletions and substitutions.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let substituted = diagonal + usize::from(ca != cb);
            diagonal = row[j + 1];
            row[j + 1] = substituted.min(row[j] + 1).min(diagonal + 1);
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_single_character_edits() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "ab"), 2);
    }
}
