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
//! The property, the one `tests/campaign_spec.rs` checks on thousands of generated and mutated
//! files, from the same file (`tests/common/campaign_property.rs`, which states it): for UTF-8
//! input, `Campaign::parse` never panics and gives a campaign that round-trips and samples, or
//! errors located in the text.

#![no_main]

use libfuzzer_sys::fuzz_target;

// The fuzz target needs the verdict only, not what the property test tallies.
#[allow(dead_code)]
#[path = "../../tests/common/campaign_property.rs"]
mod campaign_property;

/// Latin hypercube campaigns larger than this (cases x inputs) are not sampled: the
/// permutations take 4 bytes per cell and would exceed libFuzzer's memory limit.
const MAX_LHS_CELLS: u64 = 1_000_000;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(why) = campaign_property::check(text, "fuzz.toml", MAX_LHS_CELLS) {
        panic!("{why}");
    }
});
