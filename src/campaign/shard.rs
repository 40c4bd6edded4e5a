//! Shards: shard I of N runs the contiguous block of case ids [I C / N, (I + 1) C / N) of a
//! campaign of C cases into `DIR/shards/I-of-N/`, so N processes on a scheduler together run
//! every case exactly once, and [`super::merge`] joins their tables into what one run writes.

use super::layout::{parse_shard_dir_name, shard_dir_name, SHARDS_DIR};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Shard `index` of `count` (0 <= index < count).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("--shard {text}: {reason} (expected I/N with 0 <= I < N, e.g. 0/4)")]
pub struct ShardParseError {
    text: String,
    reason: String,
}

impl std::str::FromStr for Shard {
    type Err = ShardParseError;

    /// `I/N`, as on the command line (`--shard 3/8`).
    fn from_str(text: &str) -> Result<Shard, ShardParseError> {
        let err = |reason: &str| ShardParseError {
            text: text.to_string(),
            reason: reason.to_string(),
        };
        let (i, n) = text.split_once('/').ok_or_else(|| err("no '/'"))?;
        let number = |s: &str, what: &str| {
            s.trim()
                .parse::<u64>()
                .map_err(|e| err(&format!("{what} {s:?}: {e}")))
        };
        let shard = Shard {
            index: number(i, "index")?,
            count: number(n, "count")?,
        };
        if shard.count == 0 {
            return Err(err("the count must be at least 1"));
        }
        if shard.index >= shard.count {
            return Err(err("the index must be below the count"));
        }
        Ok(shard)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// The whole campaign as one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// The case ids of this shard in a campaign of `cases` cases: contiguous, and the shards
    /// 0..count tile 0..cases with sizes that differ by at most one.
    pub fn cases(&self, cases: u64) -> Range<u64> {
        let bound = |i: u64| (u128::from(i) * u128::from(cases) / u128::from(self.count)) as u64;
        bound(self.index)..bound(self.index + 1)
    }

    /// `I-of-N`: the shard's directory name.
    pub fn dir_name(&self) -> String {
        shard_dir_name(self.index, self.count)
    }

    /// The shard's directory inside the campaign directory `dir`.
    pub fn dir(&self, dir: &Path) -> PathBuf {
        dir.join(SHARDS_DIR).join(self.dir_name())
    }

    /// Reads a directory name written by [`Shard::dir_name`].
    pub fn from_dir_name(name: &str) -> Option<Shard> {
        let (index, count) = parse_shard_dir_name(name)?;
        (index < count).then_some(Shard { index, count })
    }
}

/// The shards found in `dir/shards/`, sorted by count then index.
pub fn shards_in(dir: &Path) -> Vec<Shard> {
    let mut shards: Vec<Shard> = std::fs::read_dir(dir.join(SHARDS_DIR))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| Shard::from_dir_name(&e.file_name().to_string_lossy()))
        .collect();
    shards.sort_by_key(|s| (s.count, s.index));
    shards
}

/// The shard of `dir` when it is a shard directory `TOP/shards/I-of-N/`, with TOP.
pub fn as_shard_dir(dir: &Path) -> Option<(&Path, Shard)> {
    let shard = Shard::from_dir_name(&dir.file_name()?.to_string_lossy())?;
    let shards = dir.parent()?;
    (shards.file_name()? == SHARDS_DIR).then_some((shards.parent()?, shard))
}

/// Sorted indices as ranges: "0-3, 5, 7-9".
pub fn index_ranges(indices: &[u64]) -> String {
    let mut ranges: Vec<(u64, u64)> = Vec::new();
    for &i in indices {
        match ranges.last_mut() {
            Some((_, end)) if *end + 1 == i => *end = i,
            _ => ranges.push((i, i)),
        }
    }
    let shown: Vec<String> = ranges
        .iter()
        .map(|&(a, b)| {
            if a == b {
                a.to_string()
            } else {
                format!("{a}-{b}")
            }
        })
        .collect();
    shown.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_tile_the_cases_once() {
        for cases in [0, 1, 7, 100, 1_000_003] {
            for count in [1, 2, 3, 4, 7, 64] {
                let mut next = 0;
                for index in 0..count {
                    let r = Shard { index, count }.cases(cases);
                    assert_eq!(r.start, next, "{index}/{count} of {cases}");
                    assert!(r.end - r.start <= cases / count + 1);
                    next = r.end;
                }
                assert_eq!(next, cases);
            }
        }
    }

    #[test]
    fn parses_and_names() {
        let s: Shard = "3/8".parse().unwrap();
        assert_eq!(s, Shard { index: 3, count: 8 });
        assert_eq!(s.dir_name(), "3-of-8");
        assert_eq!(Shard::from_dir_name("3-of-8"), Some(s));
        assert_eq!(Shard::from_dir_name("8-of-8"), None);
        assert_eq!(Shard::from_dir_name("03-of-8"), None);
        for bad in ["3", "8/8", "1/0", "-1/4", "a/4", "1/ 4x"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn indices_read_as_ranges() {
        assert_eq!(index_ranges(&[0, 1, 2, 3, 5, 7, 8, 9]), "0-3, 5, 7-9");
        assert_eq!(index_ranges(&[4]), "4");
        let many: Vec<u64> = (0..998).chain([999]).collect();
        assert_eq!(index_ranges(&many), "0-997, 999");
    }

    #[test]
    fn a_shard_directory_names_its_campaign_directory() {
        let (top, shard) = as_shard_dir(Path::new("/r/c/shards/2-of-4")).unwrap();
        assert_eq!(
            (top, shard),
            (Path::new("/r/c"), Shard { index: 2, count: 4 })
        );
        assert!(as_shard_dir(Path::new("/r/c/other/2-of-4")).is_none());
        assert!(as_shard_dir(Path::new("/r/c")).is_none());
    }
}
