//! Subset simulation and the probability estimates, on problems whose answer is known exactly
//! (fixed seeds; `scripts/validate-reliability.sh` repeats them over many more and writes
//! `reports/reliability/`).

use tethermc::campaign::dist::{normal_cdf, normal_sf, Distribution};
use tethermc::uq::estimate::{level_cov, Estimate};
use tethermc::uq::problems::{gamma_sf_integer, problems, repeat, Func};
use tethermc::uq::subset::{run, Layout, Settings};

const SETTINGS: Settings = Settings {
    p0: 0.1,
    per_level: 1000,
    max_levels: 10,
    seed: 0,
};

/// Over 50 seeds, each problem's mean estimate is within 25 % of the exact 1e-6 (the spread of
/// one estimate is about 0.5, so the mean's is 0.07), at most 6,400 runs, and the intervals
/// hold the exact value in at least 70 % of the runs (measured over 100 seeds: 80-92 %).
#[test]
fn subset_simulation_finds_one_in_a_million_on_the_known_problems() {
    for p in problems() {
        assert!(
            (p.exact / 1e-6 - 1.0).abs() < 3e-4,
            "{}: {}",
            p.name,
            p.exact
        );
        let r = repeat(&p, &SETTINGS, 1000, 50);
        println!("{}: {r:?}", p.name);
        assert!(r.bias.abs() < 0.25, "{}: {r:?}", p.name);
        assert!(r.runs_max <= 6400, "{}: {r:?}", p.name);
        assert!(r.coverage >= 0.7, "{}: {r:?}", p.name);
        assert!(
            r.cov_reported > 0.2 && r.cov_reported < 0.6,
            "{}: {r:?}",
            p.name
        );
    }
}

#[test]
fn the_closed_forms_of_the_exact_probabilities_hold() {
    // P(Gamma(1, 1) > x) = exp(-x); P(Gamma(2, 1) > x) = (1 + x) exp(-x).
    assert!((gamma_sf_integer(1, 3.0) - (-3.0f64).exp()).abs() < 1e-15);
    assert!((gamma_sf_integer(2, 3.0) - 4.0 * (-3.0f64).exp()).abs() < 1e-15);
    // The figures: Phi(-4.7534), P(chi2_10 > 46.863), P(Gamma(10) > 32.710) ~ 1e-6.
    let exact: Vec<f64> = problems().iter().map(|p| p.exact).collect();
    assert!((exact[0] - normal_sf(4.7534)).abs() < 1e-20);
    for p in exact {
        assert!((p - 1e-6).abs() < 3e-10, "{p}");
    }
}

/// A failure domain no level reaches gives a bound, p0^levels, not an estimate of 0.
#[test]
fn an_unreachable_failure_gives_the_bound_p0_to_the_levels() {
    let s = Settings {
        per_level: 100,
        max_levels: 3,
        ..SETTINGS
    };
    let layout = Layout::of(&s).unwrap();
    let r = run(&s, &layout, 2, &mut Func(|u: &[f64]| 100.0 - u[0])).unwrap();
    let Estimate::Below { upper } = r.estimate else {
        panic!("{:?}", r.estimate)
    };
    assert!((upper - 1e-3).abs() < 1e-18, "{upper}");
    assert_eq!(r.runs, 100 + 2 * 90);
    // The design point is then the case closest to failing: the largest u[0] seen.
    let (_, u, g) = r.design_point.unwrap();
    assert!((g - (100.0 - u[0])).abs() < 1e-12 && u[0] > 2.0, "{u:?}");
}

/// A limit state with plateaus (a 0/1 flag) cannot define levels: refused, with the level.
#[test]
fn a_flag_without_a_continuous_margin_is_refused() {
    let s = Settings {
        per_level: 100,
        ..SETTINGS
    };
    let layout = Layout::of(&s).unwrap();
    let err = run(&s, &layout, 2, &mut Func(|u: &[f64]| f64::from(u[0] < 3.0))).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("level 0 is degenerate") && text.contains("10th"),
        "{text}"
    );
}

/// Every id of the layout is located where the batches put it, and the levels tile the ids.
#[test]
fn the_layout_places_each_case_of_each_level() {
    let layout = Layout::of(&SETTINGS).unwrap();
    assert_eq!((layout.chains, layout.steps), (100, 10));
    assert_eq!(layout.max_runs(), 1000 + 9 * 900);
    for level in 1..10u32 {
        for step in 1..10u64 {
            for chain in [0u64, 57, 99] {
                let id = layout.start(level) + (step - 1) * 100 + chain;
                let at = layout.locate(id).unwrap();
                assert_eq!((at.level, at.chain, at.step), (level, Some(chain), step));
            }
        }
    }
    assert_eq!(layout.locate(999).unwrap().chain, None);
    assert_eq!(layout.locate(layout.max_runs()), None);
    assert!(Layout::of(&Settings {
        p0: 0.3,
        ..SETTINGS
    })
    .is_none());
    assert!(Layout::of(&Settings {
        per_level: 1005,
        ..SETTINGS
    })
    .is_none());
}

/// Au & Beck's gamma: 0 for independent states in expectation, Ns - 1 for chains that never
/// move (every state a copy of its seed).
#[test]
fn the_chain_correlation_factor_has_its_limits() {
    let frozen: Vec<Vec<bool>> = (0..100).map(|j| vec![j % 10 == 0; 10]).collect();
    let (gamma, cov) = level_cov(&frozen, 0.1, true);
    assert!((gamma - 9.0).abs() < 1e-12, "{gamma}");
    assert!((cov - (0.9 / 100.0 * 10.0f64).sqrt()).abs() < 1e-12);
    // Independent indicators with p = 0.1 from a fixed pseudo-random sequence.
    let mut x: u64 = 12345;
    let mut coin = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 33).is_multiple_of(10)
    };
    let free: Vec<Vec<bool>> = (0..1000)
        .map(|_| (0..10).map(|_| coin()).collect())
        .collect();
    let p = free.iter().flatten().filter(|&&b| b).count() as f64 / 1e4;
    let (gamma, _) = level_cov(&free, p, true);
    assert!(gamma.abs() < 0.15, "{gamma}");
    assert_eq!(level_cov(&free, p, false).0, 0.0);
}

/// No failure in n runs is the one-sided 95 % bound 1 - 0.05^(1/n), about 3/n, never 0.
#[test]
fn plain_monte_carlo_without_failures_reports_the_one_sided_bound() {
    let Some(Estimate::Below { upper }) = Estimate::monte_carlo(0, 1000) else {
        panic!("no bound")
    };
    assert!((upper - (1.0 - 0.05f64.powf(1e-3))).abs() < 1e-15);
    assert!((upper * 1000.0 - 3.0).abs() < 0.01);
    let Some(Estimate::Value {
        probability,
        low,
        high,
        ..
    }) = Estimate::monte_carlo(5, 1000)
    else {
        panic!("no estimate")
    };
    assert!(probability == 5e-3 && low < 5e-3 && high > 5e-3);
}

/// The isoprobabilistic map is F^-1(Phi(z)), exact in the tails where Phi(z) rounds to 1.
#[test]
fn standard_normals_map_to_each_distribution_through_its_cdf() {
    let dists = [
        Distribution::Normal { mean: 1.0, sd: 0.1 },
        Distribution::LogNormal {
            median: 2.0,
            sigma: 0.3,
        },
        Distribution::Uniform {
            low: -1.0,
            high: 3.0,
        },
        Distribution::TruncatedNormal {
            mean: 0.0,
            sd: 1.0,
            low: -1.0,
            high: 2.0,
        },
    ];
    for d in dists {
        for k in -40..=40 {
            let z = f64::from(k) / 10.0;
            let (via_u, direct) = (d.quantile(normal_cdf(z)), d.from_standard_normal(z));
            assert!(
                (via_u - direct).abs() < 1e-9 * via_u.abs().max(1.0),
                "{d:?} at {z}"
            );
        }
        // Far out the map keeps rising (or sits at the top of a bounded support).
        let (a, b) = (d.from_standard_normal(8.0), d.from_standard_normal(9.0));
        let (lo, hi) = d.support();
        assert!(a <= b && b < hi && a > lo, "{d:?}: {a} {b}");
    }
    // The uniform's upper tail from the survival function: 6.2e-16 below the top at z = 8,
    // to the spacing of doubles below 1 (1.1e-16); through Phi(8) it would be 1 - 1.1e-16.
    let u = Distribution::Uniform {
        low: 0.0,
        high: 1.0,
    };
    assert!((1.0 - u.from_standard_normal(8.0) - normal_sf(8.0)).abs() < 1.2e-16);
}

/// On the tether: `campaigns/slack-rare.toml` by subset simulation agrees with the 10^6-case
/// Monte Carlo run kept in `reports/reliability/` (intervals overlapping), from at most 1 % of
/// its runs.
#[test]
fn slack_rare_agrees_with_the_kept_monte_carlo_run_from_one_percent_of_its_runs() {
    use tethermc::campaign::reliability::ReliabilityReport;
    let kept: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string("reports/reliability/slack-rare-monte-carlo.json").unwrap(),
    )
    .unwrap();
    let mc_cases = kept["cases"].as_u64().unwrap();
    let Some(Estimate::Value { low, high, .. }) =
        Estimate::monte_carlo(kept["slack"].as_u64().unwrap(), mc_cases)
    else {
        panic!("the kept run has no slack case")
    };
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("slack-rare");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tethermc"))
        .args(["run", "campaigns/slack-rare.toml", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.code().is_some_and(|c| c <= 1), "{out:?}");
    let r = ReliabilityReport::read(&dir).unwrap();
    let (lo, hi) = r
        .interval_95
        .expect("the subset simulation reached failure");
    println!(
        "subset {:?} in [{lo:.3e}, {hi:.3e}] from {} runs; Monte Carlo [{low:.3e}, {high:.3e}]",
        r.probability, r.runs
    );
    assert!(lo <= high && low <= hi, "the intervals do not overlap");
    assert!(r.runs * 100 <= mc_cases, "{} runs", r.runs);
}
