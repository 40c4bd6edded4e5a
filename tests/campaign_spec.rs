//! Campaign files: the shipped ones load and round-trip; every class of bad input is an error
//! naming the file, line, column and field.

use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use std::fmt::Write as _;
use std::panic;

#[path = "common/campaign_property.rs"]
mod campaign_property;
#[path = "common/shipped.rs"]
mod shipped;
use campaign_property::Outcome;
use shipped::shipped;
use std::path::Path;
use tethermc::campaign::dist::Distribution;
use tethermc::campaign::sampling::Sampler;
use tethermc::campaign::spec::{Campaign, CampaignError, Criteria, Sampling, SkLengths, TraceSpec};
use tethermc::physics::params::{Params, Range as ParamRange, Scenario};
use tethermc::physics::sim::{ToleranceScale, MIN_RTOL};
use tethermc::physics::stepping::Method;

const ORIGIN: &str = "campaigns/bad.toml";

/// A valid campaign to append to: 4 lines.
const BASE: &str = "name = \"t\"\nscenario = \"deployment\"\ncases = 10\nseed = 1\n";

fn parse(text: &str) -> Campaign {
    Campaign::parse(text, ORIGIN).unwrap_or_else(|e| panic!("{e}\n--- input:\n{text}"))
}

/// The error for `text`, checked to be an `Invalid` at the 1-based line and column of the
/// last occurrence of `at` in `text` (the bad part is appended last), naming `field`; returns the message.
fn invalid(text: &str, at: &str, field: &str) -> String {
    let e = Campaign::parse(text, ORIGIN).expect_err(text);
    let shown = e.to_string();
    let pos = text
        .rfind(at)
        .unwrap_or_else(|| panic!("'{at}' not in the input"));
    let line = text[..pos].matches('\n').count() + 1;
    let column = pos - text[..pos].rfind('\n').map_or(0, |i| i + 1) + 1;
    match e {
        CampaignError::Invalid {
            origin,
            line: l,
            column: c,
            field: f,
            message,
        } => {
            assert_eq!(origin, ORIGIN, "{shown}");
            assert_eq!((l, c), (line, column), "position of '{at}': {shown}");
            assert_eq!(f, field, "{shown}");
            assert_eq!(
                shown,
                format!("{ORIGIN}:{line}:{column}: {field}: {message}")
            );
            message
        }
        other => panic!("expected Invalid, got {other}"),
    }
}

#[test]
fn every_shipped_campaign_loads() {
    let files = shipped();
    let names: Vec<String> = files
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for expected in [
        "quickstart",
        "deployment-dispersion",
        "stationkeeping-noise",
        "slack-hunt",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "{expected} in {names:?}"
        );
    }
    for path in &files {
        let c = Campaign::load(path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            c.name,
            path.file_stem().unwrap().to_string_lossy(),
            "a campaign's name matches its file name"
        );
        assert!(!c.dispersions.is_empty(), "{}", c.name);
    }
    let quick =
        Campaign::load(&files[names.iter().position(|n| n == "quickstart").unwrap()]).unwrap();
    assert_eq!(quick.scenario, Scenario::Deployment);
    assert!((100..=1000).contains(&quick.cases));
    let noise = Campaign::load(
        &files[names
            .iter()
            .position(|n| n == "stationkeeping-noise")
            .unwrap()],
    )
    .unwrap();
    assert_eq!(noise.scenario, Scenario::Stationkeeping);
    assert!(noise.sensor.is_some());
    assert!(matches!(noise.sk_lengths, SkLengths::Trimmed { .. }));
}

#[test]
fn to_toml_round_trips_to_an_equal_campaign() {
    let mut campaigns: Vec<Campaign> = shipped()
        .iter()
        .map(|p| Campaign::load(p).unwrap())
        .collect();
    campaigns.push(parse(&format!(
        "{BASE}[set]\nea2_n = 60000\ndampers_on = false\nk_theta_per_rad = 0.5\n\
         [sensor]\nrate_hz = 2.5\ntheta_sd_deg = 0.01\ntheta_bias_deg = 0.003\n\
         eps_bias_m = {{ dist = \"lognormal\", median = 0.01, sigma = 0.5 }}\n\
         [integrator]\nmax_step_s = 50\n"
    )));
    for c in &campaigns {
        let text = c.to_toml();
        let back = Campaign::parse(&text, "resolved.toml")
            .unwrap_or_else(|e| panic!("{e}\n--- resolved:\n{text}"));
        assert_eq!(&back, c, "{}", c.name);
        assert_eq!(back.to_toml(), text, "to_toml is a fixed point");
        assert_eq!(back.hash(), c.hash());
    }
}

#[test]
fn the_hash_ignores_formatting_and_defaults_but_not_content() {
    let a = parse(BASE);
    let b = parse(
        "# a comment\nseed = 1\nname = 't'\n\ncases = 10\nscenario = \"deployment\"\nduration_s = 20000.0\n[criteria]\nmicrog_g = 1e-8\n",
    );
    assert_eq!(a, b);
    assert_eq!(a.hash(), b.hash());
    assert_eq!(a.hash().len(), 16);
    assert!(a.hash().chars().all(|c| c.is_ascii_hexdigit()));
    let c = parse(&BASE.replace("seed = 1", "seed = 2"));
    assert_ne!(a.hash(), c.hash());
    let d = parse(&format!("{BASE}[set]\nm2_kg = 5001\n"));
    assert_ne!(a.hash(), d.hash());
}

#[test]
fn the_tolerance_scale_is_read_written_and_hashed_only_when_not_the_default() {
    let default = parse(BASE);
    assert_eq!(default.tolerance_scale, ToleranceScale::Current);
    assert!(!default.to_toml().contains("tolerance_scale"));
    let current = parse(&format!(
        "{BASE}[integrator]\ntolerance_scale = \"current\"\n"
    ));
    assert_eq!(current.hash(), default.hash());
    let start = parse(&format!(
        "{BASE}[integrator]\ntolerance_scale = \"start\"\n"
    ));
    assert_eq!(start.tolerance_scale, ToleranceScale::Start);
    assert_eq!(start.sim_options().tolerance_scale, ToleranceScale::Start);
    assert_ne!(start.hash(), default.hash());
    assert_eq!(parse(&start.to_toml()), start);
    let bad = format!("{BASE}[integrator]\ntolerance_scale = \"initial\"\n");
    let message = invalid(&bad, "\"initial\"", "integrator.tolerance_scale");
    assert!(message.contains("`current` or `start`"), "{message}");
}

#[test]
fn the_method_is_read_written_and_hashed_only_when_not_the_default() {
    let default = parse(BASE);
    assert_eq!(default.method, Method::Auto);
    assert!(!default.to_toml().contains("method"));
    for (name, method) in [("dop853", Method::Dop853), ("dopri5", Method::Dopri5)] {
        let c = parse(&format!("{BASE}[integrator]\nmethod = \"{name}\"\n"));
        assert_eq!(c.sim_options().method, method);
        assert_ne!(c.hash(), default.hash());
        assert_eq!(parse(&c.to_toml()), c);
    }
    let bad = format!("{BASE}[integrator]\nmethod = \"rk4\"\n");
    let message = invalid(&bad, "\"rk4\"", "integrator.method");
    assert!(message.contains("`dop853`"), "{message}");
}

#[test]
fn changes_since_names_every_changed_setting_and_nothing_else() {
    let before = parse(&format!(
        "{BASE}[dispersions]\nm1_kg = {{ dist = \"normal\", mean = 1.0, sd = 0.01, relative = true }}\n"
    ));
    assert!(before.changes_since(&before.to_toml()).is_empty());
    let after = parse(
        "name = \"t\"\nscenario = \"deployment\"\ncases = 20\nseed = 1\n[integrator]\nrtol = 1e-10\n\
         [dispersions]\nm1_kg = { dist = \"normal\", mean = 1.0, sd = 0.02, relative = true }\n\
         m3_kg = { dist = \"uniform\", low = 0.99, high = 1.01, relative = true }\n",
    );
    let changes = after.changes_since(&before.to_toml());
    assert_eq!(changes.len(), 4, "{changes:#?}");
    assert!(
        changes.contains(&"cases: 10 -> 20".to_string()),
        "{changes:#?}"
    );
    assert!(
        changes.contains(&"integrator.rtol: 1e-9 -> 1e-10".to_string()),
        "{changes:#?}"
    );
    let m1 = changes
        .iter()
        .find(|c| c.starts_with("dispersions.m1_kg: "))
        .unwrap();
    assert!(m1.contains("sd = 0.01") && m1.contains("sd = 0.02"), "{m1}");
    let m3 = changes
        .iter()
        .find(|c| c.starts_with("dispersions.m3_kg: "))
        .unwrap();
    assert!(m3.contains("(absent) -> {"), "{m3}");
}

#[test]
fn defaults_fill_a_minimal_file() {
    let c = parse(BASE);
    assert_eq!(c.name, "t");
    assert_eq!((c.cases, c.seed), (10, 1));
    assert_eq!(c.duration_s, Scenario::Deployment.nominal_duration_s());
    assert_eq!(c.sampling, Sampling::MonteCarlo);
    assert_eq!(c.rtol, 1e-9);
    assert_eq!(c.max_step_s, f64::INFINITY);
    assert_eq!(c.max_rhs_evals, 5_000_000);
    assert_eq!(c.base, Params::nominal(Scenario::Deployment));
    assert!(c.dispersions.is_empty() && c.sensor.is_none());
    assert_eq!(c.sk_lengths, SkLengths::Design);
    assert_eq!(c.criteria, Criteria::default());
    assert_eq!(
        c.criteria,
        Criteria {
            slack_grace_s: 0.0,
            slack_max_duration_s: 0.0,
            overtension_n: 2000.0,
            libration_deg: 10.0,
            microg_g: 1e-8,
        }
    );
    assert_eq!(
        c.traces,
        TraceSpec {
            rate_hz: 1.0,
            nominal: true,
            failed_max: 20,
            worst: 3,
            series_interval_s: 100.0,
        }
    );
    assert!(c.input_names().is_empty());
    let o = c.sim_options();
    assert_eq!(
        (o.duration_s, o.rtol, o.max_step_s, o.max_rhs_evals),
        (20_000.0, 1e-9, f64::INFINITY, 5_000_000)
    );
    let sk = parse(&BASE.replace("deployment", "stationkeeping"));
    assert_eq!(sk.duration_s, 14_000.0);
    assert_eq!(sk.base.theta_i_deg, 1.0);
}

#[test]
fn the_issue_example_resolves_as_documented() {
    let text = r#"name = "quickstart"
scenario = "deployment"
cases = 300
seed = 42
duration_s = 20000
sampling = "latin_hypercube"
[integrator]
rtol = 1e-9
max_step_s = 100.0
max_rhs_evals = 2000000
[set]
theta_i_deg = 30
[dispersions]
m1_kg = { dist = "normal", sd = 0.01, relative = true }
ea_n  = { dist = "uniform", low = 0.95, high = 1.05, relative = true }
theta_i_deg = { dist = "truncated_normal", mean = 30, sd = 1, low = 28, high = 32 }
m3_kg = { dist = "lognormal", sigma = 0.01 }
[sensor]
rate_hz = 1.0
theta_sd_deg = 0.01
theta_bias_deg = { dist = "normal", mean = 0, sd = 0.005 }
eps_sd_m = 0.005
eps_bias_m = 0.0
length_sd_m = 0.0
length_bias_m = 0.0
[stationkeeping_lengths]
mode = "trimmed"
mass_estimate_error = { dist = "normal", sd = 0.001 }
[criteria]
slack_grace_s = 10.0
slack_max_duration_s = 5.0
overtension_n = 1500.0
libration_deg = 6.0
microg_g = 1e-7
[traces]
rate_hz = 0.5
nominal = false
failed_max = 7
worst = 2
"#;
    let c = parse(text);
    assert_eq!(c.sampling, Sampling::LatinHypercube);
    assert_eq!((c.max_step_s, c.max_rhs_evals), (100.0, 2_000_000));
    let names: Vec<&str> = c.dispersions.iter().map(|d| d.name.as_str()).collect();
    assert_eq!(
        names,
        ["ea_n", "m1_kg", "m3_kg", "theta_i_deg"],
        "sorted by name"
    );
    let by = |n: &str| c.dispersions.iter().find(|d| d.name == n).unwrap();
    // Relative: factors, the mean defaulting to 1.
    assert!(by("m1_kg").relative);
    assert_eq!(
        by("m1_kg").dist,
        Distribution::Normal {
            mean: 1.0,
            sd: 0.01
        }
    );
    // Absolute: the median defaults to the nominal value.
    assert!(!by("m3_kg").relative);
    assert_eq!(
        by("m3_kg").dist,
        Distribution::LogNormal {
            median: 9060.0,
            sigma: 0.01
        }
    );
    assert_eq!(
        by("theta_i_deg").dist,
        Distribution::TruncatedNormal {
            mean: 30.0,
            sd: 1.0,
            low: 28.0,
            high: 32.0
        }
    );
    let s = c.sensor.as_ref().unwrap();
    assert_eq!(s.theta_sd_deg, 0.01);
    assert_eq!(
        s.theta_bias_deg,
        Distribution::Normal {
            mean: 0.0,
            sd: 0.005
        }
    );
    assert_eq!(s.eps_bias_m, Distribution::Fixed { value: 0.0 });
    assert_eq!(
        c.sk_lengths,
        SkLengths::Trimmed {
            mass_error: Distribution::Normal {
                mean: 0.0,
                sd: 0.001
            }
        }
    );
    assert_eq!(c.criteria.slack_max_duration_s, 5.0);
    assert_eq!(c.traces.failed_max, 7);
    assert!(!c.traces.nominal);
    assert_eq!(
        c.input_names(),
        [
            "ea_n",
            "m1_kg",
            "m3_kg",
            "theta_i_deg",
            "sensor_theta_bias_deg",
            "sensor_eps_bias_m",
            "sensor_length_bias_m",
            "m1_estimate_error",
            "m3_estimate_error",
            "l_sk2_m",
        ]
    );
}

#[test]
fn set_overrides_the_nominal_and_relative_dispersions_scale_it() {
    let c = parse(&format!(
        "{BASE}[set]\nm1_kg = 100000\ndampers_on = false\nea_n = 50000\n[dispersions]\nm1_kg = {{ dist = \"normal\", sd = 0.01, relative = true }}\n"
    ));
    assert_eq!(c.base.m1_kg, 100_000.0);
    assert!(!c.base.dampers_on);
    assert_eq!((c.base.ea1_n, c.base.ea2_n), (50_000.0, 50_000.0));
    assert_eq!(c.base.m3_kg, 9_060.0);
}

// ---------------------------------------------------------------------------------------------
// Bad input: one test per class, with the exact position and field.

#[test]
fn unknown_key_at_top_level() {
    let text = format!("{BASE}atoll = 1\n");
    let m = invalid(&text, "atoll", "atoll");
    assert!(m.contains("unknown field `atoll`"), "{m}");
    assert!(m.contains("`cases`"), "the valid keys are listed: {m}");
    // Line 5, column 1, as a user would count.
    let e = Campaign::parse(&text, ORIGIN).unwrap_err().to_string();
    assert!(e.starts_with("campaigns/bad.toml:5:1: atoll: "), "{e}");
}

#[test]
fn unknown_key_inside_a_table() {
    let text = format!("{BASE}[integrator]\nrtol = 1e-8\nrtoll = 1e-9\n");
    let m = invalid(&text, "rtoll", "integrator.rtoll");
    assert!(m.contains("unknown field `rtoll`"), "{m}");
    assert!(m.ends_with("(did you mean `rtol`?)"), "{m}");
    let e = Campaign::parse(&text, ORIGIN).unwrap_err().to_string();
    assert!(
        e.starts_with("campaigns/bad.toml:7:1: integrator.rtoll: "),
        "{e}"
    );

    let text = format!("{BASE}[criteria]\nmicro_g = 1e-8\n");
    let m = invalid(&text, "micro_g", "criteria.micro_g");
    assert!(m.ends_with("(did you mean `microg_g`?)"), "{m}");
    let text = format!("{BASE}[critera]\nmicrog_g = 1e-8\n");
    let m = invalid(&text, "critera", "critera");
    assert!(m.ends_with("(did you mean `criteria`?)"), "{m}");
    let text = format!("{BASE}[sensor]\nrate = 1\n");
    invalid(&text, "rate", "sensor.rate");
}

#[test]
fn unknown_key_inside_a_distribution() {
    let text = format!("{BASE}[dispersions]\nm1_kg = {{ dist = \"normal\", sdd = 0.01 }}\n");
    let m = invalid(&text, "sdd", "dispersions.m1_kg.sdd");
    assert!(m.contains("unknown field `sdd`"), "{m}");
    let e = Campaign::parse(&text, ORIGIN).unwrap_err().to_string();
    assert!(
        e.starts_with("campaigns/bad.toml:6:28: dispersions.m1_kg.sdd: "),
        "{e}"
    );
    // A field of another distribution.
    let text =
        format!("{BASE}[dispersions]\nm1_kg = {{ dist = \"normal\", sd = 0.01, low = 3 }}\n");
    let m = invalid(&text, "3 }", "dispersions.m1_kg.low");
    assert!(m.contains("low does not apply to dist = \"normal\""), "{m}");
    // An unknown distribution.
    let text = format!("{BASE}[dispersions]\nm1_kg = {{ dist = \"gaussian\", sd = 0.01 }}\n");
    let m = invalid(&text, "\"gaussian\"", "dispersions.m1_kg.dist");
    assert!(m.contains("truncated_normal"), "{m}");
    // A required field missing.
    let text = format!("{BASE}[dispersions]\nm1_kg = {{ dist = \"normal\" }}\n");
    let m = invalid(&text, "{ dist", "dispersions.m1_kg.sd");
    assert!(m.contains("needs sd"), "{m}");
}

#[test]
fn wrong_types() {
    let text = BASE.replace("cases = 10", "cases = \"many\"");
    let m = invalid(&text, "\"many\"", "cases");
    assert!(m.contains("invalid type: string \"many\""), "{m}");
    // Said in the file's terms, not Rust's (u64).
    let text = BASE.replace("cases = 10", "cases = -3");
    let m = invalid(&text, "-3", "cases");
    assert!(m.ends_with("expected a whole number, 0 or more"), "{m}");
    let text = BASE.replace("cases = 10", "cases = 2.5");
    let m = invalid(&text, "2.5", "cases");
    assert!(m.ends_with("expected a whole number, 0 or more"), "{m}");
    let text = format!("{BASE}duration_s = \"long\"\n");
    invalid(&text, "\"long\"", "duration_s");
    let text = format!("{BASE}[dispersions]\nm1_kg = 5\n");
    let m = invalid(&text, "5\n", "dispersions.m1_kg");
    assert!(m.contains("distribution table"), "{m}");
    let text = format!("{BASE}[dispersions]\nm1_kg = {{ dist = \"normal\", sd = \"big\" }}\n");
    invalid(&text, "\"big\"", "dispersions.m1_kg.sd");
    let text = format!("{BASE}[traces]\nnominal = 1\n");
    invalid(&text, "1\n", "traces.nominal");
    let text = format!("{BASE}[set]\nm1_kg = \"heavy\"\n");
    invalid(&text, "\"heavy\"", "set.m1_kg");
    // true/false is a flag's value, not 1 kg.
    let text = format!("{BASE}[set]\nm1_kg = true\n");
    let m = invalid(&text, "true", "set.m1_kg");
    assert!(m.contains("m1_kg takes a number (kg)"), "{m}");
    let text = BASE.replace("\"deployment\"", "\"orbit\"");
    let m = invalid(&text, "\"orbit\"", "scenario");
    assert!(m.contains("stationkeeping"), "{m}");
    let text = format!("{BASE}sampling = \"halton\"\n");
    invalid(&text, "\"halton\"", "sampling");
}

#[test]
fn negative_sd() {
    let text = format!("{BASE}[dispersions]\nm1_kg = {{ dist = \"normal\", sd = -1 }}\n");
    let m = invalid(&text, "-1", "dispersions.m1_kg.sd");
    assert_eq!(m, "sd must be >= 0, got -1");
    let e = Campaign::parse(&text, ORIGIN).unwrap_err().to_string();
    assert_eq!(
        e,
        "campaigns/bad.toml:6:33: dispersions.m1_kg.sd: sd must be >= 0, got -1"
    );
    let text = format!("{BASE}[sensor]\ntheta_sd_deg = -0.1\n");
    invalid(&text, "-0.1", "sensor.theta_sd_deg");
    let text = format!("{BASE}[dispersions]\nm1_kg = {{ dist = \"lognormal\", sigma = -0.1 }}\n");
    invalid(&text, "-0.1", "dispersions.m1_kg.sigma");
}

#[test]
fn low_not_below_high() {
    let text = format!(
        "{BASE}[dispersions]\nea_n = {{ dist = \"uniform\", low = 1.05, high = 0.95, relative = true }}\n"
    );
    let m = invalid(&text, "0.95", "dispersions.ea_n.high");
    assert!(m.contains("low must be < high"), "{m}");
    let text = format!(
        "{BASE}[dispersions]\ntheta_i_deg = {{ dist = \"truncated_normal\", sd = 1, low = 31, high = 31 }}\n"
    );
    invalid(&text, "31 }", "dispersions.theta_i_deg.high");
}

#[test]
fn truncation_excluding_everything() {
    let text = format!(
        "{BASE}[dispersions]\ntheta_i_deg = {{ dist = \"truncated_normal\", mean = 30, sd = 0.1, low = 40, high = 50 }}\n"
    );
    let m = invalid(&text, "{ dist", "dispersions.theta_i_deg");
    assert!(m.contains("excludes practically everything"), "{m}");
    // The window's probability as a number a reader takes in: 0 here (100 sd away), two
    // figures when it is tiny but not zero (sd 1: 10 to 20 sd away, P ~ 7.6e-24).
    assert!(m.contains("holds P = 0 of normal"), "{m}");
    let m = invalid(
        &text.replace("sd = 0.1", "sd = 1"),
        "{ dist",
        "dispersions.theta_i_deg",
    );
    assert!(m.contains("holds P = 7.6e-24 of normal"), "{m}");
}

#[test]
fn distributions_entirely_outside_the_parameter_range() {
    // theta_i_deg must lie in (-60, 60) deg.
    let text = format!(
        "{BASE}[dispersions]\ntheta_i_deg = {{ dist = \"uniform\", low = 70, high = 80 }}\n"
    );
    let m = invalid(&text, "{ dist", "dispersions.theta_i_deg");
    assert_eq!(
        m,
        "every value this distribution gives theta_i_deg (70 to 80 deg) is outside its range \
         (in (-60, 60)): every case would be rejected"
    );
    // The open end counts: uniform draws on [60, 61) are all outside.
    let text = format!(
        "{BASE}[dispersions]\ntheta_i_deg = {{ dist = \"uniform\", low = 60, high = 61 }}\n"
    );
    invalid(&text, "{ dist", "dispersions.theta_i_deg");
    // Relative: factors -2 to -1 of a positive mass.
    let text = format!(
        "{BASE}[dispersions]\nm1_kg = {{ dist = \"uniform\", low = -2, high = -1, relative = true }}\n"
    );
    let m = invalid(&text, "{ dist", "dispersions.m1_kg");
    assert!(
        m.contains("(-181200 to -90600 kg, the nominal 90600 kg times the draw)")
            && m.contains("(> 0)"),
        "{m}"
    );
    let text = format!(
        "{BASE}[dispersions]\nea_n = {{ dist = \"truncated_normal\", mean = -1, sd = 1, low = -3, high = 0 }}\n"
    );
    invalid(&text, "{ dist", "dispersions.ea_n");
    // Partly outside: the cases outside are rejected one by one, the campaign runs.
    for dist in [
        "theta_i_deg = { dist = \"uniform\", low = 50, high = 70 }",
        "theta_i_deg = { dist = \"normal\", mean = 30, sd = 40 }",
        "m1_kg = { dist = \"normal\", sd = 2, relative = true }",
        "m1_kg = { dist = \"lognormal\", sigma = 0.1, relative = true }",
    ] {
        parse(&format!("{BASE}[dispersions]\n{dist}\n"));
    }
}

#[test]
fn duplicate_keys_are_named() {
    let text = format!("{BASE}seed = 8\n");
    let m = invalid(&text, "seed = 8", "seed");
    assert_eq!(
        m,
        "duplicate key `seed`: it is set earlier in the same table"
    );
    let text =
        format!("{BASE}[dispersions]\nm1_kg = {{ dist = \"normal\", sd = 0.1, sd = 0.2 }}\n");
    invalid(&text, "sd = 0.2", "dispersions.m1_kg.sd");
    let one = "m3_kg = { dist = \"normal\", sd = 0.1 }";
    let text = format!("{BASE}[dispersions]\n{one}\n{one}\n");
    invalid(&text, one, "dispersions.m3_kg");
    // A header with a comment after it, as the format's own example writes them.
    let text = format!("{BASE}[dispersions]   # what varies\n{one}\n{one}\n");
    invalid(&text, one, "dispersions.m3_kg");
    // A table given twice.
    let text = format!("{BASE}[dispersions]\n{one}\n[dispersions]\n");
    let m = invalid(&text, "dispersions]\n", "dispersions");
    assert_eq!(m, "table `[dispersions]` is defined twice");
    // A multi-line inline table, and a dotted key.
    let text =
        format!("{BASE}[dispersions]\nm1_kg = {{ dist = \"normal\",\n  sd = 0.1,\n  sd = 0.2 }}\n");
    invalid(&text, "sd = 0.2", "dispersions.m1_kg.sd");
    let text = format!("{BASE}[set]\nm1_kg = 9e4\n[dispersions]\nm1_kg.dist = \"normal\"\nm1_kg.sd = 0.1\nm1_kg.sd = 0.2\n");
    invalid(&text, "sd = 0.2", "dispersions.m1_kg.sd");
}

#[test]
fn a_table_where_a_number_goes_says_so() {
    let text = format!(
        "{BASE}[sensor]\nrate_hz = 1.0\ntheta_sd_deg = {{ dist = \"normal\", sd = 1e-3 }}\n"
    );
    let m = invalid(&text, "{ dist", "sensor.theta_sd_deg");
    assert!(m.starts_with("expected a number here, not a table"), "{m}");
    let text = format!("{BASE}[set]\nm1_kg = {{ dist = \"normal\", sd = 0.01 }}\n");
    let m = invalid(&text, "{ dist", "set.m1_kg");
    assert!(m.contains("distribution goes under [dispersions]"), "{m}");
    // Inside [dispersions] tables belong; a table inside a distribution is said as serde says.
    let text = format!("{BASE}[dispersions]\nm1_kg = {{ dist = \"normal\", sd = {{ a = 1 }} }}\n");
    let m = Campaign::parse(&text, ORIGIN).unwrap_err().to_string();
    assert!(!m.contains("only [dispersions]"), "{m}");
}

#[test]
fn likely_mistakes_are_warnings() {
    let warnings = |scenario: &str, dispersions: &str| {
        let text = BASE.replace("\"deployment\"", &format!("\"{scenario}\""));
        parse(&format!("{text}[dispersions]\n{dispersions}\n")).warnings()
    };
    // A deployment parameter in station-keeping.
    let w = warnings(
        "stationkeeping",
        "reel_speed_factor1 = { dist = \"uniform\", low = 0.9, high = 1.1 }",
    );
    assert_eq!(w.len(), 1);
    assert!(
        w[0].starts_with(
            "dispersions.reel_speed_factor1: the stationkeeping scenario does not use"
        ),
        "{w:?}"
    );
    // Factors and fractions without relative = true.
    let w = warnings(
        "deployment",
        "ea1_n = { dist = \"uniform\", low = 0.9, high = 1.1 }",
    );
    assert!(
        w.len() == 1 && w[0].contains("add relative = true") && w[0].contains("61645"),
        "{w:?}"
    );
    let w = warnings("deployment", "m1_kg = { dist = \"normal\", sd = 0.01 }");
    assert!(
        w.len() == 1 && w[0].contains("a spread of 0.01 kg"),
        "{w:?}"
    );
    // Located as errors are, at the key (BASE is 4 lines, then the table header).
    let text = format!("{BASE}[dispersions]\nm1_kg = {{ dist = \"normal\", sd = 0.01 }}\n");
    assert_eq!(
        parse(&text).warnings_at("w.toml", &text),
        [format!("w.toml:6:1: {}", w[0])]
    );
    // Several, in the order of the file (not of the parameter names).
    let text = format!(
        "{BASE}[dispersions]\nm3_kg = {{ dist = \"normal\", sd = 0.01 }}\n\
         m1_kg = {{ dist = \"normal\", sd = 0.01 }}\n"
    );
    let lines: Vec<String> = parse(&text)
        .warnings_at("w.toml", &text)
        .iter()
        .map(|w| w.split(": ").next().unwrap().to_string())
        .collect();
    assert_eq!(lines, ["w.toml:6:1", "w.toml:7:1"]);
    // What is meant as written.
    for d in [
        "ea1_n = { dist = \"uniform\", low = 0.9, high = 1.1, relative = true }",
        "ea1_n = { dist = \"uniform\", low = 55000, high = 65000 }",
        "theta_i_deg = { dist = \"normal\", sd = 1 }",
        "eps_i_m = { dist = \"normal\", sd = 0.01 }",
        "reel_speed_factor = { dist = \"uniform\", low = 0.9, high = 1.1 }",
        "altitude_m = { dist = \"normal\", sd = 1000 }",
    ] {
        assert_eq!(warnings("deployment", d), Vec::<String>::new(), "{d}");
    }
    for path in shipped() {
        let c = Campaign::load(&path).unwrap();
        assert_eq!(c.warnings(), Vec::<String>::new(), "{}", path.display());
    }
}

#[test]
fn zero_cases() {
    let text = BASE.replace("cases = 10", "cases = 0");
    let m = invalid(&text, "0\n", "cases");
    assert_eq!(m, "cases must be >= 1, got 0");
    let e = Campaign::parse(&text, ORIGIN).unwrap_err().to_string();
    assert_eq!(
        e,
        "campaigns/bad.toml:3:9: cases: cases must be >= 1, got 0"
    );
}

#[test]
fn duration_too_short_for_the_scenario() {
    // Deployment: t_E (4,478 s) + 1,000 s + transition (2,000 s) = 7,478 s at the least.
    let text = format!("{BASE}duration_s = 7000\n");
    let m = invalid(&text, "7000", "duration_s");
    assert!(m.contains("too short"), "{m}");
    assert!(m.contains("4478"), "{m}");
    parse(&format!("{BASE}duration_s = 7500\n"));
    // Station-keeping: longer than the micro-g window.
    let sk = BASE.replace("deployment", "stationkeeping");
    let text = format!("{sk}duration_s = 1000\n");
    let m = invalid(&text, "1000", "duration_s");
    assert!(m.contains("accel_window_s"), "{m}");
    parse(&format!("{sk}duration_s = 1001\n"));
    // A [set] that makes the default duration too short.
    let text = format!("{BASE}[set]\nl_i1_m = 0.001\n");
    let m = invalid(&text, "[set]", "duration_s");
    assert!(m.contains("default duration_s"), "{m}");
    let text = format!("{BASE}duration_s = inf\n");
    invalid(&text, "inf", "duration_s");
}

#[test]
fn what_a_case_writes_is_bounded() {
    use tethermc::campaign::spec::{MAX_DURATION_S, MAX_SERIES_SAMPLES, MAX_TRACE_SAMPLES};
    // The run length: any bound must keep the 20,000-s deployment and day-long runs.
    const { assert!(MAX_DURATION_S >= 86_400.0) };
    let m = invalid(
        &format!("{BASE}duration_s = 1e300\n"),
        "1e300",
        "duration_s",
    );
    assert!(m.contains("1e300 s is longer than a case may run"), "{m}");
    parse(&format!(
        "{BASE}duration_s = {MAX_DURATION_S}\n[traces]\nseries_interval_s = 0\nrate_hz = 0.01\n"
    ));
    // Series rows per case (default duration 20,000 s).
    let at = |interval: f64| format!("{BASE}[traces]\nseries_interval_s = {interval:?}\n");
    let least = 20_000.0 / MAX_SERIES_SAMPLES;
    parse(&at(least));
    for interval in [0.5 * least, 1e-300] {
        let m = invalid(
            &at(interval),
            &format!("{interval:?}"),
            "traces.series_interval_s",
        );
        assert!(
            m.contains(&format!("series_interval_s >= {least} s")),
            "{m}"
        );
    }
    // Trace samples.
    let at = |rate: f64| format!("{BASE}[traces]\nrate_hz = {rate:?}\n");
    let most = MAX_TRACE_SAMPLES / 20_000.0;
    parse(&at(most));
    let m = invalid(
        &at(2.0 * most),
        &format!("{:?}", 2.0 * most),
        "traces.rate_hz",
    );
    assert!(m.contains(&format!("rate_hz <= {most} Hz")), "{m}");
    // A noisy sensor restarts the integrator at every sample: a step each at least, 6
    // evaluations with DOPRI5 (which `auto` takes at these rates), within the per-case budget
    // (5e6 by default: 833,333 samples, 41.7 Hz over 20,000 s); 12 with DOP853 (20.8 Hz).
    let sensor = |rate: &str, sd: &str| format!("{BASE}[sensor]\nrate_hz = {rate}\n{sd}\n");
    let m = invalid(&sensor("1e4", "eps_sd_m = 0.01"), "1e4", "sensor.rate_hz");
    assert!(m.contains("rate_hz <= 4.167e1 Hz"), "{m}");
    assert!(m.contains(">= 6 RHS evaluations"), "{m}");
    parse(&sensor("40", "eps_sd_m = 0.01"));
    let dop853 = |rate: &str| sensor(rate, "eps_sd_m = 0.01\n[integrator]\nmethod = \"dop853\"");
    let m = invalid(&dop853("40"), "40", "sensor.rate_hz");
    assert!(m.contains("rate_hz <= 2.083e1 Hz"), "{m}");
    parse(&dop853("20"));
    // A bias alone is applied once: the integrator does not restart.
    parse(&sensor("1e4", "eps_bias_m = 0.01"));
    // A duration set long leaves the trace rate to blame, at the duration.
    let text = format!("{BASE}duration_s = 5e6\n");
    invalid(&text, "5e6", "traces.rate_hz");
}

#[test]
fn unknown_parameter_names() {
    let text = format!("{BASE}[set]\nm4_kg = 1\n");
    let m = invalid(&text, "m4_kg", "set.m4_kg");
    assert!(m.contains("unknown parameter 'm4_kg'"), "{m}");
    for spec in Params::table() {
        assert!(m.contains(spec.name), "lists {}: {m}", spec.name);
    }
    let text = format!("{BASE}[dispersions]\nmass1 = {{ dist = \"normal\", sd = 1 }}\n");
    let m = invalid(&text, "mass1", "dispersions.mass1");
    assert!(m.contains("valid parameters: m1_kg"), "{m}");
}

#[test]
fn non_physical_fixed_values() {
    let text = format!("{BASE}[set]\nm1_kg = -1\n");
    let m = invalid(&text, "-1", "set.m1_kg");
    assert_eq!(m, "parameter m1_kg = -1 is not physical: it must be > 0");
    let text = format!("{BASE}[set]\ntheta_i_deg = 75\n");
    invalid(&text, "75", "set.theta_i_deg");
    let text = format!("{BASE}[set]\ndampers_on = 0.5\n");
    invalid(&text, "0.5", "set.dampers_on");
    // Consistent ranges, inconsistent together: reported at the [set] table.
    let text = format!("{BASE}[set]\nl_e1_m = 10\n");
    let m = invalid(&text, "[set]", "set");
    assert!(m.contains("must exceed l_i1_m"), "{m}");
    // A fixed dispersion is a fixed value too.
    let text = format!("{BASE}[dispersions]\nm2_kg = {{ dist = \"fixed\", value = -5 }}\n");
    invalid(&text, "-5", "dispersions.m2_kg.value");
}

#[test]
fn other_semantic_errors() {
    // The name becomes a directory.
    let text = BASE.replace("name = \"t\"", "name = \"../x\"");
    invalid(&text, "\"../x\"", "name");
    // Missing required key: reported at the top.
    let text = BASE.replace("seed = 1\n", "");
    let m = invalid(&text, "name", "seed");
    assert!(m.contains("missing field `seed`"), "{m}");
    // Flags cannot be dispersed.
    let text =
        format!("{BASE}[dispersions]\ndampers_on = {{ dist = \"uniform\", low = 0, high = 1 }}\n");
    invalid(&text, "dampers_on", "dispersions.dampers_on");
    // Two names for one parameter.
    let text = format!(
        "{BASE}[dispersions]\nea1_n = {{ dist = \"normal\", sd = 1 }}\nea_n = {{ dist = \"normal\", sd = 1 }}\n"
    );
    let m = invalid(&text, "ea_n", "dispersions.ea_n");
    assert!(m.contains("ea1_n"), "{m}");
    let text = format!("{BASE}[set]\nreel_speed_factor = 1\nreel_speed_factor2 = 1\n");
    invalid(&text, "reel_speed_factor2", "set.reel_speed_factor2");
    // Relative dispersion of a zero nominal.
    let text = format!(
        "{BASE}[set]\neps_i_m = 0\n[dispersions]\neps_i_m = {{ dist = \"normal\", sd = 0.1, relative = true }}\n"
    );
    invalid(&text, "{ dist", "dispersions.eps_i_m");
    // Biases are absolute.
    let text = format!(
        "{BASE}[sensor]\neps_bias_m = {{ dist = \"normal\", sd = 0.1, relative = true }}\n"
    );
    invalid(&text, "true", "sensor.eps_bias_m.relative");
    // Mass estimate errors only with trimmed lengths; trimmed lengths own l_sk2_m.
    let text = format!(
        "{BASE}[stationkeeping_lengths]\nmass_estimate_error = {{ dist = \"normal\", sd = 0.001 }}\n"
    );
    invalid(
        &text,
        "{ dist",
        "stationkeeping_lengths.mass_estimate_error",
    );
    let text = format!(
        "{BASE}[stationkeeping_lengths]\nmode = \"trimmed\"\n[dispersions]\nl_sk2_m = {{ dist = \"normal\", sd = 1 }}\n"
    );
    invalid(&text, "l_sk2_m", "dispersions.l_sk2_m");
    let text =
        format!("{BASE}[stationkeeping_lengths]\nmode = \"trimmed\"\nmass_estimate_error = -1\n");
    invalid(&text, "-1", "stationkeeping_lengths.mass_estimate_error");
    // Integrator and criteria ranges.
    let text = format!("{BASE}[integrator]\nrtol = 1.5\n");
    invalid(&text, "1.5", "integrator.rtol");
    // Below 100 machine epsilons every step would be rejected: every case a timeout.
    let text = format!("{BASE}[integrator]\nrtol = 1e-20\n");
    let m = invalid(&text, "1e-20", "integrator.rtol");
    let bound = tethermc::physics::params::shown(MIN_RTOL);
    assert!(m.contains(&format!("in [{bound}, 1)")), "{m}");
    // The bound as written is admitted.
    let at = format!("{BASE}[integrator]\nrtol = {bound}\n");
    assert_eq!(parse(&at).rtol, MIN_RTOL);
    let text = format!("{BASE}[integrator]\nmax_rhs_evals = 0\n");
    invalid(&text, "0\n", "integrator.max_rhs_evals");
    let text = format!("{BASE}[criteria]\nmicrog_g = 0\n");
    invalid(&text, "0\n", "criteria.microg_g");
    // A tiny value is shown as it is written, not as 0.00000001.
    let text = format!("{BASE}[criteria]\nmicrog_g = -1e-8\n");
    let m = invalid(&text, "-1e-8", "criteria.microg_g");
    assert!(m.ends_with("got -1e-8"), "{m}");
    let text = format!("{BASE}[sensor]\nrate_hz = 0\n");
    invalid(&text, "0\n", "sensor.rate_hz");
    let text = format!("{BASE}[traces]\nrate_hz = nan\n");
    invalid(&text, "nan", "traces.rate_hz");
    let text =
        format!("{BASE}[dispersions]\nm1_kg = {{ dist = \"normal\", mean = inf, sd = 1 }}\n");
    invalid(&text, "inf", "dispersions.m1_kg.mean");
    // Broken syntax: a position, no field (duplicate keys are named: see
    // duplicate_keys_are_named).
    let text = format!("{BASE}[set\n");
    let e = Campaign::parse(&text, ORIGIN).unwrap_err().to_string();
    assert!(e.starts_with("campaigns/bad.toml:5:5: (syntax): "), "{e}");
}

#[test]
fn a_missing_file_is_an_error_naming_it() {
    let e = Campaign::load(Path::new("campaigns/no-such-campaign.toml")).unwrap_err();
    assert!(matches!(e, CampaignError::Read { .. }));
    assert!(
        e.to_string()
            .starts_with("campaigns/no-such-campaign.toml: "),
        "{e}"
    );
}

// ---------------------------------------------------------------------------------------------
// Hostile input: thousands of files generated from scratch or mutated from the shipped campaigns
// and the module-doc example. `Campaign::parse` never panics; it gives a campaign whose resolved
// form reads back to the same hash and whose first and last cases can be sampled, or an error
// at a real line and column that names a field. `fuzz/fuzz_targets/campaign_parser.rs` checks
// the same on arbitrary bytes.

/// Inputs fed by [`property_parse_never_panics_and_locates_every_error`].
const PROPERTY_INPUTS: usize = 6_000;

/// Seed of the generator ("hostile" in ASCII).
const PROPERTY_SEED: u64 = 0x0068_6f73_7469_6c65;

/// Latin hypercube campaigns larger than this (cases x inputs) are not sampled: the permutations
/// alone would take 4 bytes per cell.
const PROPERTY_MAX_LHS_CELLS: u64 = 2_000_000;

/// Values that break parsers and validators, in TOML syntax.
const HOSTILE: &[&str] = &[
    "-1",
    "0",
    "1",
    "-0.0",
    "0.5",
    "1e309",
    "-1e309",
    "1e308",
    "-1.7976931348623157e308",
    "5e-324",
    "nan",
    "+nan",
    "-nan",
    "inf",
    "+inf",
    "-inf",
    "18446744073709551616",
    "18446744073709551615",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967295",
    "4294967296",
    "0x7fffffff",
    "0o777",
    "1_000",
    "00",
    "1e",
    "\"\"",
    "\"normal\"",
    "\"uniform\"",
    "\"trimmed\"",
    "\"latin_hypercube\"",
    "\"stationkeeping\"",
    "\"\\u0000\"",
    "'''multi\nline'''",
    "\"\"\"\n\"\"\"",
    "[]",
    "[1, 2]",
    "[[1], [\"a\"]]",
    "{}",
    "{ a = 1 }",
    "{ dist = \"normal\" }",
    "{ dist = \"fixed\", value = 1e308 }",
    "{ dist = \"uniform\", low = -1e308, high = 1e308 }",
    "{ dist = \"normal\", mean = 1e308, sd = 1e308 }",
    "{ dist = \"lognormal\", median = 1e-300, sigma = 700 }",
    "{ dist = \"truncated_normal\", sd = 1e-300, low = -1e-300, high = 1e-300 }",
    "true",
    "false",
    "1979-05-27T07:32:00Z",
    "07:32:00",
    "",
    "=",
    "{",
    "[",
];

/// Keys of every table of the format, for renaming (separated by spaces).
const KEYS: &str =
    "name scenario cases seed duration_s sampling integrator rtol max_step_s max_rhs_evals \
    max_case_wall_s set dispersions dist value low high mean sd median sigma relative sensor \
    rate_hz theta_sd_deg theta_bias_deg eps_sd_m eps_bias_m length_sd_m length_bias_m \
    stationkeeping_lengths mode mass_estimate_error criteria slack_grace_s \
    slack_max_duration_s overtension_n libration_deg microg_g traces nominal failed_max \
    worst series_interval_s";

/// Lines to insert: unknown keys and tables, repeated and nested tables, dotted keys.
const INSERTS: &[&str] = &[
    "bogus = 1",
    "[bogus]",
    "[set]",
    "[dispersions]",
    "[sensor]",
    "[integrator]",
    "[criteria]",
    "[traces]",
    "[stationkeeping_lengths]",
    "[[set]]",
    "[set.m1_kg]",
    "[dispersions.m1_kg]\ndist = \"normal\"\nsd = 0.01\nrelative = true",
    "[dispersions.m2_kg]\nsd = 1",
    "set.m1_kg = 91000",
    "dispersions.m2_kg = { dist = \"fixed\", value = 5000 }",
    "dispersions.m3_kg.dist = \"normal\"",
    "sensor = 1",
    "integrator = { rtol = 1e-8 }",
    "x = { y = { z = [1, { w = 2 }] } }",
    "\"\" = 1",
    "'quoted key' = 1",
    "\"m1_kg\" = 1",
    "# a comment",
    "",
    "\u{feff}",
    "[",
    "]",
    "=",
];

/// Characters to write over others.
const CHARS: &str = "[]{}=,.\"'#\n\r \t09-+e_x\\\0\u{7f}\u{feff}é日\u{10ffff}";

fn pick<'a, T>(rng: &mut ChaCha8Rng, items: &'a [T]) -> &'a T {
    &items[rng.random_range(0..items.len())]
}

fn pick_key(rng: &mut ChaCha8Rng) -> &'static str {
    let keys: Vec<&'static str> = KEYS.split_whitespace().collect();
    keys[rng.random_range(0..keys.len())]
}

/// The example in the module doc of `src/campaign/spec/mod.rs`.
fn doc_example() -> String {
    let lines: Vec<&str> = include_str!("../src/campaign/spec/mod.rs")
        .lines()
        .skip_while(|l| l.trim() != "//! ```toml")
        .skip(1)
        .take_while(|l| l.trim() != "//! ```")
        .map(|l| {
            l.strip_prefix("//! ")
                .unwrap_or(l.trim_start_matches("//!"))
        })
        .collect();
    assert!(lines.len() > 20, "the module doc has its toml example");
    lines.join("\n") + "\n"
}

/// What the mutations start from: the shipped campaigns, the module-doc example (as documented,
/// and with the trimmed lengths its mass estimate error needs), a minimal file.
fn mutation_sources() -> Vec<String> {
    let mut texts: Vec<String> = shipped()
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect();
    let doc = doc_example();
    let trimmed = doc.replacen("mode = \"design\"", "mode = \"trimmed\"", 1);
    parse(&trimmed);
    texts.extend([doc, trimmed, BASE.to_string()]);
    texts
}

/// Byte offsets just after each `=` that is not the last character.
fn equals_positions(text: &str) -> Vec<usize> {
    text.match_indices('=').map(|(i, _)| i + 1).collect()
}

/// The value after the `=` at `pos - 1`: up to the next `,`, `}`, newline or `#` (a whole inline
/// table or array when it starts with `{` or `[`).
fn value_span(text: &str, pos: usize) -> std::ops::Range<usize> {
    let rest = &text[pos..];
    let start = pos + (rest.len() - rest.trim_start_matches([' ', '\t']).len());
    let tail = &text[start..];
    let end = match tail.chars().next() {
        Some('{') => tail.find('}').map(|i| i + 1),
        Some('[') => tail.find(']').map(|i| i + 1),
        _ => tail.find([',', '}', '\n', '#']),
    }
    .unwrap_or(tail.len());
    start..start + end
}

/// The key before the `=` at `pos - 1`.
fn key_span(text: &str, pos: usize) -> std::ops::Range<usize> {
    let before = text[..pos - 1].trim_end_matches([' ', '\t']);
    let start = before
        .rfind(|c: char| !(c.is_ascii_alphanumeric() || "_-.\"'".contains(c)))
        .map_or(0, |i| i + before[i..].chars().next().unwrap().len_utf8());
    start..before.len()
}

fn hostile_value(rng: &mut ChaCha8Rng) -> String {
    match rng.random_range(0..12) {
        0 => format!("\"{}\"", "x".repeat(rng.random_range(1_000..20_000))),
        1 => format!("[{}]", vec!["1"; rng.random_range(0..200)].join(", ")),
        2 => format!(
            "{:e}",
            rng.random::<f64>() * 10f64.powi(rng.random_range(-320..320))
        ),
        3 => rng.random::<u64>().to_string(),
        _ => pick(rng, HOSTILE).to_string(),
    }
}

/// One random edit of `text`.
fn mutate(rng: &mut ChaCha8Rng, text: &mut String) {
    let mut lines: Vec<String> = text.split('\n').map(str::to_string).collect();
    let n = lines.len();
    match rng.random_range(0..12) {
        0 => {
            lines.remove(rng.random_range(0..n));
            *text = lines.join("\n");
        }
        1 => {
            let i = rng.random_range(0..n);
            let line = lines[i].clone();
            lines.insert(rng.random_range(0..=n), line);
            *text = lines.join("\n");
        }
        2 => {
            lines.swap(rng.random_range(0..n), rng.random_range(0..n));
            *text = lines.join("\n");
        }
        3 => {
            let mut at = rng.random_range(0..=text.len());
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            text.truncate(at);
        }
        4 if !text.is_empty() => {
            // May break UTF-8: what is left is read lossily, as a file would be by a tolerant tool.
            let mut bytes = std::mem::take(text).into_bytes();
            let i = rng.random_range(0..bytes.len());
            if rng.random_bool(0.5) {
                bytes[i] ^= 1 << rng.random_range(0..8);
            } else {
                bytes[i] = rng.random_range(0..128);
            }
            *text = String::from_utf8_lossy(&bytes).into_owned();
        }
        5 if !text.is_empty() => {
            let chars: Vec<char> = text.chars().collect();
            let i = rng.random_range(0..chars.len());
            let c = CHARS
                .chars()
                .nth(rng.random_range(0..CHARS.chars().count()))
                .unwrap();
            *text = chars[..i]
                .iter()
                .chain([c].iter())
                .chain(&chars[i + usize::from(rng.random_bool(0.7))..])
                .collect();
        }
        6..=8 => {
            let eq = equals_positions(text);
            if !eq.is_empty() {
                let span = value_span(text, *pick(rng, &eq));
                text.replace_range(span, &hostile_value(rng));
            }
        }
        9 => {
            let eq = equals_positions(text);
            if !eq.is_empty() {
                let span = key_span(text, *pick(rng, &eq));
                let key = text[span.clone()].to_string();
                let new = match rng.random_range(0..6) {
                    0 => pick(rng, Params::table()).name.to_string(),
                    1 => pick_key(rng).to_string(),
                    2 if key.len() > 1 => {
                        let i = rng.random_range(0..key.len());
                        key.chars()
                            .enumerate()
                            .filter(|&(j, _)| j != i)
                            .map(|(_, c)| c)
                            .collect()
                    }
                    3 => format!("{key}x"),
                    4 => format!("\"{key}\""),
                    _ => format!("{}.{key}", pick_key(rng)),
                };
                text.replace_range(span, &new);
            }
        }
        10 => {
            let insert = if rng.random_bool(0.3) {
                let spec = pick(rng, Params::table());
                format!("{} = {}", spec.name, hostile_value(rng))
            } else {
                pick(rng, INSERTS).to_string()
            };
            lines.insert(rng.random_range(0..=n), insert);
            *text = lines.join("\n");
        }
        _ => {
            // A table header replaced by another (keys land in the wrong table).
            let headers: Vec<usize> = (0..n).filter(|&i| lines[i].starts_with('[')).collect();
            if !headers.is_empty() {
                let i = *pick(rng, &headers);
                lines[i] = format!("[{}]", pick_key(rng));
                *text = lines.join("\n");
            }
        }
    }
}

/// A width for numbers near `center`: relative widths from 1e-4 to 1 on a log scale, and one
/// time in 20 any magnitude from 1e-320 to f64::MAX.
fn spread(rng: &mut ChaCha8Rng, center: f64) -> f64 {
    if rng.random_bool(0.05) {
        return 10f64.powf(rng.random_range(-320.0..308.26)).min(f64::MAX);
    }
    let scale = if center == 0.0 { 1.0 } else { center.abs() };
    scale * 10f64.powf(rng.random_range(-4.0..0.0))
}

/// A distribution table around `center`, usually well-formed, sometimes with a field missing, a
/// field of another kind or an impossible number.
fn random_dist(rng: &mut ChaCha8Rng, center: f64, relative: Option<bool>) -> String {
    let kind = *pick(
        rng,
        &[
            "fixed",
            "uniform",
            "normal",
            "truncated_normal",
            "lognormal",
            "log_normal",
            "gaussian",
        ],
    );
    let w = spread(rng, center);
    let mut fields: Vec<(&str, f64)> = match kind {
        "fixed" => vec![("value", center)],
        "uniform" => vec![("low", center - w), ("high", center + w)],
        "normal" | "gaussian" => vec![("mean", center), ("sd", w)],
        "truncated_normal" => vec![
            ("mean", center),
            ("sd", w),
            ("low", center - w * rng.random_range(0.1..3.0)),
            ("high", center + w * rng.random_range(0.1..3.0)),
        ],
        _ => vec![
            ("median", center.abs()),
            ("sigma", rng.random_range(0.0..0.3)),
        ],
    };
    if rng.random_bool(0.4) {
        fields.retain(|(k, _)| !["mean", "median"].contains(k));
    }
    if rng.random_bool(0.05) && !fields.is_empty() {
        fields.remove(rng.random_range(0..fields.len()));
    }
    if rng.random_bool(0.05) {
        fields.push((
            *pick(
                rng,
                &["value", "low", "high", "mean", "sd", "median", "sigma"],
            ),
            w,
        ));
    }
    let mut s = format!("{{ dist = \"{kind}\"");
    for (k, v) in fields {
        if rng.random_bool(0.03) {
            let _ = write!(s, ", {k} = {}", pick(rng, HOSTILE));
        } else {
            let _ = write!(s, ", {k} = {v:?}");
        }
    }
    if let Some(r) = relative {
        let _ = write!(s, ", relative = {r}");
    }
    s + " }"
}

/// A campaign from scratch: a random scenario, integrator, `[set]` and `[dispersions]` of random
/// parameters, sensor, lengths, criteria and traces.
fn random_campaign(rng: &mut ChaCha8Rng, i: usize) -> String {
    let scenario = if rng.random_bool(0.5) {
        Scenario::Deployment
    } else {
        Scenario::Stationkeeping
    };
    let nominal = Params::nominal(scenario);
    let mut s = String::new();
    let _ = writeln!(s, "name = \"generated-{i}\"");
    let _ = writeln!(s, "scenario = \"{}\"", scenario.name());
    let _ = writeln!(s, "cases = {}", rng.random_range(1..2_000u32));
    let _ = writeln!(s, "seed = {}", rng.random::<u64>() >> 1);
    if rng.random_bool(0.3) {
        let _ = writeln!(s, "duration_s = {:?}", rng.random_range(1_000.0..40_000.0));
    }
    if rng.random_bool(0.5) {
        let sampling = pick(rng, &["monte_carlo", "latin_hypercube"]);
        let _ = writeln!(s, "sampling = \"{sampling}\"");
    }
    if rng.random_bool(0.3) {
        let _ = writeln!(
            s,
            "[integrator]\nrtol = {:e}",
            10f64.powf(rng.random_range(-12.0..-3.0))
        );
        let _ = writeln!(s, "max_step_s = {:?}", rng.random_range(1.0..500.0));
        let _ = writeln!(s, "max_rhs_evals = {}", rng.random_range(1..10_000_000u32));
    }
    let table = Params::table();
    if rng.random_bool(0.5) {
        let _ = writeln!(s, "[set]");
        for _ in 0..rng.random_range(1..4) {
            let spec = pick(rng, table);
            if spec.range == ParamRange::Flag {
                let _ = writeln!(s, "{} = {}", spec.name, rng.random_bool(0.5));
            } else {
                let v = (spec.get)(&nominal) * rng.random_range(0.9..1.1);
                let _ = writeln!(s, "{} = {v:?}", spec.name);
            }
        }
    }
    let _ = writeln!(s, "[dispersions]");
    for _ in 0..rng.random_range(0..8) {
        let spec = pick(rng, table);
        let relative = rng.random_bool(0.5);
        let center = if relative { 1.0 } else { (spec.get)(&nominal) };
        let r = if relative || rng.random_bool(0.5) {
            Some(relative)
        } else {
            None
        };
        let _ = writeln!(s, "{} = {}", spec.name, random_dist(rng, center, r));
    }
    if rng.random_bool(0.3) {
        let _ = writeln!(s, "[sensor]\nrate_hz = {:?}", rng.random_range(0.01..10.0));
        for key in ["theta_sd_deg", "eps_sd_m", "length_sd_m"] {
            if rng.random_bool(0.5) {
                let _ = writeln!(s, "{key} = {:e}", spread(rng, 1e-3));
            }
        }
        for key in ["theta_bias_deg", "eps_bias_m", "length_bias_m"] {
            if rng.random_bool(0.5) {
                let _ = writeln!(s, "{key} = {}", random_dist(rng, 0.0, None));
            } else if rng.random_bool(0.5) {
                let _ = writeln!(s, "{key} = {:e}", spread(rng, 1e-2));
            }
        }
    }
    if rng.random_bool(0.3) {
        let _ = writeln!(s, "[stationkeeping_lengths]\nmode = \"trimmed\"");
        if rng.random_bool(0.5) {
            let _ = writeln!(s, "mass_estimate_error = {}", random_dist(rng, 0.0, None));
        }
    }
    if rng.random_bool(0.3) {
        let _ = writeln!(
            s,
            "[criteria]\nslack_grace_s = {:?}",
            rng.random_range(0.0..100.0)
        );
        let _ = writeln!(s, "overtension_n = {:?}", rng.random_range(100.0..5_000.0));
        let _ = writeln!(
            s,
            "microg_g = {:e}",
            10f64.powf(rng.random_range(-10.0..-5.0))
        );
    }
    if rng.random_bool(0.3) {
        let _ = writeln!(s, "[traces]\nrate_hz = {:?}", rng.random_range(0.1..10.0));
        let _ = writeln!(s, "nominal = {}", rng.random_bool(0.5));
        let _ = writeln!(s, "failed_max = {}", rng.random_range(0..50));
    }
    s
}

/// Tallies of the property test.
#[derive(Default)]
struct Tally {
    ok: usize,
    err: usize,
    /// Ok campaigns whose first and last cases were sampled.
    sampled: usize,
    /// Sampled cases that were rejected as physically impossible (an `Err` from `case`).
    rejected_cases: usize,
    /// Ok Latin hypercube campaigns too large to sample here.
    too_large: usize,
    /// Errors that reported two or more problems.
    several: usize,
    fields: std::collections::BTreeSet<String>,
}

/// Why `text` breaks the property ([`campaign_property::check`]), if it does.
fn property_violation(text: &str, tally: &mut Tally) -> Option<String> {
    let checked =
        panic::catch_unwind(|| campaign_property::check(text, ORIGIN, PROPERTY_MAX_LHS_CELLS));
    match checked {
        Err(p) => Some(format!("a panic: {}", panic_message(&*p))),
        Ok(Err(why)) => Some(why),
        Ok(Ok(Outcome::Invalid { fields, several })) => {
            tally.err += 1;
            tally.several += usize::from(several);
            tally.fields.extend(fields);
            None
        }
        Ok(Ok(Outcome::Valid { rejected: None })) => {
            tally.ok += 1;
            tally.too_large += 1;
            None
        }
        Ok(Ok(Outcome::Valid {
            rejected: Some(rejected),
        })) => {
            tally.ok += 1;
            tally.sampled += 1;
            tally.rejected_cases += rejected;
            None
        }
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("(no message)")
}

/// The input as a Rust string literal, cut to a readable length.
fn shown(text: &str) -> String {
    let cut: String = text.chars().take(4_000).collect();
    format!(
        "{cut:?}{}",
        if cut.len() < text.len() { " (cut)" } else { "" }
    )
}

#[test]
fn property_parse_never_panics_and_locates_every_error() {
    let started = std::time::Instant::now();
    let sources = mutation_sources();
    let mut rng = ChaCha8Rng::seed_from_u64(PROPERTY_SEED);
    let mut tally = Tally::default();
    let mut violations = Vec::new();
    for i in 0..PROPERTY_INPUTS {
        let mut text = if rng.random_bool(0.25) {
            random_campaign(&mut rng, i)
        } else {
            pick(&mut rng, &sources).clone()
        };
        // 0 to 4 edits, fewer more often.
        let edits = [0, 1, 1, 1, 2, 2, 3, 4][rng.random_range(0..8)];
        for _ in 0..edits {
            mutate(&mut rng, &mut text);
        }
        if let Some(why) = property_violation(&text, &mut tally) {
            violations.push(format!("input {i}: {why}\n--- input:\n{}", shown(&text)));
        }
    }
    let n = PROPERTY_INPUTS;
    let share = |k: usize| 100.0 * k as f64 / n as f64;
    println!(
        "{n} inputs: {} ok ({:.1} %), {} errors ({:.1} %, {} with several problems) naming {} distinct fields; {} sampled ({} cases rejected), {} too large to sample; {:.1} s",
        tally.ok,
        share(tally.ok),
        tally.err,
        share(tally.err),
        tally.several,
        tally.fields.len(),
        tally.sampled,
        tally.rejected_cases,
        tally.too_large,
        started.elapsed().as_secs_f64(),
    );
    assert!(
        violations.is_empty(),
        "{} of {n} inputs break the property; the first:\n{}",
        violations.len(),
        violations
            .iter()
            .take(3)
            .cloned()
            .collect::<Vec<_>>()
            .join("\n\n")
    );
    assert_eq!(tally.ok + tally.err, n);
    assert!(
        share(tally.ok) >= 5.0 && share(tally.err) >= 5.0,
        "a degenerate generator"
    );
    assert!(
        tally.fields.len() >= 30,
        "errors reach few fields: {:?}",
        tally.fields
    );
    assert!(
        tally.sampled >= n / 20 && tally.rejected_cases > 0,
        "few campaigns sampled"
    );
    assert!(tally.several > 0, "no input gave several problems at once");
}

/// Regression (found by the property test): a uniform whose width high - low overflows f64
/// (low = -1e308, high = 1e308) loaded, then every Monte Carlo case panicked in rand's Uniform
/// ("validated uniform"). It is now a load-time error at `high`, wherever a distribution goes.
#[test]
fn regress_uniform_wider_than_f64_max_is_an_error_at_high() {
    let wide = "{ dist = \"uniform\", low = -1e308, high = 1e308 }";
    let text = format!("{BASE}[dispersions]\nm1_kg = {wide}\n");
    let m = invalid(&text, "1e308 }", "dispersions.m1_kg.high");
    assert!(m.contains("high - low must be a finite number"), "{m}");
    let text = format!(
        "{BASE}[dispersions]\nm1_kg = {{ dist = \"uniform\", low = -1e308, high = 1e308, relative = true }}\n"
    );
    invalid(&text, "1e308,", "dispersions.m1_kg.high");
    let text = format!("{BASE}[sensor]\neps_bias_m = {wide}\n");
    invalid(&text, "1e308 }", "sensor.eps_bias_m.high");
    let text = format!(
        "{BASE}[stationkeeping_lengths]\nmode = \"trimmed\"\nmass_estimate_error = {wide}\n"
    );
    invalid(
        &text,
        "1e308 }",
        "stationkeeping_lengths.mass_estimate_error.high",
    );
    // A width just below f64::MAX loads and samples.
    let c = parse(&format!(
        "{BASE}[sensor]\neps_bias_m = {{ dist = \"uniform\", low = -8e307, high = 8e307 }}\n"
    ));
    let sampler = Sampler::new(&c);
    for id in 0..c.cases {
        let bias = sampler.values(id).unwrap()[1];
        assert!(bias.abs() <= 8e307, "{bias}");
    }
}

/// Regression (found by the property test): an empty key (`"" = 1`) was reported with an empty
/// field, and a quoted key with a dot (`"a.b"`) read as two keys. A key that cannot be written
/// bare is now quoted in the field, as TOML writes it.
#[test]
fn regress_keys_that_are_not_bare_are_quoted_in_the_field() {
    let m = invalid(&format!("{BASE}\"\" = 1\n"), "\"\" =", "\"\"");
    assert!(m.contains("unknown field ``"), "{m}");
    invalid(&format!("{BASE}[\"\"]\n"), "\"\"]", "\"\"");
    invalid(
        &format!("{BASE}[sensor]\n\"\" = 1\n"),
        "\"\" =",
        "sensor.\"\"",
    );
    invalid(
        &format!("{BASE}[sensor]\n\"a.b\" = 1\n"),
        "\"a.b\"",
        "sensor.\"a.b\"",
    );
    invalid(&format!("{BASE}[set]\n\"\" = 1\n"), "\"\" =", "set.\"\"");
    invalid(
        &format!("{BASE}[dispersions]\n\"m 1\" = {{ dist = \"normal\", sd = 1 }}\n"),
        "\"m 1\"",
        "dispersions.\"m 1\"",
    );
    // A bare key reads the same, quoted in the file or not.
    invalid(
        &format!("{BASE}[set]\n\"m4_kg\" = 1\n"),
        "\"m4_kg\"",
        "set.m4_kg",
    );
}

/// A file with several independent mistakes names them all at once, in file order, each a
/// complete `file:line:column: field: message` line; a problem in `[set]` holds back only the
/// checks that need the base parameters (duration, dispersions), and one that is valid alone
/// is not reported.
#[test]
fn several_problems_are_reported_together_in_file_order() {
    let text = "name = \"bad name\"\nscenario = \"deployment\"\ncases = 0\nseed = 1\n\
                [dispersions]\nm3_kg = { dist = \"uniform\", low = 5, high = 1 }\n\
                m1_kg = { dist = \"normal\", sd = -1 }\n\
                ea_n = { dist = \"normal\", sd = 100 }\n\
                [criteria]\nmicrog_g = -1e-8\n";
    let e = Campaign::parse(text, ORIGIN).expect_err(text);
    let at: Vec<(usize, usize, &str)> = e
        .problems()
        .iter()
        .map(|p| match p {
            CampaignError::Invalid {
                line,
                column,
                field,
                ..
            } => (*line, *column, field.as_str()),
            other => panic!("expected Invalid, got {other}"),
        })
        .collect();
    assert_eq!(
        at,
        [
            (1, 8, "name"),
            (3, 9, "cases"),
            (6, 45, "dispersions.m3_kg.high"),
            (7, 33, "dispersions.m1_kg.sd"),
            (10, 12, "criteria.microg_g"),
        ],
        "{e}"
    );
    let shown = e.to_string();
    let mut lines = shown.lines();
    assert_eq!(lines.next(), Some("5 problems, in file order:"));
    for (p, line) in e.problems().iter().zip(lines) {
        assert_eq!(line, p.to_string());
        assert!(line.starts_with(&format!("{ORIGIN}:")), "{line}");
    }

    // [set] wrong twice: both named; the dispersions wait for a valid base.
    let text = format!(
        "{BASE}[set]\nm1_kg = -5\nm3_kg = 0\n[dispersions]\nm2_kg = {{ dist = \"normal\", sd = -1 }}\n"
    );
    let e = Campaign::parse(&text, ORIGIN).expect_err(&text);
    let fields = problem_fields(&e);
    assert_eq!(fields, ["set.m1_kg", "set.m3_kg"], "{e}");

    // Within a section too: every field is checked.
    let text = format!(
        "{BASE}[integrator]\nrtol = -1\nmax_rhs_evals = 0\n[sensor]\ntheta_sd_deg = -2\n\
         eps_sd_m = -1\n[criteria]\nmicrog_g = -1e-8\nlibration_deg = 0\n[traces]\n\
         rate_hz = -1\nseries_interval_s = -5\n"
    );
    let e = Campaign::parse(&text, ORIGIN).expect_err(&text);
    let fields = problem_fields(&e);
    assert_eq!(
        fields,
        [
            "integrator.rtol",
            "integrator.max_rhs_evals",
            "sensor.theta_sd_deg",
            "sensor.eps_sd_m",
            "criteria.microg_g",
            "criteria.libration_deg",
            "traces.rate_hz",
            "traces.series_interval_s"
        ],
        "{e}"
    );

    // One problem stays a plain Invalid, as before.
    let one = format!("{BASE}[criteria]\nmicrog_g = 0\n");
    let e = Campaign::parse(&one, ORIGIN).expect_err(&one);
    assert!(matches!(e, CampaignError::Invalid { .. }), "{e}");
    assert_eq!(e.problems().len(), 1);
}

/// `set_values` lists what `[set]` moved from the design, an alias as the parameters it sets,
/// and nothing that kept its design value (set to it explicitly, or not set).
#[test]
fn set_values_are_what_differs_from_the_design() {
    let c = parse(&format!(
        "{BASE}[set]\nea_n = 50000\ndampers_on = false\nk_theta_per_rad = 0.55\n"
    ));
    let mut set: Vec<(&str, f64, f64)> = c
        .set_values()
        .iter()
        .map(|(spec, v, d)| (spec.name, *v, *d))
        .collect();
    set.sort_by(|a, b| a.0.cmp(b.0));
    let design_ea = Params::nominal(Scenario::Deployment).ea1_n;
    assert_eq!(
        set,
        [
            ("dampers_on", 0.0, 1.0),
            ("ea1_n", 50000.0, design_ea),
            ("ea2_n", 50000.0, design_ea)
        ]
    );
    assert!(parse(BASE).set_values().is_empty());
    // A parameter set and dispersed varies from its set value, and says how.
    let c = parse(&format!(
        "{BASE}[set]\nm1_kg = 95000\nea1_n = 50000\nl_sk2_m = 9000\n[dispersions]\n\
         m1_kg = {{ dist = \"normal\", sd = 0.01, relative = true }}\n\
         ea_n = {{ dist = \"normal\", mean = 60000, sd = 100 }}\n\
         [stationkeeping_lengths]\nmode = \"trimmed\"\n"
    ));
    let how = |name: &str| {
        let spec = Params::table().iter().find(|s| s.name == name).unwrap();
        c.varies(spec)
    };
    assert_eq!(how("m1_kg"), Some("scaled in each case by its dispersion"));
    assert_eq!(
        how("ea1_n"),
        Some("replaced in each case by its dispersion")
    );
    assert_eq!(
        how("l_sk2_m"),
        Some("replaced in each case by the trim to the estimated masses")
    );
    assert_eq!(how("m3_kg"), None);
}

/// The fields the problems of `e` name, in its order; each must be an `Invalid`.
fn problem_fields(e: &CampaignError) -> Vec<String> {
    e.problems()
        .iter()
        .map(|p| match p {
            CampaignError::Invalid { field, .. } => field.clone(),
            other => panic!("expected Invalid, got {other}"),
        })
        .collect()
}

/// The hash decides whether a run directory can be resumed and which shards belong together:
/// a new version that hashed a campaign differently would take every existing run directory
/// for another campaign's. These are the hashes tethermc 0.5.0 gives the shipped campaigns
/// (computed with the code of commit 65b60d7, before `spec.rs` became `spec/`), but the
/// quickstart's, whose file issue 21 changed (the crawler's trim on, the accelerometer's bias
/// dispersed): a campaign of other content, a hash of its own.
#[test]
fn the_hash_of_the_shipped_campaigns_is_that_of_0_5_0() {
    for (name, hash) in [
        ("deployment-dispersion", "1e799f8fd78fe6bc"),
        ("quickstart", "30f73970c499b356"),
        ("slack-hunt", "071449a7f890b0f6"),
        ("stationkeeping-noise", "eaa8cfda70065f9b"),
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("campaigns/{name}.toml"));
        assert_eq!(Campaign::load(&path).unwrap().hash(), hash, "{name}");
    }
    // Every kind of setting the resolved file writes: flags in [set], a sensor with a
    // distributed bias, trimmed lengths, a truncated normal and a fixed dispersion.
    for (text, hash) in [
        (
            format!(
                "{BASE}[set]\nea2_n = 60000\ndampers_on = false\nk_theta_per_rad = 0.5\n\
                 [sensor]\nrate_hz = 2.5\ntheta_sd_deg = 0.01\ntheta_bias_deg = 0.003\n\
                 eps_bias_m = {{ dist = \"lognormal\", median = 0.01, sigma = 0.5 }}\n\
                 [integrator]\nmax_step_s = 50\n"
            ),
            "00f4c0b29b4245b1",
        ),
        (
            format!(
                "{BASE}[dispersions]\nm1_kg = {{ dist = \"truncated_normal\", mean = 1.0, \
                 sd = 0.01, low = 0.9, high = 1.1, relative = true }}\n\
                 theta_i_deg = {{ dist = \"fixed\", value = 31 }}\n\
                 [stationkeeping_lengths]\nmode = \"trimmed\"\nmass_estimate_error = \
                 {{ dist = \"uniform\", low = -0.01, high = 0.01 }}\n[traces]\nnominal = false\n\
                 failed_max = 3\n[criteria]\nslack_grace_s = 100\n"
            ),
            "f1b5b38b2a18b47d",
        ),
    ] {
        assert_eq!(parse(&text).hash(), hash, "{text}");
    }
}

#[test]
fn the_environment_section_sets_the_environment_and_only_it() {
    // [environment] is [set] for the environment's parameters: the same campaign either way.
    let env =
        format!("{BASE}[environment]\nexact_gravity = true\ndensity_factor = 2.0\ndrag = 1\n");
    let set = format!("{BASE}[set]\nexact_gravity = true\ndensity_factor = 2.0\ndrag = 1\n");
    let (a, b) = (
        Campaign::parse(&env, ORIGIN).unwrap(),
        Campaign::parse(&set, ORIGIN).unwrap(),
    );
    assert!(a.base.exact_gravity && a.base.drag && a.base.density_factor == 2.0);
    assert_eq!(a.base, b.base);
    assert_eq!(a.to_toml(), b.to_toml());
    // A parameter of the system is refused there, at its line.
    let text = format!("{BASE}[environment]\ndrag = true\nm1_kg = 90000\n");
    let m = invalid(&text, "m1_kg", "environment.m1_kg");
    assert!(m.contains("not a parameter of the environment"), "{m}");
    // One parameter in both sections is refused at the second.
    let text = format!("{BASE}[set]\ndrag = true\n[environment]\ndrag = false\n");
    let m = invalid(&text, "drag = false", "environment.drag");
    assert!(m.contains("in both [set] and [environment]"), "{m}");
    // Out of range there as anywhere, and the relations between them checked.
    let text = format!("{BASE}[environment]\ndensity_factor = -1\n");
    invalid(&text, "-1", "environment.density_factor");
    let text = format!("{BASE}[environment]\neccentricity = 0.01\n");
    let m = invalid(&text, "[environment]", "environment");
    assert!(m.contains("needs exact_gravity"), "{m}");
}

#[test]
fn random_forcing_faster_than_the_micro_g_samples_is_a_warning() {
    // 1 Hz of forcing against 2-s samples (Nyquist 0.25 Hz): the bands would alias it.
    let text = format!("{BASE}[environment]\nstation_psd_n2_per_hz = 1.0\n");
    let w = parse(&text).warnings_at("w.toml", &text);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("w.toml: station_psd_f_hi_hz: the Station's random forcing reaches 1 Hz")
            && w[0].contains("at most 0.5 s"),
        "{w:?}"
    );
    // Sampled fast enough, or no forcing: nothing to say.
    let fine = format!("{text}accel_sample_dt_s = 0.5\n");
    assert!(parse(&fine).warnings().is_empty());
    assert!(
        parse(&format!("{BASE}[environment]\nstation_psd_f_hi_hz = 5.0\n"))
            .warnings()
            .is_empty()
    );
}
