//! Validation: the raw structs of a file resolved into a [`Campaign`], every default filled in.
//!
//! Validation goes on past the first problem ([`Problems`]), so that a file with several
//! mistakes is mended in one round.

use super::diagnostics::dotted_key;
use super::diagnostics::{CampaignError, Cx};
use super::dispersions::{absolute_dist, resolve_dispersions, resolve_sk_lengths};
use super::raw::{
    IsBool, Number, RawCampaign, RawCriteria, RawDistOrNumber, RawIntegrator, RawSensor, RawTraces,
};
use super::reliability::resolve_reliability;
use super::rules::{
    known_param, opt, Problems, Rule, NON_NEGATIVE, POSITIVE, POSITIVE_OR_INF, RTOL,
};
use super::sensitivity::resolve_sensitivity;
use super::validated::{
    cases_problem, Campaign, Criteria, ReliabilitySpec, Sampling, Sensitivity, SensorSpec,
    SkLengths, TraceSpec, DEFAULT_MAX_CASE_WALL_S, DEPLOYMENT_TRIGGER_MARGIN_S, MAX_DURATION_S,
    MAX_SERIES_SAMPLES, MAX_TRACE_SAMPLES,
};
use crate::campaign::dist::{Dispersion, Distribution};
use crate::physics::params::{ParamSpec, Params, Scenario, ENVIRONMENT};
use crate::physics::sim::SimOptions;
use crate::physics::stepping::Method;
use toml::Spanned;

/// Parses and validates campaign text; errors name `origin` (a file name).
pub(super) fn parse(text: &str, origin: &str) -> Result<Campaign, CampaignError> {
    let cx = Cx { text, origin };
    let raw: RawCampaign = toml::from_str(text).map_err(|e| cx.serde_error(&e))?;
    resolve(&cx, raw)
}

/// Each section of a campaign, `None` where it left a problem behind.
struct Sections {
    name: Option<String>,
    integrator: Option<SimOptions>,
    max_case_wall_s: Option<f64>,
    base: Option<Params>,
    duration_s: Option<f64>,
    sk_lengths: Option<SkLengths>,
    dispersions: Option<Vec<Dispersion>>,
    sensor: Option<Option<SensorSpec>>,
    criteria: Option<Criteria>,
    traces: Option<TraceSpec>,
    reliability: Option<Option<ReliabilitySpec>>,
    sensitivity: Option<Option<Sensitivity>>,
}

impl Sections {
    /// The campaign, when every section resolved.
    fn campaign(self, raw: &RawCampaign) -> Option<Campaign> {
        let integrator = self.integrator?;
        Some(Campaign {
            name: self.name?,
            scenario: *raw.scenario.get_ref(),
            cases: *raw.cases.get_ref(),
            seed: *raw.seed.get_ref(),
            duration_s: self.duration_s?,
            sampling: sampling(raw),
            rtol: integrator.rtol,
            max_step_s: integrator.max_step_s,
            max_rhs_evals: integrator.max_rhs_evals,
            tolerance_scale: integrator.tolerance_scale,
            method: integrator.method,
            max_case_wall_s: self.max_case_wall_s?,
            base: self.base?,
            dispersions: self.dispersions?,
            sensor: self.sensor?,
            sk_lengths: self.sk_lengths?,
            criteria: self.criteria?,
            traces: self.traces?,
            reliability: self.reliability?,
            sensitivity: self.sensitivity?,
        })
    }
}

fn sampling(raw: &RawCampaign) -> Sampling {
    raw.sampling
        .as_ref()
        .map_or(Sampling::MonteCarlo, |s| *s.get_ref())
}

fn resolve(cx: &Cx, raw: RawCampaign) -> Result<Campaign, CampaignError> {
    let mut p = Problems::default();
    let sections = resolve_sections(cx, &raw, &mut p);
    p.finish()?;
    let campaign = sections.campaign(&raw);
    Ok(campaign.expect("a section that did not resolve left a problem behind"))
}

/// Every section resolved, in the order of the file's format; the problems go to `p`.
fn resolve_sections(cx: &Cx, raw: &RawCampaign, p: &mut Problems) -> Sections {
    let scenario = *raw.scenario.get_ref();
    let name = p.take(resolve_name(cx, &raw.name));
    p.take(check_cases(cx, &raw.cases, sampling(raw)));
    let integrator = resolve_integrator(cx, raw.integrator.as_ref(), scenario, p);
    let max_case_wall_s = p.take(match raw.integrator.as_ref() {
        Some(int) => opt(
            cx,
            &int.get_ref().max_case_wall_s,
            DEFAULT_MAX_CASE_WALL_S,
            "integrator.max_case_wall_s",
            POSITIVE_OR_INF,
        ),
        None => Ok(DEFAULT_MAX_CASE_WALL_S),
    });
    let base = resolve_set(cx, raw, scenario, p);
    let duration_s = base
        .as_ref()
        .and_then(|b| p.take(resolve_duration(cx, raw, scenario, b)));
    let sk_lengths = p.take(resolve_sk_lengths(cx, raw.stationkeeping_lengths.as_ref()));
    let dispersions = match (&base, &sk_lengths) {
        (Some(b), Some(sk)) => Some(resolve_dispersions(cx, raw.dispersions.as_ref(), b, sk, p)),
        _ => None,
    };
    let sensor = match &raw.sensor {
        None => Some(None),
        Some(s) => resolve_sensor(cx, s.get_ref(), p).map(Some),
    };
    let criteria = match &raw.criteria {
        None => Some(Criteria::default()),
        Some(c) => resolve_criteria(cx, c.get_ref(), p),
    };
    let traces = match &raw.traces {
        None => Some(TraceSpec::default()),
        Some(t) => resolve_traces(cx, t.get_ref(), p),
    };
    let sensitivity = match (&dispersions, &sensor, &sk_lengths) {
        (Some(d), Some(s), Some(sk)) => {
            resolve_sensitivity(cx, raw, sampling(raw), d, s.as_ref(), sk, p)
        }
        _ => None,
    };
    if let (Some(d), Some(t)) = (duration_s, &traces) {
        p.take(check_output_sizes(cx, raw, d, t));
    }
    if let (Some(d), Some(Some(s)), Some(int)) = (duration_s, &sensor, &integrator) {
        p.take(check_sensor_rate(cx, raw, d, s, int));
    }
    let reliability = resolve_reliability(cx, raw, sampling(raw), p);
    Sections {
        reliability,
        name,
        integrator,
        max_case_wall_s,
        base,
        duration_s,
        sk_lengths,
        dispersions,
        sensor,
        criteria,
        traces,
        sensitivity,
    }
}

/// `cases`: at least one, and within what the sampling can hold.
fn check_cases(cx: &Cx, cases: &Spanned<u64>, sampling: Sampling) -> Result<(), CampaignError> {
    match cases_problem(*cases.get_ref(), sampling) {
        Some(message) => Err(cx.err(cases.span(), "cases", message)),
        None => Ok(()),
    }
}

/// The name becomes a directory: [A-Za-z0-9_-]+.
fn resolve_name(cx: &Cx, name: &Spanned<String>) -> Result<String, CampaignError> {
    let n = name.get_ref();
    let ok = !n.is_empty()
        && n.chars()
            .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-');
    if !ok {
        return Err(cx.err(
            name.span(),
            "name",
            format!("name must be non-empty and use only [A-Za-z0-9_-] (it names the output directory), got \"{n}\""),
        ));
    }
    Ok(n.clone())
}

/// `[integrator]` over the scenario's defaults; `duration_s` is set apart.
fn resolve_integrator(
    cx: &Cx,
    raw: Option<&Spanned<RawIntegrator>>,
    scenario: Scenario,
    p: &mut Problems,
) -> Option<SimOptions> {
    let mut o = SimOptions::for_scenario(scenario);
    let Some(int) = raw else {
        return Some(o);
    };
    let before = p.0.len();
    let int = int.get_ref();
    o.rtol = p.or(opt(cx, &int.rtol, o.rtol, "integrator.rtol", RTOL), o.rtol);
    let max_step_s = opt(
        cx,
        &int.max_step_s,
        o.max_step_s,
        "integrator.max_step_s",
        POSITIVE_OR_INF,
    );
    o.max_step_s = p.or(max_step_s, o.max_step_s);
    if let Some(m) = &int.max_rhs_evals {
        if *m.get_ref() == 0 {
            p.0.push(cx.err(
                m.span(),
                "integrator.max_rhs_evals",
                "max_rhs_evals must be >= 1, got 0",
            ));
        }
        o.max_rhs_evals = *m.get_ref();
    }
    if let Some(scale) = &int.tolerance_scale {
        o.tolerance_scale = *scale.get_ref();
    }
    if let Some(method) = &int.method {
        o.method = *method.get_ref();
    }
    p.unless_since(before, o)
}

/// The base parameters: the scenario's nominal with `[set]` and `[environment]` applied.
///
/// Each value must be in its range and the whole consistent; `[environment]` takes only the
/// environment's parameters, and no parameter may be in both.
fn resolve_set(cx: &Cx, raw: &RawCampaign, scenario: Scenario, p: &mut Problems) -> Option<Params> {
    let mut base = Params::nominal(scenario);
    let before = p.0.len();
    let mut seen: Vec<&'static ParamSpec> = Vec::new();
    let sections = [("set", &raw.set), ("environment", &raw.environment)];
    for (section, table) in sections {
        for (key, value) in table.iter().flat_map(|t| t.get_ref()) {
            let path = format!("{section}.{}", dotted_key(key.get_ref()));
            let Some(spec) = p.take(known_param(cx, key, &path, &seen, "set")) else {
                continue;
            };
            if let Some(problem) = misplaced(spec, section, &seen) {
                p.0.push(cx.err(key.span(), &path, problem));
                continue;
            }
            seen.push(spec);
            let Number(v, IsBool(boolean)) = *value.get_ref();
            let applied = if boolean {
                base.set_flag(spec.name, v == 1.0)
            } else {
                base.set(spec.name, v)
            };
            p.take(applied.map_err(|e| cx.err(value.span(), &path, e.to_string())));
        }
    }
    if p.0.len() > before {
        return None;
    }
    // Relations between parameters are reported at the first section given.
    let first = sections
        .iter()
        .find_map(|(name, t)| Some((*name, t.as_ref()?.span())));
    if let (Err(e), Some((name, span))) = (base.validate(), first) {
        p.0.push(cx.err(span, name, e.to_string()));
        return None;
    }
    Some(base)
}

/// Why `spec` may not be given in `section` after the parameters `seen`: a parameter outside
/// the environment in `[environment]`, or one already in `[set]`.
fn misplaced(spec: &ParamSpec, section: &str, seen: &[&'static ParamSpec]) -> Option<String> {
    let name = spec.name;
    if section != "environment" {
        return None;
    }
    if !ENVIRONMENT.contains(&name) {
        return Some(format!(
            "{name} is not a parameter of the environment; give it in [set] (`tethermc params` \
             marks the environment's)"
        ));
    }
    seen.iter()
        .any(|s| s.name == name)
        .then(|| format!("{name} is in both [set] and [environment]; give it once"))
}

/// `duration_s`, long enough for the scenario to play out.
///
/// A deployment must finish its transition; a station-keeping run must fill its micro-g
/// window.
fn resolve_duration(
    cx: &Cx,
    raw: &RawCampaign,
    scenario: Scenario,
    base: &Params,
) -> Result<f64, CampaignError> {
    let (long_enough, why): (Box<dyn Fn(f64) -> bool>, String) = match scenario {
        Scenario::Deployment => {
            let t_e = base.decel_start_s();
            let min_s = t_e + DEPLOYMENT_TRIGGER_MARGIN_S + base.transition_s;
            (
                Box::new(move |d| d >= min_s),
                format!(
                    "a deployment needs at least {min_s:.0} s (t_E {t_e:.0} s + {DEPLOYMENT_TRIGGER_MARGIN_S} s + transition_s {} s) to finish the transition",
                    base.transition_s
                ),
            )
        }
        Scenario::Stationkeeping | Scenario::Crawl => {
            let window_s = base.accel_window_s;
            (
                Box::new(move |d| d > window_s),
                format!("a station-keeping run must be longer than accel_window_s = {window_s} s (the residual micro-g window)"),
            )
        }
    };
    match &raw.duration_s {
        Some(d) => {
            let v = *d.get_ref();
            if !v.is_finite() {
                return Err(cx.err(
                    d.span(),
                    "duration_s",
                    format!("duration_s must be a finite number of seconds, got {v}"),
                ));
            }
            if !long_enough(v) {
                return Err(cx.err(
                    d.span(),
                    "duration_s",
                    format!("duration_s = {v:?} s is too short: {why}"),
                ));
            }
            Ok(v)
        }
        None => {
            let v = scenario.nominal_duration_s();
            if !long_enough(v) {
                let span = raw.set.as_ref().map_or(0..0, |s| s.span());
                return Err(cx.err(
                    span,
                    "duration_s",
                    format!("the default duration_s = {v} s is too short for these parameters: {why}; set duration_s"),
                ));
            }
            Ok(v)
        }
    }
}

/// What a case writes must fit in memory and on disk.
///
/// The run length and the sample counts of the series and the traces are bounded.
fn check_output_sizes(
    cx: &Cx,
    raw: &RawCampaign,
    duration_s: f64,
    traces: &TraceSpec,
) -> Result<(), CampaignError> {
    let duration_span = raw.duration_s.as_ref().map_or(0..0, |d| d.span());
    if duration_s > MAX_DURATION_S {
        return Err(cx.err(
            duration_span,
            "duration_s",
            format!(
                "duration_s = {duration_s:?} s is longer than a case may run ({MAX_DURATION_S:.0} \
                 s, about 116 days)"
            ),
        ));
    }
    let raw_traces = raw.traces.as_ref().map(|t| t.get_ref());
    let span_of = |v: Option<&Spanned<f64>>| v.map_or(duration_span.clone(), |v| v.span());
    let interval = traces.series_interval_s;
    if interval > 0.0 && duration_s / interval > MAX_SERIES_SAMPLES {
        return Err(cx.err(
            span_of(raw_traces.and_then(|t| t.series_interval_s.as_ref())),
            "traces.series_interval_s",
            format!(
                "series_interval_s = {interval:?} s over duration_s = {duration_s:?} s is {:.3e} \
                 series rows per case; at most {MAX_SERIES_SAMPLES:.0} (series_interval_s >= \
                 {} s, or 0 for no series)",
                duration_s / interval,
                duration_s / MAX_SERIES_SAMPLES
            ),
        ));
    }
    let samples = duration_s * traces.rate_hz;
    if samples > MAX_TRACE_SAMPLES {
        return Err(cx.err(
            span_of(raw_traces.and_then(|t| t.rate_hz.as_ref())),
            "traces.rate_hz",
            format!(
                "rate_hz = {:?} Hz over duration_s = {duration_s:?} s is {samples:.3e} samples \
                 per trace; at most {MAX_TRACE_SAMPLES:.0} (rate_hz <= {} Hz)",
                traces.rate_hz,
                MAX_TRACE_SAMPLES / duration_s
            ),
        ));
    }
    Ok(())
}

/// A noisy sensor's samples must fit the per-case budget of RHS evaluations.
///
/// It restarts the integrator at every sample, and a restart costs at least one step: 12 RHS
/// evaluations with DOP853, 6 with DOPRI5 (the method `integrator` resolves to at this rate).
fn check_sensor_rate(
    cx: &Cx,
    raw: &RawCampaign,
    duration_s: f64,
    sensor: &SensorSpec,
    integrator: &SimOptions,
) -> Result<(), CampaignError> {
    let samples = duration_s * sensor.rate_hz;
    let per_step = match integrator.method.resolve(1.0 / sensor.rate_hz) {
        Method::Dopri5 => 6,
        Method::Dop853 | Method::Auto => 12,
    };
    let max_rhs_evals = integrator.max_rhs_evals;
    let most = max_rhs_evals as f64 / f64::from(per_step);
    if sensor.is_noisy() && samples > most {
        let table = raw.sensor.as_ref();
        let span = table
            .and_then(|s| s.get_ref().rate_hz.as_ref().map(|r| r.span()))
            .or_else(|| table.map(|s| s.span()))
            .unwrap_or(0..0);
        return Err(cx.err(
            span,
            "sensor.rate_hz",
            format!(
                "rate_hz = {:?} Hz over duration_s = {duration_s:?} s is {samples:.3e} noisy \
                 samples, each restarting the integrator (>= {per_step} RHS evaluations): more \
                 than integrator.max_rhs_evals = {max_rhs_evals} allows (rate_hz <= {:.3e} Hz)",
                sensor.rate_hz,
                most / duration_s
            ),
        ));
    }
    Ok(())
}

fn resolve_sensor(cx: &Cx, s: &RawSensor, p: &mut Problems) -> Option<SensorSpec> {
    let before = p.0.len();
    let zero = || Distribution::Fixed { value: 0.0 };
    let sd = |p: &mut Problems, v: &Option<Spanned<f64>>, key: &str| {
        p.or(opt(cx, v, 0.0, &format!("sensor.{key}"), NON_NEGATIVE), 0.0)
    };
    let bias = |p: &mut Problems, v: &Option<Spanned<RawDistOrNumber>>, key: &str| match v {
        None => zero(),
        Some(v) => p.or(
            absolute_dist(
                cx,
                v,
                &format!("sensor.{key}"),
                "a bias is absolute (its nominal value is 0)",
            ),
            zero(),
        ),
    };
    let spec = SensorSpec {
        rate_hz: p.or(opt(cx, &s.rate_hz, 1.0, "sensor.rate_hz", POSITIVE), 1.0),
        theta_sd_deg: sd(p, &s.theta_sd_deg, "theta_sd_deg"),
        theta_bias_deg: bias(p, &s.theta_bias_deg, "theta_bias_deg"),
        eps_sd_m: sd(p, &s.eps_sd_m, "eps_sd_m"),
        eps_bias_m: bias(p, &s.eps_bias_m, "eps_bias_m"),
        length_sd_m: sd(p, &s.length_sd_m, "length_sd_m"),
        length_bias_m: bias(p, &s.length_bias_m, "length_bias_m"),
    };
    p.unless_since(before, spec)
}

fn resolve_criteria(cx: &Cx, c: &RawCriteria, p: &mut Problems) -> Option<Criteria> {
    let before = p.0.len();
    let d = Criteria::default();
    let mut get = |v: &Option<Spanned<f64>>, default: f64, path: &str, rule: Rule| {
        p.or(opt(cx, v, default, path, rule), default)
    };
    let criteria = Criteria {
        slack_grace_s: get(
            &c.slack_grace_s,
            d.slack_grace_s,
            "criteria.slack_grace_s",
            NON_NEGATIVE,
        ),
        slack_max_duration_s: get(
            &c.slack_max_duration_s,
            d.slack_max_duration_s,
            "criteria.slack_max_duration_s",
            NON_NEGATIVE,
        ),
        overtension_n: get(
            &c.overtension_n,
            d.overtension_n,
            "criteria.overtension_n",
            POSITIVE,
        ),
        libration_deg: get(
            &c.libration_deg,
            d.libration_deg,
            "criteria.libration_deg",
            POSITIVE,
        ),
        microg_g: get(&c.microg_g, d.microg_g, "criteria.microg_g", POSITIVE),
    };
    p.unless_since(before, criteria)
}

fn resolve_traces(cx: &Cx, t: &RawTraces, p: &mut Problems) -> Option<TraceSpec> {
    let before = p.0.len();
    let d = TraceSpec::default();
    let rate_hz = p.or(
        opt(cx, &t.rate_hz, d.rate_hz, "traces.rate_hz", POSITIVE),
        d.rate_hz,
    );
    let series_interval_s = p.or(
        opt(
            cx,
            &t.series_interval_s,
            d.series_interval_s,
            "traces.series_interval_s",
            NON_NEGATIVE,
        ),
        d.series_interval_s,
    );
    let traces = TraceSpec {
        rate_hz,
        nominal: t.nominal.as_ref().map_or(d.nominal, |n| *n.get_ref()),
        failed_max: t.failed_max.as_ref().map_or(d.failed_max, |n| *n.get_ref()),
        worst: t.worst.as_ref().map_or(d.worst, |n| *n.get_ref()),
        series_interval_s,
    };
    p.unless_since(before, traces)
}
