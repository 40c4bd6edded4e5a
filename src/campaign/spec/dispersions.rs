//! Distributions in the file resolved: `[dispersions]`, the sensor biases and the mass estimate
//! errors of `[stationkeeping_lengths]`.

use super::diagnostics::{dotted_key, CampaignError, Cx};
use super::raw::{DistKind, RawDist, RawDistOrNumber, RawSkLengths, SkMode};
use super::rules::{known_param, Problems};
use super::validated::SkLengths;
use crate::campaign::dist::{Dispersion, DistError, Distribution};
use crate::physics::params::{shown, ParamSpec, Params, Range as ParamRange};
use std::collections::BTreeMap;
use std::ops::Range;
use toml::Spanned;

/// `[stationkeeping_lengths]`: the design lengths, or lengths trimmed to estimated masses.
pub(super) fn resolve_sk_lengths(
    cx: &Cx,
    raw: Option<&Spanned<RawSkLengths>>,
) -> Result<SkLengths, CampaignError> {
    let Some(sk) = raw else {
        return Ok(SkLengths::Design);
    };
    let sk = sk.get_ref();
    let path = "stationkeeping_lengths.mass_estimate_error";
    let mode = sk.mode.as_ref().map_or(SkMode::Design, |m| *m.get_ref());
    match (mode, &sk.mass_estimate_error) {
        (SkMode::Design, Some(e)) => Err(cx.err(
            e.span(),
            path,
            "mass_estimate_error applies only to mode = \"trimmed\"",
        )),
        (SkMode::Design, None) => Ok(SkLengths::Design),
        (SkMode::Trimmed, None) => Ok(SkLengths::Trimmed {
            mass_error: Distribution::Fixed { value: 0.0 },
        }),
        (SkMode::Trimmed, Some(e)) => {
            let d = absolute_dist(
                cx,
                e,
                path,
                "a mass estimate error is already a fraction of the mass",
            )?;
            if let Distribution::Fixed { value } = d {
                if value <= -1.0 {
                    return Err(cx.err(
                        e.span(),
                        path,
                        format!("a mass estimate error must be > -1 (a positive estimated mass), got {value}"),
                    ));
                }
            }
            Ok(SkLengths::Trimmed { mass_error: d })
        }
    }
}

/// `[dispersions]`, sorted by name (the draw order); an entry with a problem is left out.
pub(super) fn resolve_dispersions(
    cx: &Cx,
    raw: Option<&Spanned<BTreeMap<Spanned<String>, Spanned<RawDist>>>>,
    base: &Params,
    sk_lengths: &SkLengths,
    p: &mut Problems,
) -> Vec<Dispersion> {
    let mut dispersions = Vec::new();
    let Some(table) = raw else {
        return dispersions;
    };
    let mut seen: Vec<&'static ParamSpec> = Vec::new();
    for (key, value) in table.get_ref() {
        let path = format!("dispersions.{}", dotted_key(key.get_ref()));
        let Some(spec) = p.take(known_param(cx, key, &path, &seen, "disperse")) else {
            continue;
        };
        seen.push(spec);
        let one = resolve_dispersion(cx, spec, (key, value), &path, base, sk_lengths);
        dispersions.extend(p.take(one));
    }
    dispersions
}

/// The dispersion of the parameter `spec` that the entry (key, value) at `path` describes.
fn resolve_dispersion(
    cx: &Cx,
    spec: &'static ParamSpec,
    (key, value): (&Spanned<String>, &Spanned<RawDist>),
    path: &str,
    base: &Params,
    sk_lengths: &SkLengths,
) -> Result<Dispersion, CampaignError> {
    let name = spec.name;
    if spec.range == ParamRange::Flag {
        return Err(cx.err(
            key.span(),
            path,
            format!("{name} is a flag (0 or 1) and cannot be dispersed; fix it in [set]"),
        ));
    }
    if name == "l_sk2_m" && matches!(sk_lengths, SkLengths::Trimmed { .. }) {
        return Err(cx.err(
            key.span(),
            path,
            "l_sk2_m is computed by [stationkeeping_lengths] mode = \"trimmed\"; it cannot also be dispersed",
        ));
    }
    let raw_dist = value.get_ref();
    let relative = raw_dist.relative.as_ref().is_some_and(|r| *r.get_ref());
    let nominal = (spec.get)(base);
    if relative && nominal == 0.0 {
        return Err(cx.err(
            value.span(),
            path,
            format!("a relative dispersion of {name} does nothing: its nominal value is 0; use an absolute one"),
        ));
    }
    let center = if relative { 1.0 } else { nominal };
    let dist = resolve_dist(cx, raw_dist, value.span(), path, center)?;
    if let Distribution::Fixed { value: x } = dist {
        // A fixed value must be physical like any [set] value.
        let v = if relative { nominal * x } else { x };
        base.clone().set(name, v).map_err(|e| {
            let span = raw_dist.value.as_ref().map_or(value.span(), |s| s.span());
            cx.err(span, format!("{path}.value"), e.to_string())
        })?;
    }
    let dispersion = Dispersion {
        name: name.to_string(),
        dist,
        relative,
    };
    // Values partly outside the range are rejected case by case; entirely outside, every
    // case would be.
    let (lo, hi) = dispersion.values_within(nominal);
    if !spec.range.meets(lo, hi) {
        return Err(cx.err(
            value.span(),
            path,
            format!(
                "every value this distribution gives {name} ({lo} to {hi} {}{}) is \
                 outside its range ({}): every case would be rejected",
                spec.unit,
                if relative {
                    format!(", the nominal {nominal} {} times the draw", spec.unit)
                } else {
                    String::new()
                },
                spec.range.describe()
            ),
        ));
    }
    Ok(dispersion)
}

/// A number or a distribution that must be absolute, with a nominal value of 0.
///
/// The sensor biases and the mass estimate errors are such.
pub(super) fn absolute_dist(
    cx: &Cx,
    v: &Spanned<RawDistOrNumber>,
    path: &str,
    why_absolute: &str,
) -> Result<Distribution, CampaignError> {
    match v.get_ref() {
        RawDistOrNumber::Number(x) => {
            if !x.is_finite() {
                return Err(cx.err(
                    v.span(),
                    path,
                    format!("{path} must be finite, got {}", shown(*x)),
                ));
            }
            Ok(Distribution::Fixed { value: *x })
        }
        RawDistOrNumber::Dist(d) => {
            if let Some(r) = &d.relative {
                if *r.get_ref() {
                    return Err(cx.err(
                        r.span(),
                        format!("{path}.relative"),
                        format!("relative = true does not apply here: {why_absolute}"),
                    ));
                }
            }
            resolve_dist(cx, d, v.span(), path, 0.0)
        }
    }
}

/// A raw distribution table into a validated [`Distribution`].
///
/// `default_center` is what `mean` and `median` default to: 1 when relative, the nominal
/// value when absolute.
fn resolve_dist(
    cx: &Cx,
    raw: &RawDist,
    span: Range<usize>,
    path: &str,
    default_center: f64,
) -> Result<Distribution, CampaignError> {
    let kind = *raw.dist.get_ref();
    let (kind_name, required, optional) = field_rules(kind);
    let fields = dist_fields(raw);
    check_fields_apply(cx, &fields, path, kind_name, required, optional)?;
    let get = |key: &str| -> Result<f64, CampaignError> {
        let v = fields
            .iter()
            .find(|(k, _)| *k == key)
            .and_then(|(_, v)| v.as_ref());
        match v {
            Some(v) => Ok(*v.get_ref()),
            None if optional.contains(&key) => Ok(default_center),
            None => Err(cx.err(
                span.clone(),
                format!("{path}.{key}"),
                format!("dist = \"{kind_name}\" needs {key}"),
            )),
        }
    };
    let dist = match kind {
        DistKind::Fixed => Distribution::Fixed {
            value: get("value")?,
        },
        DistKind::Uniform => Distribution::Uniform {
            low: get("low")?,
            high: get("high")?,
        },
        DistKind::Normal => Distribution::Normal {
            mean: get("mean")?,
            sd: get("sd")?,
        },
        DistKind::TruncatedNormal => Distribution::TruncatedNormal {
            mean: get("mean")?,
            sd: get("sd")?,
            low: get("low")?,
            high: get("high")?,
        },
        DistKind::LogNormal => Distribution::LogNormal {
            median: get("median")?,
            sigma: get("sigma")?,
        },
    };
    dist.validate()
        .map_err(|DistError { field, message }| match field {
            Some(key) => {
                let at = fields
                    .iter()
                    .find(|(k, _)| *k == key)
                    .and_then(|(_, v)| v.as_ref())
                    .map_or(span.clone(), |v| v.span());
                cx.err(at, format!("{path}.{key}"), message)
            }
            None => cx.err(span.clone(), path, message),
        })?;
    Ok(dist)
}

/// The number fields of a distribution table, each with its name.
type DistFields<'a> = [(&'static str, &'a Option<Spanned<f64>>); 7];

fn dist_fields(raw: &RawDist) -> DistFields<'_> {
    [
        ("value", &raw.value),
        ("low", &raw.low),
        ("high", &raw.high),
        ("mean", &raw.mean),
        ("sd", &raw.sd),
        ("median", &raw.median),
        ("sigma", &raw.sigma),
    ]
}

/// The name of `kind` in the file, its required fields and its optional ones.
fn field_rules(
    kind: DistKind,
) -> (
    &'static str,
    &'static [&'static str],
    &'static [&'static str],
) {
    match kind {
        DistKind::Fixed => ("fixed", &["value"], &[]),
        DistKind::Uniform => ("uniform", &["low", "high"], &[]),
        DistKind::Normal => ("normal", &["sd"], &["mean"]),
        DistKind::TruncatedNormal => ("truncated_normal", &["sd", "low", "high"], &["mean"]),
        DistKind::LogNormal => ("lognormal", &["sigma"], &["median"]),
    }
}

/// Every field given is one of the distribution's own.
fn check_fields_apply(
    cx: &Cx,
    fields: &DistFields,
    path: &str,
    kind_name: &str,
    required: &[&str],
    optional: &[&str],
) -> Result<(), CampaignError> {
    let allowed: Vec<&str> = required.iter().chain(optional).copied().collect();
    for (key, v) in fields {
        if let Some(v) = v {
            if !allowed.contains(key) {
                return Err(cx.err(
                    v.span(),
                    format!("{path}.{key}"),
                    format!(
                        "{key} does not apply to dist = \"{kind_name}\" (its fields: {})",
                        allowed.join(", ")
                    ),
                ));
            }
        }
    }
    Ok(())
}
