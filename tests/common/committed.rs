//! Generated pages kept in the repository (`reports/paper/`, `reports/environment/`): the
//! committed file must be exactly what the code computes now.

use std::path::Path;

/// Fails, naming the first differing line and the script that regenerates it, when the file
/// at `path` is not `fresh`.
pub fn assert_committed(path: &Path, fresh: &str, script: &str) {
    let committed = std::fs::read_to_string(path).unwrap();
    if let Some((i, (a, b))) = committed
        .lines()
        .zip(fresh.lines())
        .enumerate()
        .find(|(_, (a, b))| a != b)
    {
        panic!(
            "{} is stale at line {}: run {script}\ncommitted: {a}\ncomputed:  {b}",
            path.display(),
            i + 1
        );
    }
    assert_eq!(committed, fresh, "{} is stale", path.display());
}
