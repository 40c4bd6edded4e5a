//! The resolved campaign written back as TOML, its hash, and what changed since an earlier run.
//!
//! The settings are listed once, in [`Campaign::settings`]; the TOML text and the comparison
//! with an earlier run both read that list. The text is byte for byte what tethermc 0.5.0
//! wrote, so that the hash of a campaign, which decides whether a run directory can be resumed
//! and which shards belong together, is unchanged. serde's TOML writer cannot give that text:
//! it writes 1e-9 as `0.000000001` and a distribution as a `[dispersions.m1_kg]` table, and its
//! in-order tables would change the order in which the parser reports problems.

use super::resolve;
use super::validated::{Campaign, SkLengths};
use crate::campaign::dist::Distribution;
use crate::physics::params::{Params, Range as ParamRange, CRAWLER, ENVIRONMENT};
use crate::physics::sim::ToleranceScale;
use crate::physics::stepping::Method;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

/// The first line of the resolved campaign a run writes into its directory.
///
/// A directory is known for a run's by it, see `inspect.rs`.
pub const RESOLVED_HEADER: &str =
    "# Resolved campaign: every default filled in, [set] holds every parameter.";

/// One setting's value, shown as TOML writes it.
enum Value {
    Text(String),
    Whole(u64),
    Real(f64),
    Flag(bool),
    /// An array of strings.
    Texts(Vec<String>),
    /// An inline table of numbers by key.
    Numbers(Vec<(String, f64)>),
    /// An inline distribution table; `relative` is left out when `None`.
    Dist(Distribution, Option<bool>),
}

impl Value {
    /// A number when fixed, else an inline table: a sensor bias or a mass estimate error.
    fn number_or_dist(d: &Distribution) -> Value {
        match d {
            Distribution::Fixed { value } => Value::Real(*value),
            other => Value::Dist(*other, None),
        }
    }
}

/// Shortest text that reads back to the same f64, in a form TOML accepts.
///
/// As `1e-9`, `20000.0`, `inf`.
fn fmt_f64(v: f64) -> String {
    format!("{v:?}")
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            Value::Text(s) => write!(f, "\"{s}\""),
            Value::Whole(n) => write!(f, "{n}"),
            Value::Real(x) => f.write_str(&fmt_f64(*x)),
            Value::Flag(b) => write!(f, "{b}"),
            Value::Texts(items) => {
                let quoted: Vec<String> = items.iter().map(|s| format!("\"{s}\"")).collect();
                write!(f, "[{}]", quoted.join(", "))
            }
            Value::Numbers(items) => {
                let pairs: Vec<String> = items
                    .iter()
                    .map(|(k, v)| format!("{k} = {}", fmt_f64(*v)))
                    .collect();
                write!(f, "{{ {} }}", pairs.join(", "))
            }
            Value::Dist(d, relative) => {
                write!(f, "{{ dist = \"{}\"", d.kind())?;
                for (key, v) in d.fields() {
                    write!(f, ", {key} = {}", fmt_f64(v))?;
                }
                if let Some(r) = relative {
                    write!(f, ", relative = {r}")?;
                }
                f.write_str(" }")
            }
        }
    }
}

/// A table of settings: `None` for the top level.
type Section = (Option<&'static str>, Vec<(String, Value)>);

fn entries<const N: usize>(pairs: [(&str, Value); N]) -> Vec<(String, Value)> {
    pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}

impl Campaign {
    /// Every setting, every default filled in, in the order of the resolved file.
    fn settings(&self) -> Vec<Section> {
        let mut sections = vec![
            (None, self.top_level()),
            (Some("integrator"), self.integrator()),
            (Some("set"), self.set()),
            (Some("dispersions"), self.dispersion_settings()),
        ];
        if let Some(s) = &self.sensor {
            let sensor = entries([
                ("rate_hz", Value::Real(s.rate_hz)),
                ("theta_sd_deg", Value::Real(s.theta_sd_deg)),
                ("theta_bias_deg", Value::number_or_dist(&s.theta_bias_deg)),
                ("eps_sd_m", Value::Real(s.eps_sd_m)),
                ("eps_bias_m", Value::number_or_dist(&s.eps_bias_m)),
                ("length_sd_m", Value::Real(s.length_sd_m)),
                ("length_bias_m", Value::number_or_dist(&s.length_bias_m)),
            ]);
            sections.push((Some("sensor"), sensor));
        }
        let mut lengths = entries([("mode", Value::Text(self.sk_lengths.name().into()))]);
        if let SkLengths::Trimmed { mass_error } = &self.sk_lengths {
            let error = Value::number_or_dist(mass_error);
            lengths.push(("mass_estimate_error".into(), error));
        }
        sections.push((Some("stationkeeping_lengths"), lengths));
        let c = &self.criteria;
        let criteria = entries([
            ("slack_grace_s", Value::Real(c.slack_grace_s)),
            ("slack_max_duration_s", Value::Real(c.slack_max_duration_s)),
            ("overtension_n", Value::Real(c.overtension_n)),
            ("libration_deg", Value::Real(c.libration_deg)),
            ("microg_g", Value::Real(c.microg_g)),
        ]);
        sections.push((Some("criteria"), criteria));
        let t = &self.traces;
        let traces = entries([
            ("rate_hz", Value::Real(t.rate_hz)),
            ("nominal", Value::Flag(t.nominal)),
            ("failed_max", Value::Whole(t.failed_max as u64)),
            ("worst", Value::Whole(t.worst as u64)),
            ("series_interval_s", Value::Real(t.series_interval_s)),
        ]);
        sections.push((Some("traces"), traces));
        // Only when given: campaigns without it keep their text and hash.
        if let Some(s) = &self.sensitivity {
            let sensitivity = entries([
                ("metrics", Value::Texts(s.metrics.clone())),
                ("base_samples", Value::Whole(s.base_samples)),
            ]);
            sections.push((Some("sensitivity"), sensitivity));
        }
        if let Some(r) = &self.reliability {
            let reliability = entries([
                ("limit_state", Value::Numbers(r.limit_state.clone())),
                ("p0", Value::Real(r.p0)),
                ("max_levels", Value::Whole(u64::from(r.max_levels))),
            ]);
            sections.push((Some("reliability"), reliability));
        }
        sections
    }

    fn top_level(&self) -> Vec<(String, Value)> {
        entries([
            ("name", Value::Text(self.name.clone())),
            ("scenario", Value::Text(self.scenario.name().into())),
            ("cases", Value::Whole(self.cases)),
            ("seed", Value::Whole(self.seed)),
            ("duration_s", Value::Real(self.duration_s)),
            ("sampling", Value::Text(self.sampling.name().into())),
        ])
    }

    /// The integration settings; the tolerance scale and the method only when they are not
    /// the default, so that a campaign written before they existed keeps its text and its
    /// hash.
    fn integrator(&self) -> Vec<(String, Value)> {
        let mut out = entries([
            ("rtol", Value::Real(self.rtol)),
            ("max_step_s", Value::Real(self.max_step_s)),
            ("max_rhs_evals", Value::Whole(self.max_rhs_evals)),
            ("max_case_wall_s", Value::Real(self.max_case_wall_s)),
        ]);
        if self.tolerance_scale != ToleranceScale::default() {
            let scale = Value::Text(self.tolerance_scale.name().into());
            out.push(("tolerance_scale".into(), scale));
        }
        if self.method != Method::default() {
            out.push(("method".into(), Value::Text(self.method.name().into())));
        }
        out
    }

    /// Every parameter but the aliases, in the order of `tethermc params`; flags as booleans.
    ///
    /// The environment's and the crawler's parameters only when they differ from their
    /// defaults, so that a campaign written before they existed keeps its text and its hash.
    fn set(&self) -> Vec<(String, Value)> {
        Params::table()
            .iter()
            .filter(|spec| !spec.is_alias())
            .filter(|spec| {
                let default = (spec.get)(&Params::nominal(self.scenario));
                let optional = ENVIRONMENT.contains(&spec.name) || CRAWLER.contains(&spec.name);
                !optional || (spec.get)(&self.base) != default
            })
            .map(|spec| {
                let v = (spec.get)(&self.base);
                let value = match spec.range {
                    ParamRange::Flag => Value::Flag(v != 0.0),
                    _ => Value::Real(v),
                };
                (spec.name.to_string(), value)
            })
            .collect()
    }

    fn dispersion_settings(&self) -> Vec<(String, Value)> {
        self.dispersions
            .iter()
            .map(|d| (d.name.clone(), Value::Dist(d.dist, Some(d.relative))))
            .collect()
    }

    /// The resolved campaign as TOML, every default filled in, `[set]` holding every parameter.
    ///
    /// [`Campaign::parse`] reads it back to an equal campaign.
    pub fn to_toml(&self) -> String {
        let mut s = format!("{RESOLVED_HEADER}\n");
        for (table, settings) in self.settings() {
            if let Some(table) = table {
                s.push_str(&format!("\n[{table}]\n"));
            }
            for (key, value) in settings {
                s.push_str(&format!("{key} = {value}\n"));
            }
        }
        s
    }

    /// FNV-1a 64 of [`Campaign::to_toml`], as 16 hex digits.
    ///
    /// Equal for equal campaigns, whatever the formatting, comments and defaults of the file
    /// they came from.
    pub fn hash(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in self.to_toml().bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        format!("{h:016x}")
    }

    /// The settings by dotted key (`integrator.rtol`, `dispersions.m1_kg`), shown as TOML.
    fn dotted_settings(&self) -> BTreeMap<String, String> {
        let mut out = BTreeMap::new();
        for (table, settings) in self.settings() {
            let prefix = table.map_or(String::new(), |t| format!("{t}."));
            for (key, value) in settings {
                out.insert(format!("{prefix}{key}"), value.to_string());
            }
        }
        out
    }

    /// The settings in which `self` differs from the campaign of `old`, as `key: old -> new`.
    ///
    /// `old` is the resolved `campaign.toml` of an earlier run; it is parsed and compared
    /// setting by setting. Keys are dotted by table (`integrator.rtol`, `dispersions.m1_kg`),
    /// values shown as [`Campaign::to_toml`] writes them. Empty when `old` is not a campaign.
    pub fn changes_since(&self, old: &str) -> Vec<String> {
        let Ok(old) = resolve::parse(old, "campaign.toml") else {
            return Vec::new();
        };
        let (before, now) = (old.dotted_settings(), self.dotted_settings());
        let keys: BTreeSet<&String> = before.keys().chain(now.keys()).collect();
        let shown = |v: Option<&String>| v.map_or("(absent)", |v| v.as_str()).to_string();
        keys.into_iter()
            .filter(|k| before.get(*k) != now.get(*k))
            .map(|k| format!("{k}: {} -> {}", shown(before.get(k)), shown(now.get(k))))
            .collect()
    }
}
