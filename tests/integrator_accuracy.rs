//! Issue 23's accuracy conditions on a sample: the default integration settings against the
//! reference, DOP853 at rtol 1e-12 with version 0.5.0's tolerances (`method = "dop853"`,
//! `tolerance_scale = "start"`), on the nominal deployment and station-keeping runs and on a few cases of each of
//! `quickstart`, `slack-hunt` and `stationkeeping-noise`. `scripts/integrator-accuracy.py`
//! runs the same comparison on 200 cases of each (its output is in `reports/benchmarks.md`).

use std::path::Path;
use tethermc::campaign::runner::run_case;
use tethermc::campaign::sampling::Sampler;
use tethermc::campaign::spec::Campaign;
use tethermc::physics::metrics::Metrics;
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::NullRecorder;
use tethermc::physics::sim::{simulate, SimOptions, ToleranceScale, Unwatched};
use tethermc::physics::stepping::Method;

/// How a figure may differ from the reference.
#[derive(Clone, Copy)]
enum Limit {
    /// Within this much, in the figure's unit.
    Absolute(f64),
    /// Within 1 % of the reference or 1e-12 g.
    MicroG,
    /// Identical.
    Equal,
}

/// The limits, by column of `cases`.
const LIMITS: [(&str, Limit); 17] = [
    ("settling_time_s", Limit::Absolute(1.0)),
    ("first_slack_s", Limit::Absolute(1e-3)),
    ("transition_start_s", Limit::Absolute(1e-3)),
    ("max_slack_duration_s", Limit::Absolute(1e-2)),
    ("slack_time_1_s", Limit::Absolute(1e-2)),
    ("slack_time_2_s", Limit::Absolute(1e-2)),
    ("tension_min_1_n", Limit::Absolute(1e-3)),
    ("tension_max_1_n", Limit::Absolute(1e-3)),
    ("tension_min_2_n", Limit::Absolute(1e-3)),
    ("tension_max_2_n", Limit::Absolute(1e-3)),
    ("slack_events_1", Limit::Equal),
    ("slack_events_2", Limit::Equal),
    ("residual_accel_peak_g", Limit::MicroG),
    ("residual_accel_rms_g", Limit::MicroG),
    ("residual_accel_mean_g", Limit::MicroG),
    ("residual_accel_qs_rms_g", Limit::MicroG),
    ("residual_accel_vib_rms_g", Limit::MicroG),
];

/// Whether `new` is within `limit` of `reference`; both absent counts as agreeing.
fn agrees(limit: Limit, reference: Option<f64>, new: Option<f64>) -> bool {
    let (r, n) = match (reference, new) {
        (None, None) => return true,
        (Some(r), Some(n)) => (r, n),
        _ => return false,
    };
    match limit {
        Limit::Absolute(d) => (n - r).abs() <= d,
        Limit::MicroG => (n - r).abs() <= (0.01 * r.abs()).max(1e-12),
        Limit::Equal => n == r,
    }
}

/// Every figure of [`LIMITS`] of `new` against `reference`, the failures named.
fn check(what: &str, reference: &Metrics, new: &Metrics) {
    let value = |m: &Metrics, name: &str| m.columns().find(|(n, _)| *n == name).unwrap().1;
    let failures: Vec<String> = LIMITS
        .iter()
        .filter(|(name, limit)| !agrees(*limit, value(reference, name), value(new, name)))
        .map(|(name, _)| {
            let (r, n) = (value(reference, name), value(new, name));
            format!("{name}: {r:?} (reference) against {n:?}")
        })
        .collect();
    assert!(failures.is_empty(), "{what}: {failures:#?}");
}

#[test]
fn val_nominal_runs_agree_with_the_reference() {
    for scenario in [Scenario::Deployment, Scenario::Stationkeeping] {
        let p = Params::nominal(scenario);
        let run = |opts: SimOptions| simulate(&p, scenario, &opts, &mut NullRecorder).unwrap();
        let default = run(SimOptions::for_scenario(scenario));
        let reference = run(SimOptions {
            rtol: 1e-12,
            tolerance_scale: ToleranceScale::Start,
            method: Method::Dop853,
            ..SimOptions::for_scenario(scenario)
        });
        check(scenario.name(), &reference.metrics, &default.metrics);
    }
}

/// The metrics of cases `ids` of the shipped campaign `name`, with `appended` added to its
/// file.
fn campaign_metrics(name: &str, appended: &str, ids: &[u64]) -> Vec<Metrics> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("campaigns/{name}.toml"));
    let text = std::fs::read_to_string(&path).unwrap() + appended;
    let c = Campaign::parse(&text, name).unwrap();
    let sampler = Sampler::new(&c);
    ids.iter()
        .map(|&id| {
            let row = run_case(&c, &sampler, id, &mut NullRecorder, &Unwatched).row;
            row.metrics
                .unwrap_or_else(|| panic!("{name} case {id}: {:?}", row.error))
        })
        .collect()
}

#[test]
fn val_campaign_cases_agree_with_the_reference() {
    let reference =
        "\n[integrator]\nrtol = 1e-12\ntolerance_scale = \"start\"\nmethod = \"dop853\"\n";
    let mut slack_cases = 0;
    for name in ["quickstart", "slack-hunt", "stationkeeping-noise"] {
        let ids = [0, 1, 2, 3];
        let new = campaign_metrics(name, "", &ids);
        let old = campaign_metrics(name, reference, &ids);
        for ((id, r), n) in ids.iter().zip(&old).zip(&new) {
            check(&format!("{name} case {id}"), r, n);
            slack_cases += usize::from(r.slack_events_1 + r.slack_events_2 > 0);
        }
    }
    // The slack figures were compared on cases that have them.
    assert!(slack_cases > 0, "no case of the sample went slack");
}

#[test]
fn auto_takes_dopri5_for_a_noisy_sensor_s_samples_and_dop853_elsewhere() {
    let with = |method: &str| format!("\n[integrator]\nmethod = \"{method}\"\n");
    for (name, chosen, other) in [
        ("stationkeeping-noise", "dopri5", "dop853"),
        ("quickstart", "dop853", "dopri5"),
    ] {
        let auto = campaign_metrics(name, "", &[0]);
        let same = campaign_metrics(name, &with(chosen), &[0]);
        let not = campaign_metrics(name, &with(other), &[0]);
        assert_eq!(auto, same, "{name}: auto is {chosen}");
        assert_ne!(
            auto[0].rhs_evals, not[0].rhs_evals,
            "{name}: auto is not {other}"
        );
    }
}
