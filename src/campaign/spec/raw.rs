//! The campaign file as serde reads it: `deny_unknown_fields`, every value with its span.
//!
//! Nothing here is checked beyond its type; `resolve.rs` validates.

use super::validated::Sampling;
use crate::physics::params::Scenario;
use crate::physics::sim::ToleranceScale;
use crate::physics::stepping::Method;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCampaign {
    pub(super) name: Spanned<String>,
    pub(super) scenario: Spanned<Scenario>,
    pub(super) cases: Spanned<u64>,
    pub(super) seed: Spanned<u64>,
    pub(super) duration_s: Option<Spanned<f64>>,
    pub(super) sampling: Option<Spanned<Sampling>>,
    pub(super) integrator: Option<Spanned<RawIntegrator>>,
    pub(super) set: Option<Spanned<SetTable>>,
    /// Like `[set]`, for the parameters of the environment only.
    pub(super) environment: Option<Spanned<SetTable>>,
    pub(super) dispersions: Option<Spanned<BTreeMap<Spanned<String>, Spanned<RawDist>>>>,
    pub(super) sensor: Option<Spanned<RawSensor>>,
    pub(super) stationkeeping_lengths: Option<Spanned<RawSkLengths>>,
    pub(super) criteria: Option<Spanned<RawCriteria>>,
    pub(super) traces: Option<Spanned<RawTraces>>,
    pub(super) sensitivity: Option<Spanned<RawSensitivity>>,
    pub(super) reliability: Option<Spanned<RawReliability>>,
}

/// `[reliability]`: the margins of the limit state with their scales, and the levels.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawReliability {
    pub(super) limit_state: Spanned<BTreeMap<Spanned<String>, Spanned<f64>>>,
    pub(super) p0: Option<Spanned<f64>>,
    pub(super) max_levels: Option<Spanned<u32>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawIntegrator {
    pub(super) rtol: Option<Spanned<f64>>,
    pub(super) max_step_s: Option<Spanned<f64>>,
    pub(super) max_rhs_evals: Option<Spanned<u64>>,
    pub(super) max_case_wall_s: Option<Spanned<f64>>,
    pub(super) tolerance_scale: Option<Spanned<ToleranceScale>>,
    pub(super) method: Option<Spanned<Method>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(super) enum DistKind {
    Fixed,
    Uniform,
    Normal,
    TruncatedNormal,
    #[serde(rename = "lognormal", alias = "log_normal")]
    LogNormal,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a distribution table such as { dist = \"normal\", sd = 0.01 }"
)]
pub(super) struct RawDist {
    pub(super) dist: Spanned<DistKind>,
    pub(super) value: Option<Spanned<f64>>,
    pub(super) low: Option<Spanned<f64>>,
    pub(super) high: Option<Spanned<f64>>,
    pub(super) mean: Option<Spanned<f64>>,
    pub(super) sd: Option<Spanned<f64>>,
    pub(super) median: Option<Spanned<f64>>,
    pub(super) sigma: Option<Spanned<f64>>,
    pub(super) relative: Option<Spanned<bool>>,
}

/// A plain number (a fixed value) or a distribution table.
pub(super) enum RawDistOrNumber {
    Number(f64),
    Dist(Box<RawDist>),
}

impl<'de> Deserialize<'de> for RawDistOrNumber {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawDistOrNumber;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a number or a distribution table such as { dist = \"normal\", sd = 0.001 }",
                )
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(RawDistOrNumber::Number(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(RawDistOrNumber::Number(v as f64))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(RawDistOrNumber::Number(v))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                RawDist::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(|d| RawDistOrNumber::Dist(Box::new(d)))
            }
        }
        d.deserialize_any(V)
    }
}

/// The entries of `[set]` or `[environment]`: parameter names and values.
pub(super) type SetTable = BTreeMap<Spanned<String>, Spanned<Number>>;

/// A parameter value in `[set]`: a number, or a boolean for flags.
pub(super) struct Number(pub(super) f64, pub(super) IsBool);

/// Whether a `[set]` value was written true/false (a flag's) rather than as a number.
#[derive(Clone, Copy)]
pub(super) struct IsBool(pub(super) bool);

impl<'de> Deserialize<'de> for Number {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Number;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number (or true/false for a flag)")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Number, E> {
                Ok(Number(v as f64, IsBool(false)))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Number, E> {
                Ok(Number(v as f64, IsBool(false)))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Number, E> {
                Ok(Number(v, IsBool(false)))
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<Number, E> {
                Ok(Number(if v { 1.0 } else { 0.0 }, IsBool(true)))
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSensor {
    pub(super) rate_hz: Option<Spanned<f64>>,
    pub(super) theta_sd_deg: Option<Spanned<f64>>,
    pub(super) theta_bias_deg: Option<Spanned<RawDistOrNumber>>,
    pub(super) eps_sd_m: Option<Spanned<f64>>,
    pub(super) eps_bias_m: Option<Spanned<RawDistOrNumber>>,
    pub(super) length_sd_m: Option<Spanned<f64>>,
    pub(super) length_bias_m: Option<Spanned<RawDistOrNumber>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub(super) enum SkMode {
    Design,
    Trimmed,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSkLengths {
    pub(super) mode: Option<Spanned<SkMode>>,
    pub(super) mass_estimate_error: Option<Spanned<RawDistOrNumber>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCriteria {
    pub(super) slack_grace_s: Option<Spanned<f64>>,
    pub(super) slack_max_duration_s: Option<Spanned<f64>>,
    pub(super) overtension_n: Option<Spanned<f64>>,
    pub(super) libration_deg: Option<Spanned<f64>>,
    pub(super) microg_g: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSensitivity {
    pub(super) metrics: Spanned<Vec<Spanned<String>>>,
    pub(super) base_samples: Spanned<u64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTraces {
    pub(super) rate_hz: Option<Spanned<f64>>,
    pub(super) nominal: Option<Spanned<bool>>,
    pub(super) failed_max: Option<Spanned<usize>>,
    pub(super) worst: Option<Spanned<usize>>,
    pub(super) series_interval_s: Option<Spanned<f64>>,
}
