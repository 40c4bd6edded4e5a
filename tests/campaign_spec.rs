//! Campaign files: the shipped ones load and round-trip; every class of bad input is an error
//! naming the file, line, column and field.

use std::path::{Path, PathBuf};
use tethermc::campaign::dist::Distribution;
use tethermc::campaign::spec::{Campaign, CampaignError, Criteria, Sampling, SkLengths, TraceSpec};
use tethermc::physics::params::{Params, Scenario};

const ORIGIN: &str = "campaigns/bad.toml";

/// A valid campaign to append to: 4 lines.
const BASE: &str = "name = \"t\"\nscenario = \"deployment\"\ncases = 10\nseed = 1\n";

fn shipped() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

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
            libration_deg: 5.0,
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
    let e = Campaign::parse(&text, ORIGIN).unwrap_err().to_string();
    assert!(
        e.starts_with("campaigns/bad.toml:7:1: integrator.rtoll: "),
        "{e}"
    );

    let text = format!("{BASE}[criteria]\nmicro_g = 1e-8\n");
    invalid(&text, "micro_g", "criteria.micro_g");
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
    let text = BASE.replace("cases = 10", "cases = -3");
    invalid(&text, "-3", "cases");
    let text = BASE.replace("cases = 10", "cases = 2.5");
    invalid(&text, "2.5", "cases");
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
    let text = BASE.replace("\"deployment\"", "\"orbit\"");
    let m = invalid(&text, "\"orbit\"", "scenario");
    assert!(m.contains("stationkeeping"), "{m}");
    let text = format!("{BASE}sampling = \"sobol\"\n");
    invalid(&text, "\"sobol\"", "sampling");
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
    let text = format!("{BASE}[integrator]\nmax_rhs_evals = 0\n");
    invalid(&text, "0\n", "integrator.max_rhs_evals");
    let text = format!("{BASE}[criteria]\nmicrog_g = 0\n");
    invalid(&text, "0\n", "criteria.microg_g");
    let text = format!("{BASE}[sensor]\nrate_hz = 0\n");
    invalid(&text, "0\n", "sensor.rate_hz");
    let text = format!("{BASE}[traces]\nrate_hz = nan\n");
    invalid(&text, "nan", "traces.rate_hz");
    let text =
        format!("{BASE}[dispersions]\nm1_kg = {{ dist = \"normal\", mean = inf, sd = 1 }}\n");
    invalid(&text, "inf", "dispersions.m1_kg.mean");
    // Duplicate keys and broken syntax: a position, no field.
    let text = format!("{BASE}seed = 2\n");
    let e = Campaign::parse(&text, ORIGIN).unwrap_err().to_string();
    assert!(e.starts_with("campaigns/bad.toml:5:1: (syntax): "), "{e}");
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
