//! Fuzz target: arbitrary bytes into the campaign parser, `Campaign::parse`.
//!
//! Needs a nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`). From the repository
//! root:
//!
//! ```sh
//! cargo +nightly fuzz run campaign_parser                      # until it finds something
//! cargo +nightly fuzz run campaign_parser fuzz/corpus/campaign_parser campaigns \
//!     -- -dict=fuzz/campaign.dict -max_total_time=600          # seeded with the shipped files
//! cargo +nightly fuzz run campaign_parser fuzz/artifacts/campaign_parser/crash-...  # replay one
//! ```
//!
//! New inputs go to the first corpus directory (`fuzz/corpus/campaign_parser`), crashes to
//! `fuzz/artifacts/` (both ignored by git). The first build compiles polars in the release
//! profile (about 20 minutes on 2 cores); `--dev` builds faster and fuzzes slower.
//!
//! The property, the same as the one `tests/campaign_spec.rs` checks on thousands of generated
//! and mutated files: for UTF-8 input, `Campaign::parse` never panics and gives either
//! - a campaign whose resolved form (`to_toml`) reads back to the same campaign and hash, and
//!   whose first and last cases can be sampled without a panic (a rejected case is fine), or
//! - `CampaignError::Invalid` with 1 <= line <= lines + 1, 1 <= column <= the line's length + 1,
//!   and a non-empty field and message, or `Several` of them (two or more) in file order.

#![no_main]

use libfuzzer_sys::fuzz_target;
use tethermc::campaign::sampling::Sampler;
use tethermc::campaign::spec::{Campaign, CampaignError, Sampling};

/// Latin hypercube campaigns larger than this (cases x inputs) are not sampled: the
/// permutations take 4 bytes per cell and would exceed libFuzzer's memory limit.
const MAX_LHS_CELLS: u64 = 1_000_000;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let c = match Campaign::parse(text, "fuzz.toml") {
        Ok(c) => c,
        Err(e) => {
            let problems = e.problems();
            if matches!(e, CampaignError::Several(_)) {
                assert!(problems.len() >= 2, "Several with one problem: {e}");
            }
            let mut last = (0, 0);
            for problem in problems {
                let CampaignError::Invalid {
                    line,
                    column,
                    field,
                    message,
                    ..
                } = problem
                else {
                    panic!("not an Invalid error: {problem}");
                };
                let lines: Vec<&str> = text.split('\n').collect();
                assert!(
                    (1..=text.lines().count() + 1).contains(line),
                    "line {line} of {} lines",
                    lines.len()
                );
                let width = lines[line - 1].chars().count();
                assert!(
                    (1..=width + 1).contains(column),
                    "column {column} of a {width}-character line"
                );
                assert!(!field.is_empty(), "an empty field: {message}");
                assert!(!message.trim().is_empty(), "an empty message at {field}");
                assert!((*line, *column) >= last, "problems out of file order: {e}");
                last = (*line, *column);
            }
            return;
        }
    };
    let resolved = c.to_toml();
    let back = Campaign::parse(&resolved, "resolved")
        .unwrap_or_else(|e| panic!("the resolved form does not parse: {e}\n{resolved}"));
    assert_eq!(back.hash(), c.hash(), "{resolved}");
    assert_eq!(back, c, "{resolved}");
    let inputs = c.input_names().len() as u64;
    if c.sampling == Sampling::LatinHypercube && c.cases.saturating_mul(inputs) > MAX_LHS_CELLS {
        return;
    }
    let sampler = Sampler::new(&c);
    for id in [0, c.cases - 1] {
        let values = sampler.values(id);
        if let Ok(case) = sampler.case(id) {
            assert_eq!(case.values.len(), c.input_names().len());
            assert_eq!(values.as_ref(), Ok(&case.values));
        }
    }
});
