//! `[reliability]`: the limit state and levels of a subset simulation (`sampling = "subset"`).

use super::diagnostics::Cx;
use super::raw::{RawCampaign, RawReliability};
use super::rules::{check, Problems, POSITIVE};
use super::validated::{ReliabilitySpec, Sampling};
use crate::campaign::margins::Margins;
use crate::uq::subset::{Layout, Settings};

/// The default conditional probability of a level (Au & Beck 2001).
pub const DEFAULT_P0: f64 = 0.1;
/// The default most levels, level 0 included: enough for p0^10 = 1e-10 at p0 = 0.1.
pub const DEFAULT_MAX_LEVELS: u32 = 10;

/// `[reliability]` with `sampling = "subset"`; `None` for other samplings (which may not have
/// the section). Problems go to `p`.
pub(super) fn resolve_reliability(
    cx: &Cx,
    raw: &RawCampaign,
    sampling: Sampling,
    p: &mut Problems,
) -> Option<Option<ReliabilitySpec>> {
    match (&raw.reliability, sampling) {
        (None, Sampling::Subset) => {
            let at = raw.sampling.as_ref().map_or(0..0, |s| s.span());
            p.0.push(cx.err(
                at,
                "reliability",
                "sampling = \"subset\" needs a [reliability] section naming the limit state, e.g. limit_state = { margin_slack_m = 0.01 }",
            ));
            None
        }
        (None, _) => Some(None),
        (Some(r), Sampling::Subset) => {
            resolve_section(cx, r.get_ref(), *raw.cases.get_ref(), p).map(Some)
        }
        (Some(r), other) => {
            p.0.push(cx.err(
                r.span(),
                "reliability",
                format!(
                    "[reliability] is for sampling = \"subset\"; this campaign samples by {}",
                    other.name()
                ),
            ));
            None
        }
    }
}

fn resolve_section(
    cx: &Cx,
    r: &RawReliability,
    cases: u64,
    p: &mut Problems,
) -> Option<ReliabilitySpec> {
    let before = p.0.len();
    let mut limit_state = Vec::new();
    for (name, scale) in r.limit_state.get_ref() {
        let path = format!("reliability.limit_state.{}", name.get_ref());
        if let Some(problem) = unfit_for_levels(name.get_ref()) {
            p.0.push(cx.err(name.span(), path.clone(), problem));
        }
        if let Some(s) = p.take(check(cx, scale, &path, POSITIVE)) {
            limit_state.push((name.get_ref().clone(), s));
        }
    }
    if limit_state.is_empty() && p.0.len() == before {
        p.0.push(cx.err(
            r.limit_state.span(),
            "reliability.limit_state",
            "limit_state names no margin; give at least one, e.g. { margin_slack_m = 0.01 }",
        ));
    }
    let p0 = match &r.p0 {
        Some(v) => p.take(check(cx, v, "reliability.p0", POSITIVE)),
        None => Some(DEFAULT_P0),
    };
    let max_levels = r
        .max_levels
        .as_ref()
        .map_or(DEFAULT_MAX_LEVELS, |m| *m.get_ref());
    let spec = ReliabilitySpec {
        limit_state,
        p0: p0?,
        max_levels,
    };
    if let Some(problem) = spec.layout_problem(cases) {
        let at = r.p0.as_ref().map_or(r.limit_state.span(), |v| v.span());
        p.0.push(cx.err(at, "reliability.p0", problem));
    }
    p.unless_since(before, spec)
}

impl super::Campaign {
    /// What is wrong with `cases` per level of this subset simulation, if anything.
    pub(super) fn levels_problem(&self, cases: u64) -> Option<String> {
        self.reliability.as_ref()?.layout_problem(cases)
    }
}

impl ReliabilitySpec {
    /// What keeps `cases` per level from making whole chains, if anything.
    fn layout_problem(&self, cases: u64) -> Option<String> {
        self.layout(cases).is_none().then(|| {
            format!(
                "p0 = {} with cases = {cases} per level and max_levels = {}: 1/p0 and p0 x cases must be whole numbers >= 2 and 1, and max_levels >= 1 (e.g. p0 = 0.1 with cases = 1000)",
                self.p0, self.max_levels
            )
        })
    }

    /// The subset simulation's settings for `cases` per level and `seed`.
    pub fn settings(&self, cases: u64, seed: u64) -> Settings {
        Settings {
            p0: self.p0,
            per_level: cases,
            max_levels: self.max_levels,
            seed,
        }
    }

    /// Where each level's runs are; `None` when p0 and `cases` do not make whole chains.
    pub fn layout(&self, cases: u64) -> Option<Layout> {
        Layout::of(&self.settings(cases, 0))
    }
}

/// Why the column `name` cannot define subset levels, if it cannot: it is no margin, or a
/// margin with plateaus (whose ties leave a level without a threshold).
fn unfit_for_levels(name: &str) -> Option<String> {
    let continuous = Margins::CONTINUOUS.join(", ");
    if !Margins::NAMES.contains(&name) {
        return Some(format!(
            "{name} is not a margin; the limit state takes margins (continuous, negative when the flag is raised): {continuous}"
        ));
    }
    (!Margins::is_continuous(name)).then(|| {
        format!("{name} has plateaus (equal values for many cases), so subset levels cannot be cut by it; use one of {continuous}")
    })
}
