//! The paper reproduced (`tethermc paper`): the two nominal scenarios rerun, the figures
//! equivalent to Figs. 4a-f (station-keeping) and 5a-f (deployment) with the paper's axes and
//! units, and a table of every figure the paper states next to the value tethermc computes.
//! Everything in the table comes from the code and the two runs, so [`readme`] is
//! deterministic: a test regenerates it and compares it with the committed
//! `reports/paper/README.md`.

use super::number;
use super::plot::{Axis, Figure, PlotError, Scale, Shape, BLUE, GREY};
use crate::physics::constants::{G0_M_S2, STATE_LEN};
use crate::physics::control::{ControlState, Phase};
use crate::physics::dynamics::Model;
use crate::physics::params::{Params, Scenario};
use crate::physics::recorder::{MemoryRecorder, NullRecorder, Sample};
use crate::physics::scenario::{orbit_centre_offset_m, place, station_keeping_equilibrium};
use crate::physics::sim::{simulate, RunResult, SimError, SimOptions};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Sampling of the reruns: fine enough for the 229-s longitudinal oscillation of Fig. 4.
pub const SAMPLE_INTERVAL_S: f64 = 5.0;
/// Phase I starts with a short transient while the initial state settles onto the
/// exponential law; theta is compared with theta_c after it.
pub const PHASE_ONE_SETTLE_S: f64 = 300.0;
/// The tensions are compared after the first seconds of the deployment, as in
/// `tests/paper_claims.rs`.
pub const TENSION_COMPARE_FROM_S: f64 = 100.0;

#[derive(Debug, thiserror::Error)]
pub enum PaperError {
    #[error("the nominal {scenario} run")]
    Sim {
        scenario: Scenario,
        source: SimError,
    },
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("writing {}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// One nominal run and its history.
#[derive(Debug, Clone)]
pub struct Nominal {
    pub params: Params,
    pub result: RunResult,
    pub samples: Vec<Sample>,
}

impl Nominal {
    /// The paper's run of `scenario`: nominal parameters, the paper's duration, rtol 1e-9.
    pub fn simulate(scenario: Scenario) -> Result<Self, PaperError> {
        let params = Params::nominal(scenario);
        let mut rec = MemoryRecorder::every(SAMPLE_INTERVAL_S);
        let opts = SimOptions::for_scenario(scenario);
        let result = simulate(&params, scenario, &opts, &mut rec)
            .map_err(|source| PaperError::Sim { scenario, source })?;
        Ok(Nominal {
            params,
            result,
            samples: rec.samples,
        })
    }

    /// max of `f` over the samples from `t0_s` to `t1_s`.
    fn max_over(&self, t0_s: f64, t1_s: f64, f: impl Fn(&Sample) -> f64) -> f64 {
        self.samples
            .iter()
            .filter(|s| s.t_s >= t0_s && s.t_s <= t1_s)
            .map(f)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// The tolerance at which the station-keeping micro-g has converged (to 3 digits: rtol 1e-10
/// and 1e-11 give the same peak to 15 %, 1-s steps the same to 0.01 %).
pub const CONVERGED_RTOL: f64 = 1e-12;

/// Both runs of the paper.
#[derive(Debug, Clone)]
pub struct PaperRuns {
    pub stationkeeping: Nominal,
    pub deployment: Nominal,
    /// The station-keeping run's `residual_accel_peak_g` at [`CONVERGED_RTOL`]: how much of
    /// the figure at rtol 1e-9 is the physics.
    pub stationkeeping_converged_peak_g: f64,
}

impl PaperRuns {
    pub fn simulate() -> Result<Self, PaperError> {
        let scenario = Scenario::Stationkeeping;
        let opts = SimOptions {
            rtol: CONVERGED_RTOL,
            ..SimOptions::for_scenario(scenario)
        };
        let converged = simulate(
            &Params::nominal(scenario),
            scenario,
            &opts,
            &mut NullRecorder,
        )
        .map_err(|source| PaperError::Sim { scenario, source })?;
        Ok(PaperRuns {
            stationkeeping: Nominal::simulate(scenario)?,
            deployment: Nominal::simulate(Scenario::Deployment)?,
            stationkeeping_converged_peak_g: converged.metrics.residual_accel_peak_g,
        })
    }

    fn of(&self, scenario: Scenario) -> &Nominal {
        match scenario {
            Scenario::Stationkeeping => &self.stationkeeping,
            Scenario::Deployment => &self.deployment,
        }
    }
}

/// A quantity on one axis: its label with the unit, how to read it off a sample, its scale.
#[derive(Clone, Copy)]
struct Quantity {
    label: &'static str,
    value: fn(&Sample, &Params) -> f64,
    scale: Scale,
}

impl Quantity {
    const fn linear(label: &'static str, value: fn(&Sample, &Params) -> f64) -> Self {
        Quantity {
            label,
            value,
            scale: Scale::Linear,
        }
    }
}

const TIME: Quantity = Quantity::linear("time (s)", |s, _| s.t_s);

/// Position of mass `i` relative to the C.M. of the three masses, (x, z).
fn relative_to_cm(s: &Sample, p: &Params, i: usize) -> [f64; 2] {
    let m = [p.m1_kg, p.m2_kg, p.m3_kg];
    let cm = |c: usize| (0..3).map(|k| m[k] * s.position_m[k][c]).sum::<f64>() / p.total_mass_kg();
    [s.position_m[i][0] - cm(0), s.position_m[i][1] - cm(1)]
}

/// One figure of the paper.
pub struct PaperFigure {
    /// "4a".
    pub id: &'static str,
    /// Names the file: fig4a-tether1-length.png.
    slug: &'static str,
    /// What it shows, after "Fig. 4a".
    what: &'static str,
    pub scenario: Scenario,
    /// `None`: against time.
    x: Option<Quantity>,
    y: Quantity,
}

/// Figs. 4a-f and 5a-f, in the paper's order.
pub const FIGURES: [PaperFigure; 12] = {
    use Scenario::{Deployment as D, Stationkeeping as S};
    const fn fig(
        id: &'static str,
        slug: &'static str,
        what: &'static str,
        scenario: Scenario,
        y: Quantity,
    ) -> PaperFigure {
        PaperFigure {
            id,
            slug,
            what,
            scenario,
            x: None,
            y,
        }
    }
    [
        fig(
            "4a",
            "tether1-length",
            "Station-keeping: tether 1 length",
            S,
            Quantity::linear("tether 1 length l1 (m)", |s, _| s.l_m[0]),
        ),
        fig(
            "4b",
            "damper1-length",
            "Station-keeping: damper 1 length",
            S,
            Quantity::linear("damper 1 length ld1 (m)", |s, _| s.ld_m[0]),
        ),
        fig(
            "4c",
            "theta",
            "Station-keeping: libration angle",
            S,
            Quantity::linear("libration angle θ (deg)", |s, _| s.theta_deg),
        ),
        fig(
            "4d",
            "eps",
            "Station-keeping: lateral displacement of m2",
            S,
            Quantity::linear("lateral displacement ε (m)", |s, _| s.eps_m),
        ),
        fig(
            "4e",
            "accel-horizontal",
            "Station-keeping: horizontal acceleration at the g-laboratory",
            S,
            Quantity::linear("horizontal acceleration a_x (g)", |s, _| s.accel_lab_g[0]),
        ),
        fig(
            "4f",
            "accel-vertical",
            "Station-keeping: vertical acceleration at the g-laboratory",
            S,
            Quantity::linear("vertical acceleration a_z (g)", |s, _| s.accel_lab_g[1]),
        ),
        fig(
            "5a",
            "tether1-length",
            "Deployment: tether 1 length",
            D,
            Quantity::linear("tether 1 length l1 (m)", |s, _| s.l_m[0]),
        ),
        fig(
            "5b",
            "tether1-speed",
            "Deployment: tether 1 speed",
            D,
            Quantity::linear("tether 1 speed dl1/dt (m/s)", |s, _| s.l_rate_m_s[0]),
        ),
        fig(
            "5c",
            "theta",
            "Deployment: libration angle",
            D,
            Quantity::linear("libration angle θ (deg)", |s, _| s.theta_deg),
        ),
        PaperFigure {
            id: "5d",
            slug: "m1-trajectory",
            what: "Deployment: trajectory of mass 1 relative to the C.M. (side view)",
            scenario: D,
            x: Some(Quantity::linear(
                "x, along the flight direction (m)",
                |s, p| relative_to_cm(s, p, 0)[0],
            )),
            y: Quantity {
                label: "z, toward the Earth (m)",
                value: |s, p| relative_to_cm(s, p, 0)[1],
                scale: Scale::Down,
            },
        },
        fig(
            "5e",
            "eps",
            "Deployment: lateral displacement of m2",
            D,
            Quantity::linear("lateral displacement ε (m)", |s, _| s.eps_m),
        ),
        fig(
            "5f",
            "tension1",
            "Deployment: tension in tether 1",
            D,
            Quantity::linear("tension in tether 1 T1 (N)", |s, _| s.tension_n[0]),
        ),
    ]
};

impl PaperFigure {
    /// "fig4a-tether1-length.png".
    pub fn file(&self) -> String {
        format!("fig{}-{}.png", self.id, self.slug)
    }

    /// "Fig. 4a  Station-keeping: tether 1 length".
    pub fn title(&self) -> String {
        format!("Fig. {}  {}", self.id, self.what)
    }

    /// The figure for `runs`. Time plots of the deployment mark the phase switches.
    pub fn figure(&self, runs: &PaperRuns) -> Figure {
        let run = runs.of(self.scenario);
        let p = &run.params;
        let x = self.x.unwrap_or(TIME);
        let points = run
            .samples
            .iter()
            .map(|s| ((x.value)(s, p), (self.y.value)(s, p)))
            .collect();
        let mut fig = Figure::new(
            &self.title(),
            Axis::new(x.label, x.scale),
            Axis::new(self.y.label, self.y.scale),
        );
        if self.scenario == Scenario::Deployment && self.x.is_none() {
            let m = &run.result.metrics;
            let switches = [m.decel_start_s, m.transition_start_s, m.transition_end_s];
            for (k, t) in switches.into_iter().flatten().enumerate() {
                let label = if k == 0 {
                    "phase switches: t_E, t_T, t_T + ΔT"
                } else {
                    ""
                };
                fig = fig.layer(Shape::VLine(t), GREY, label);
            }
        }
        fig.layer(Shape::Line(points), BLUE, "")
    }
}

/// One row of the table: a figure the paper states and what tethermc computes.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    pub what: &'static str,
    pub paper: String,
    pub computed: String,
    pub difference: String,
    pub how: String,
}

fn with_unit(v: f64, unit: &str) -> String {
    if unit.is_empty() {
        number(v)
    } else {
        format!("{} {unit}", number(v))
    }
}

fn signed(v: f64, unit: &str) -> String {
    let s = with_unit(v, unit);
    if v > 0.0 {
        format!("+{s}")
    } else {
        s
    }
}

/// tethermc's `computed` against the paper's `reference` (stated as `paper`): the difference
/// absolute and relative, "0" below a relative 1e-9 (rounding of the last bit).
fn versus(
    what: &'static str,
    paper: String,
    reference: f64,
    computed: f64,
    unit: &str,
    how: &str,
) -> Claim {
    let d = computed - reference;
    let difference = if d.abs() <= 1e-9 * reference.abs() {
        "0".to_string()
    } else {
        format!(
            "{} ({} %)",
            signed(d, unit),
            signed(100.0 * d / reference, "")
        )
    };
    Claim {
        what,
        paper,
        computed: with_unit(computed, unit),
        difference,
        how: how.to_string(),
    }
}

/// A number the paper prints, exactly as printed, against tethermc's.
fn compare(what: &'static str, paper: &str, computed: f64, unit: &str, how: &str) -> Claim {
    let reference = paper.parse().expect("the paper's numbers are numbers");
    let printed = if unit.is_empty() {
        paper.to_string()
    } else {
        format!("{paper} {unit}")
    };
    versus(what, printed, reference, computed, unit, how)
}

/// A statement without a number ("very close"): what tethermc measures, as the difference too.
fn measured(what: &'static str, paper: &str, measure: &str, value: String, how: &str) -> Claim {
    Claim {
        what,
        paper: paper.to_string(),
        computed: format!("{measure} = {value}"),
        difference: value,
        how: how.to_string(),
    }
}

/// Times of the upward zero crossings of `f`, by linear interpolation between samples.
fn upward_crossings(samples: &[Sample], f: impl Fn(&Sample) -> f64) -> Vec<f64> {
    samples
        .windows(2)
        .filter_map(|w| {
            let (a, b) = (f(&w[0]), f(&w[1]));
            (a < 0.0 && b >= 0.0).then(|| w[0].t_s + (w[1].t_s - w[0].t_s) * a / (a - b))
        })
        .collect()
}

/// Every figure the paper states, in the paper's order, with tethermc's value.
pub fn claims(runs: &PaperRuns) -> Vec<Claim> {
    let (sk, dep) = (&runs.stationkeeping, &runs.deployment);
    let p = &sk.params;
    let omega = p.omega_rad_s();
    let omega_l = p.omega_l_rad_s();
    let eq = station_keeping_equilibrium(p);
    let (sm, dm) = (&sk.result.metrics, &dep.result.metrics);
    let nan = f64::NAN;
    let (t_e, t_t, t_end) = (
        dm.decel_start_s.unwrap_or(nan),
        dm.transition_start_s.unwrap_or(nan),
        dm.transition_end_s.unwrap_or(nan),
    );
    let phase_one = ControlState::new(Phase::Acceleration);
    let l_e1 = Model::new(&dep.params)
        .law
        .commanded(&phase_one, t_e, &[0.0; STATE_LEN], [0.0; 2])[0];
    let theta_c = dep.params.theta_c_deg;
    let phase_one_dev = dep.max_over(PHASE_ONE_SETTLE_S, t_e, |s| (s.theta_deg - theta_c).abs());
    let tension_gap = dep.max_over(TENSION_COMPARE_FROM_S, f64::INFINITY, |s| {
        (s.tension_n[0] - s.tension_n[1]).abs() / s.tension_n[0].max(s.tension_n[1])
    });
    let m2_from_cm = dep.max_over(0.0, f64::INFINITY, |s| {
        let r = relative_to_cm(s, &dep.params, 1);
        r[0].hypot(r[1])
    });
    let crossings = upward_crossings(&sk.samples, |s| s.theta_deg);
    let libration_measured_s = match crossings.as_slice() {
        [first, .., last] => (last - first) / (crossings.len() - 1) as f64,
        _ => nan,
    };
    let libration_s = 2.0 * PI / (3f64.sqrt() * omega);
    // Damped by the law (rate K_theta Omega) and lengthened by the elastic tethers (MODEL.md).
    let elastic = 3.0 * omega * omega / (1.0 + 4.0 * omega * omega / (omega_l * omega_l));
    let damping = p.k_theta_per_rad * omega;
    let libration_expected_s = 2.0 * PI / (elastic - damping * damping).sqrt();
    let last = |run: &Nominal| *run.samples.last().expect("a run has samples");
    let (sk_end, dep_end) = (last(sk), last(dep));
    vec![
        compare(
            "Tether length, Space Station to end platform (Introduction: 10 km)",
            "10000",
            p.l_sk1_m + p.l_sk2_m,
            "m",
            "l_sk1 + l_sk2, l_sk2 = l_sk1 m1/m3",
        ),
        compare(
            "Orbit centre to C.M., g-laboratory at the C.M. (Introduction)",
            "1.2",
            orbit_centre_offset_m(p, &place(p, &eq, 0.0, 0.0)),
            "m",
            "Eq. 1, inverse-square gravity, station-keeping equilibrium",
        ),
        compare(
            "Gravity gradient at the end platform (Introduction: approximately)",
            "1e-2",
            3.0 * omega * omega * eq.s_m[2].abs() / G0_M_S2,
            "g",
            "3 Ω² l_oc (Eq. 2), l_oc = distance of m3 from the C.M. at equilibrium",
        ),
        compare(
            "Longitudinal frequency ω_l1 = ω_l2 (Eq. 38)",
            "2.74e-2",
            omega_l,
            "rad/s",
            "√(EA/(l_sk1 m1))",
        ),
        compare(
            "Longitudinal frequency in Hz (Eq. 38)",
            "4.4e-3",
            omega_l / (2.0 * PI),
            "Hz",
            "ω_l/2π",
        ),
        compare(
            "Damper spring k1 (Eq. 39)",
            "67.81",
            p.damper_k1_n_per_m,
            "N/m",
            "EA/l_sk1",
        ),
        compare(
            "Damper spring k2 (Eq. 39)",
            "6.781",
            p.damper_k2_n_per_m,
            "N/m",
            "EA/l_sk2",
        ),
        compare(
            "Damper dashpot b1 (Eq. 39)",
            "4460.24",
            p.damper_b1_n_s_per_m,
            "N s/m",
            "2 ξ ω_l m1, ξ = 0.9",
        ),
        compare(
            "Damper dashpot b2 (Eq. 39)",
            "446.024",
            p.damper_b2_n_s_per_m,
            "N s/m",
            "2 ξ ω_l m3 (Eq. 39 prints m2, a misprint: MODEL.md)",
        ),
        compare(
            "l_sk1/l_sk2 = m3/m1 (Eq. 39)",
            "0.1",
            p.l_sk1_m / p.l_sk2_m,
            "",
            "the natural lengths",
        ),
        compare(
            "Libration/lateral gain K_θ (Eq. 37)",
            "0.55",
            p.k_theta_per_rad,
            "1/rad",
            "parameter",
        ),
        compare(
            "Tether length change per degree of θ that K_θ is sized for",
            "1",
            100.0 * p.k_theta_per_rad * PI / 180.0,
            "%",
            "100 K_θ × (1 deg in rad)",
        ),
        Claim {
            what: "Deployment rate α from θ_c = 30 deg (Eq. 41)",
            paper: "(3/4) Ω sin 2θ_c".into(),
            computed: with_unit(dep.params.alpha_per_s(), "1/s"),
            difference: "formula only".into(),
            how: "Params::alpha_per_s".into(),
        },
        compare(
            "l_E1, tether 1 at the end of phase I (Eq. 44)",
            "500",
            l_e1,
            "m",
            "the phase I law at the run's switch to phase II, t_E",
        ),
        compare(
            "l_f1 = l_sk1 + σ (Eq. 44)",
            "1009",
            dep.params.l_f1_m(),
            "m",
            "Params::l_f1_m",
        ),
        compare(
            "Transition duration ΔT (Eq. 44)",
            "2000",
            t_end - t_t,
            "s",
            "end minus start of phase III in the run",
        ),
        compare(
            "Transition starts: first ripple of Fig. 5b (approximately)",
            "5500",
            t_t,
            "s",
            "Eq. 42 trigger located in the run",
        ),
        compare(
            "Transition ends: second ripple of Fig. 5b (approximately)",
            "7500",
            t_end,
            "s",
            "t_T + ΔT in the run",
        ),
        compare(
            "Deployment completed in approximately 3 h",
            "3",
            dm.settling_time_s.unwrap_or(nan) / 3600.0,
            "h",
            "settling time: last exceedance of 0.5 deg, 1 cm, 1 % of l_1eq (MODEL.md)",
        ),
        measured(
            "θ constantly equal to θ_c during phase I (Fig. 5c)",
            "θ = θ_c = 30 deg",
            "max |θ − θ_c|",
            with_unit(phase_one_dev, "deg"),
            "samples from 300 s (start transient) to t_E",
        ),
        measured(
            "Tension in tether 1 very close to tether 2 (Fig. 5f)",
            "very close",
            "max |T1 − T2|/T",
            format!("{} %", number(100.0 * tension_gap)),
            "samples after the first 100 s",
        ),
        measured(
            "Mass 2 very close to the C.M. throughout the deployment (Fig. 5d)",
            "very close",
            "max |r2 − r_cm|",
            with_unit(m2_from_cm, "m"),
            "all samples",
        ),
        compare(
            "Tether 2 like tether 1 scaled up by 10 (deployment)",
            "10",
            dep_end.l_m[1] / dep_end.l_m[0],
            "",
            "l_2/l_1 at the end of the run",
        ),
        measured(
            "No tether slackening in the nominal deployment",
            "none",
            "slack events",
            (dm.slack_events_1 + dm.slack_events_2).to_string(),
            "slack onsets located in the run",
        ),
        compare(
            "Damper 2 like damper 1 scaled up by 10 (station-keeping)",
            "10",
            sk_end.ld_m[1] / sk_end.ld_m[0],
            "",
            "l_d2/l_d1 at the end of the run",
        ),
        Claim {
            what: "Acceleration at the g-laboratory at the end of station-keeping",
            paper: "well below 1e-8 g".into(),
            computed: with_unit(sm.residual_accel_peak_g, "g"),
            difference: format!("{} × the bound", number(sm.residual_accel_peak_g / 1e-8)),
            how: format!(
                "peak |a_lab| over the last 1000 s; at rtol {CONVERGED_RTOL:e}: {} g ({} % \
                 apart)",
                number(runs.stationkeeping_converged_peak_g),
                number(
                    100.0 * (sm.residual_accel_peak_g / runs.stationkeeping_converged_peak_g - 1.0)
                )
            ),
        },
        compare(
            "1 orbit (Figs. 4 and 5)",
            "5677",
            2.0 * PI / omega,
            "s",
            "2π/Ω at 500 km",
        ),
        versus(
            "Libration period 2π/(√3 Ω) (Eq. 31), measured in Fig. 4c",
            format!("{} s", number(libration_s)),
            libration_s,
            libration_measured_s,
            "s",
            &format!(
                "mean spacing of the upward zero crossings of θ; the law's damping K_θ Ω and \
                 the elastic tethers give 2π/√(3Ω²/(1 + 4Ω²/ω_l²) − (K_θ Ω)²) = {} s",
                number(libration_expected_s)
            ),
        ),
    ]
}

/// Text for a Markdown table cell.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// The README of `reports/paper/`: the figures and the table of claims.
pub fn readme(runs: &PaperRuns) -> String {
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(w, "# The paper reproduced: Figs. 4 and 5\n");
    let _ = writeln!(
        w,
        "Generated by `scripts/reproduce-paper.sh` (`tethermc paper --out reports/paper`): do not \
         edit. `cargo test --test paper` regenerates this file from the code and fails when it \
         differs. The conventions and the paper's misprints are those of MODEL.md; runs at rtol \
         1e-9, sampled every {} s.\n",
        number(SAMPLE_INTERVAL_S)
    );
    for (scenario, heading, setup) in [
        (
            Scenario::Stationkeeping,
            "## Fig. 4: station-keeping",
            "14,000 s from theta_I = 1 deg, eps_I = 0.10 m about the natural lengths l_sk = 909 m and \
             9,090 m (the equilibrium for the lengths the law commands at t = 0), the reels under \
             the libration/lateral law (Eq. 37) from the start.",
        ),
        (
            Scenario::Deployment,
            "## Fig. 5: deployment",
            "20,000 s from l_I = 20 m and 200 m at theta_I = theta_c = 30 deg, eps_I = 0.05 m: \
             phase I (acceleration), II (deceleration), III (transition, Delta T = 2,000 s), \
             then station-keeping. Grey lines mark the phase switches.",
        ),
    ] {
        let _ = writeln!(w, "{heading}\n\n{setup} 1 orbit = 5677 s.\n");
        let figures: Vec<&PaperFigure> =
            FIGURES.iter().filter(|f| f.scenario == scenario).collect();
        let _ = writeln!(w, "| | |\n|---|---|");
        for pair in figures.chunks(2) {
            let cells: Vec<String> = pair
                .iter()
                .map(|f| format!("![Fig. {}]({})<br>{}", f.id, f.file(), f.title()))
                .collect();
            let _ = writeln!(w, "| {} |", cells.join(" | "));
        }
        let _ = writeln!(w);
    }
    let _ = writeln!(w, "## Every figure the paper states\n");
    let _ = writeln!(
        w,
        "| what the paper states | paper | tethermc | difference | how tethermc gets it |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|");
    for c in claims(runs) {
        let _ = writeln!(
            w,
            "| {} |",
            [c.what, &c.paper, &c.computed, &c.difference, &c.how]
                .map(cell)
                .join(" | ")
        );
    }
    s
}

/// Reruns both scenarios and writes the twelve figures and README.md into `dir`; returns the
/// files written.
pub fn write(dir: &Path) -> Result<Vec<PathBuf>, PaperError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PaperError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let runs = PaperRuns::simulate()?;
    let mut written = Vec::new();
    for f in &FIGURES {
        let path = dir.join(f.file());
        std::fs::write(&path, f.figure(&runs).png()?).map_err(io(&path))?;
        written.push(path);
    }
    let path = dir.join("README.md");
    std::fs::write(&path, readme(&runs)).map_err(io(&path))?;
    written.push(path);
    Ok(written)
}
