//! Runs the hybrid system: DOP853 between events, events located on the dense output and the
//! integration restarted at each one, so that no step straddles a kink (slack onset and end,
//! phase switches, the end of the transition, sensor updates).

use super::constants::{damper, pos_x, vel_x, STATE_LEN};
use super::control::{MeasurementError, Phase};
use super::dynamics::{Mode, Model, TetherState};
use super::geometry::{
    attitude, tether_rate_m_s, tether_vector, theta1_rate_rad_s, Attitude, State,
};
use super::integrator::{Dop853, IntegratorError, Tolerances, STABLE_H_LAMBDA};
use super::metrics::{Metrics, MetricsAccumulator};
use super::params::{ParamError, Params, Scenario};
use super::recorder::{Event, EventKind, Recorder, Sample};
use super::scenario::{initial_condition, station_keeping_equilibrium, InitialCondition};

/// The smallest relative tolerance, SciPy's floor of 100 machine epsilons (2.2e-14) rounded
/// up to a number one can write: below it the error estimate of a step is rounding, steps are
/// rejected down to nothing, and every case would end on its budget.
pub const MIN_RTOL: f64 = 2.5e-14;

/// Integration settings of one run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SimOptions {
    pub duration_s: f64,
    /// Relative tolerance; absolute tolerances follow MODEL.md's convention (see [`tolerances`]).
    pub rtol: f64,
    pub max_step_s: f64,
    /// Budget of right-hand-side evaluations; a run that needs more is an error.
    pub max_rhs_evals: u64,
}

/// Event times are located to this bracket width on the dense output.
pub const EVENT_TIME_TOL_S: f64 = 1e-7;
/// Residual micro-g is sampled on a grid of this spacing inside the final window.
pub const ACCEL_SAMPLE_DT_S: f64 = 2.0;

impl SimOptions {
    /// Checks the options before anything is run or written.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |what: String| Err(SimError::Options(what));
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return bad(format!(
                "duration {} s must be positive and finite",
                self.duration_s
            ));
        }
        if !(MIN_RTOL..1.0).contains(&self.rtol) {
            return bad(format!(
                "rtol = {} must be in [{}, 1) (below about 100 machine epsilons the error \
                 estimate is rounding noise and the step shrinks to nothing)",
                super::params::shown(self.rtol),
                super::params::shown(MIN_RTOL)
            ));
        }
        if self.max_step_s.is_nan() || self.max_step_s <= 0.0 {
            return bad(format!("max step = {} s must be positive", self.max_step_s));
        }
        Ok(())
    }

    pub fn for_scenario(scenario: Scenario) -> Self {
        SimOptions {
            duration_s: scenario.nominal_duration_s(),
            rtol: 1e-9,
            max_step_s: f64::INFINITY,
            max_rhs_evals: 5_000_000,
        }
    }
}

/// Where the sensor errors the controller sees come from. The held error changes only at
/// [`Sensor::next_update_s`], which is a time event of the run.
pub trait Sensor {
    /// Time of the next change of the held measurement error (infinite if none).
    fn next_update_s(&self) -> f64;
    /// Called at [`Sensor::next_update_s`]: the error held from now on.
    fn update(&mut self) -> MeasurementError;
}

/// A sensor that reports the truth.
#[derive(Debug, Clone, Copy, Default)]
pub struct PerfectSensor;

impl Sensor for PerfectSensor {
    fn next_update_s(&self) -> f64 {
        f64::INFINITY
    }
    fn update(&mut self) -> MeasurementError {
        MeasurementError::default()
    }
}

/// Asked every [`WATCH_EVERY_STEPS`] steps whether to give up: the caller's wall-clock budget,
/// an interruption. The core reads no clock itself.
pub trait Watchdog {
    /// `Some(reason)` stops the run with [`SimError::Stopped`].
    fn check(&self) -> Option<String>;
}

/// Never stops a run.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unwatched;

impl Watchdog for Unwatched {
    fn check(&self) -> Option<String> {
        None
    }
}

/// Steps between two [`Watchdog::check`]s (a nominal deployment takes about 2,000).
pub const WATCH_EVERY_STEPS: u32 = 64;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Params(#[from] ParamError),
    /// The integrator gave up; `state` says where the system was (a tumbled system, or a
    /// tether far longer than commanded, is not a numerical accident).
    #[error("{error}; there {state}")]
    Integrator {
        error: IntegratorError,
        state: String,
    },
    #[error("budget of {budget} right-hand-side evaluations exhausted at t = {t_s:.3} s")]
    Budget { budget: u64, t_s: f64 },
    #[error("stopped at t = {t_s:.3} s: {reason}")]
    Stopped { reason: String, t_s: f64 },
    #[error("unphysical state: {0}")]
    Unphysical(String),
    #[error("invalid option: {0}")]
    Options(String),
}

/// The outcome of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    pub metrics: Metrics,
    pub final_t_s: f64,
    pub final_state: State,
    pub final_mode: Mode,
}

/// The integrator's error `e` with the state it stopped at (t, y): theta, eps and each
/// tether's length against its commanded length.
fn failed_at(e: IntegratorError, model: &Model, mode: &Mode, t: f64, y: &State) -> SimError {
    let att = attitude(y);
    let ts = model.tethers(mode, t, y);
    SimError::Integrator {
        error: e,
        state: format!(
            "theta = {:.2} deg, eps = {:.3} m, tether lengths {:.1} and {:.1} m for {:.1} and \
             {:.1} m commanded",
            att.theta_rad.to_degrees(),
            att.eps_m,
            ts.l_m[0],
            ts.l_m[1],
            ts.lc_m[0],
            ts.lc_m[1]
        ),
    }
}

/// Absolute tolerances per MODEL.md: positions rtol L, velocities rtol L Omega, damper lengths
/// 0.01 rtol L, with L the shortest commanded length at the start.
pub fn tolerances(rtol: f64, l_short_m: f64, omega_rad_s: f64) -> Tolerances<STATE_LEN> {
    let mut atol = [0.0; STATE_LEN];
    for i in 0..3 {
        for c in 0..2 {
            atol[pos_x(i) + c] = rtol * l_short_m;
            atol[vel_x(i) + c] = rtol * l_short_m * omega_rad_s;
        }
    }
    atol[damper(0)] = 0.01 * rtol * l_short_m;
    atol[damper(1)] = 0.01 * rtol * l_short_m;
    Tolerances { rtol, atol }
}

/// Runs a nominal scenario (or its dispersed variant) with perfect sensors.
pub fn simulate(
    p: &Params,
    scenario: Scenario,
    opts: &SimOptions,
    rec: &mut dyn Recorder,
) -> Result<RunResult, SimError> {
    p.validate()?;
    let model = Model::new(p);
    let ic = initial_condition(p, scenario, &model);
    simulate_from(p, &model, ic, opts, &mut PerfectSensor, rec, &Unwatched)
}

/// The largest step: the user's, or less where the fastest mode of the tethers (for the
/// commanded lengths `lc_m`) needs it to stay inside the integrator's stability region
/// ([`STABLE_H_LAMBDA`]). Left to itself, the step-size controller probed past the region's
/// boundary in station-keeping: a third of the steps were rejected, and the accepted ones near
/// it carried dense-output errors of up to 5e-9 g in a_lab at rtol 1e-9 (2.5e-10 g at rtol
/// 1e-12). Capped, rtol 1e-9 gives the converged figure with 15 % fewer evaluations.
fn stable_max_step_s(model: &Model, opts: &SimOptions, lc_m: [f64; 2]) -> f64 {
    let rate = model.fastest_rate_rad_s(lc_m);
    if rate.is_finite() && rate > 0.0 {
        opts.max_step_s.min(STABLE_H_LAMBDA / rate)
    } else {
        opts.max_step_s
    }
}

/// Model 2's right-hand side in one mode, returning the tether state it used. Inlined into the
/// integrator's step, where its values stay in registers between the stages.
fn rhs_for(model: &Model, mode: Mode) -> impl FnMut(f64, &State, &mut State) -> TetherState + '_ {
    #[inline(always)]
    move |t, y, dy| model.rhs(&mode, t, y, dy)
}

/// Settling criterion: > 0 when any of |theta|, |eps|, |l1 - l1_eq|/l1_eq exceeds its tolerance.
struct Settling {
    theta_rad: f64,
    eps_m: f64,
    l1_eq_m: f64,
    length_frac: f64,
}

impl Settling {
    fn excess(&self, att: Attitude, l1: f64) -> f64 {
        let a = att.theta_rad.abs() / self.theta_rad;
        let b = att.eps_m.abs() / self.eps_m;
        a.max(b).max(self.length_ratio(l1)) - 1.0
    }

    fn length_ratio(&self, l1: f64) -> f64 {
        (l1 - self.l1_eq_m).abs() / (self.l1_eq_m * self.length_frac)
    }

    /// `excess > 0`, with the attitude (an arctangent) computed only when the length alone
    /// does not decide.
    fn exceeded(&self, att: impl FnOnce() -> Attitude, l1: f64) -> bool {
        self.length_ratio(l1) > 1.0 || self.excess(att(), l1) > 0.0
    }
}

/// A uniform grid of instants t0 + k dt.
struct Grid {
    t0: f64,
    dt: f64,
    k: u64,
}

impl Grid {
    fn next(&self) -> f64 {
        self.t0 + self.k as f64 * self.dt
    }
}

/// A discrete change found inside a step.
#[derive(Debug, Clone, Copy)]
enum Crossing {
    Slack(usize),
    Trigger,
}

/// Illinois (modified regula falsi) on the dense output: the first time in (ta, tb] where
/// `g` changes sign, returned on the far side of the root.
fn locate<F, G>(ig: &mut Dop853<STATE_LEN>, f: &mut F, g: G, ta: f64, tb: f64) -> f64
where
    F: FnMut(f64, &State, &mut State) -> TetherState,
    G: Fn(f64, &State) -> f64,
{
    let (mut a, mut b) = (ta, tb);
    let ya = *ig.y_prev();
    // The bracket ends at the step's end, or inside the step (a sign change and back).
    let yb = ig.dense(f, tb);
    let (mut ga, mut gb) = (g(a, &ya), g(b, &yb));
    // The located instant is the first one on b's side. When b's value is not zero, a zero
    // counts on a's side: a step that starts on the root of the event that began it (where
    // g is exactly zero over a few ulps) then finds the next crossing, not its own start, and
    // the state it returns lies strictly past the root.
    let (a_negative, b_negative, b_strict) = (ga < 0.0, gb < 0.0, gb != 0.0);
    let reached = |g: f64| {
        if b_strict {
            g != 0.0 && (g < 0.0) == b_negative
        } else {
            g == 0.0 || (g < 0.0) != a_negative
        }
    };
    let mut side = 0;
    for _ in 0..200 {
        if b - a <= EVENT_TIME_TOL_S {
            break;
        }
        let mut t = (a * gb - b * ga) / (gb - ga);
        if !(t > a && t < b) {
            t = 0.5 * (a + b);
        }
        let gt = g(t, &ig.dense(f, t));
        if reached(gt) {
            b = t;
            gb = gt;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        } else {
            a = t;
            ga = gt;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        }
    }
    b
}

/// The stretch of tether i as the slack events see it: a value within rounding of zero (8 ulps
/// of the tether's length) is zero, so that the noise of the stretch around a root located a
/// moment ago is not taken for a new crossing (an onset and an end nanoseconds apart).
fn event_stretch(ts: &TetherState, i: usize) -> f64 {
    let s = ts.stretch_m[i];
    if s.abs() <= 8.0 * f64::EPSILON * ts.l_m[i] {
        0.0
    } else {
        s
    }
}

/// Whether a step may hide a sign change of a stretch and back: cheap tests on the stretches
/// at the step's ends, before the rates that [`interior_crossing`] needs are computed.
#[derive(Debug, Clone, Copy)]
struct DipWatch {
    /// |stretch| at the start of the step to come; `None` after a restart.
    start_m: Option<[f64; 2]>,
    /// A slowly forgotten maximum of |stretch| at the step ends since the tether last changed
    /// mode (x0.9 per step).
    reference_m: [f64; 2],
    /// The tether changed mode (or the run began) before this step: no reference yet.
    changed: [bool; 2],
}

impl DipWatch {
    fn new() -> Self {
        DipWatch {
            start_m: None,
            reference_m: [0.0; 2],
            changed: [true; 2],
        }
    }

    /// For each tether, whether the step (|stretch| `a` at its start, `b` at its end) must be
    /// examined: the first step after the tether changed mode, and every step whose ends come
    /// below half the reference. An oscillation deep enough to reach zero inside a step shows
    /// ends that low in the steps around it (DOP853 takes several steps per period), so the
    /// steps whose ends stay near the recent maximum need no more.
    fn suspect(&mut self, a: [f64; 2], b: [f64; 2]) -> [bool; 2] {
        self.start_m = Some(b);
        [0, 1].map(|i| {
            let low = a[i].min(b[i]);
            let suspect = self.changed[i] || low < 0.5 * self.reference_m[i];
            self.reference_m[i] = b[i].max(0.9 * self.reference_m[i]);
            self.changed[i] = false;
            suspect
        })
    }

    /// Tether i changed mode: its reference starts again.
    fn restart_tether(&mut self, i: usize) {
        self.reference_m[i] = 0.0;
        self.changed[i] = true;
    }
}

/// Where tether i's stretch may change sign and back inside the last step (ta, tb], whose
/// ends have the same sign: the cubic Hermite of the stretch through the values and rates at
/// the ends places its extremum; when that comes within a quarter of the ends' margin of zero
/// (or past it), the dense output is read at the extremum and beside it. Returns the first
/// instant found past zero, which ends the bracket of the crossing.
fn interior_crossing<F>(
    ig: &mut Dop853<STATE_LEN>,
    f: &mut F,
    (model, mode): (&Model, &Mode),
    ts_b: &TetherState,
    i: usize,
) -> Option<f64>
where
    F: FnMut(f64, &State, &mut State) -> TetherState,
{
    let (ta, tb) = (ig.t_prev(), ig.t());
    let (ya, yb) = (*ig.y_prev(), *ig.y());
    let ts_a = model.tethers(mode, ta, &ya);
    let rate_a = model.stretch_rates_m_s(mode, ta, &ya, &ts_a)[i];
    let rate_b = model.stretch_rates_m_s(mode, tb, &yb, ts_b)[i];
    let h = tb - ta;
    // Work with sign * stretch, positive at both ends (the start may sit on the root of the
    // event that began the step).
    let sign = if mode.slack[i] { -1.0 } else { 1.0 };
    let (s0, s1) = (sign * ts_a.stretch_m[i], sign * ts_b.stretch_m[i]);
    let (m0, m1) = (sign * h * rate_a, sign * h * rate_b);
    if !(s0 >= 0.0 && s1 > 0.0 && m0.is_finite() && m1.is_finite()) {
        return None;
    }
    let hermite = |x: f64| {
        let x2 = x * x;
        let x3 = x2 * x;
        (2.0 * x3 - 3.0 * x2 + 1.0) * s0
            + (x3 - 2.0 * x2 + x) * m0
            + (3.0 * x2 - 2.0 * x3) * s1
            + (x3 - x2) * m1
    };
    // Its derivative, A x^2 + B x + C, vanishes at the extrema.
    let qa = 6.0 * (s0 - s1) + 3.0 * (m0 + m1);
    let qb = 6.0 * (s1 - s0) - 4.0 * m0 - 2.0 * m1;
    let qc = m0;
    let roots = if qa.abs() < 1e-300 {
        [-qc / qb, f64::NAN]
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return None;
        }
        let r = disc.sqrt();
        [(-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa)]
    };
    let x_min = roots
        .into_iter()
        .filter(|x| *x > 0.0 && *x < 1.0)
        .min_by(|x, y| hermite(*x).total_cmp(&hermite(*y)))?;
    if hermite(x_min) > 0.25 * s0.min(s1) {
        return None;
    }
    [x_min - 0.2, x_min, x_min + 0.2]
        .into_iter()
        .filter(|x| *x > 0.0 && *x < 1.0)
        .map(|x| ta + x * h)
        .find(|&t| sign * event_stretch(&model.tethers(mode, t, &ig.dense(f, t)), i) < 0.0)
}

fn sample_of(model: &Model, mode: &Mode, t: f64, y: &State, ts: &TetherState) -> Sample {
    let att = attitude(y);
    let a = ts.accel_lab_g(model.mass_kg[1]);
    Sample {
        t_s: t,
        phase: mode.control.phase,
        theta_deg: att.theta_rad.to_degrees(),
        eps_m: att.eps_m,
        l_m: ts.l_m,
        l_rate_m_s: [tether_rate_m_s(y, 0), tether_rate_m_s(y, 1)],
        lc_m: ts.lc_m,
        ld_m: [y[damper(0)], y[damper(1)]],
        tension_n: ts.tension_n,
        accel_lab_g: a,
        accel_lab_abs_g: a[0].hypot(a[1]),
        position_m: [
            [y[pos_x(0)], y[pos_x(0) + 1]],
            [y[pos_x(1)], y[pos_x(1) + 1]],
            [y[pos_x(2)], y[pos_x(2) + 1]],
        ],
    }
}

/// The run loop shared by every entry point.
struct Run<'a> {
    model: &'a Model,
    mode: Mode,
    acc: MetricsAccumulator,
    settling: Settling,
    rec: &'a mut dyn Recorder,
    trace: Option<Grid>,
    accel: Grid,
}

impl Run<'_> {
    fn emit(&mut self, kind: EventKind, t_s: f64) {
        let e = Event { t_s, kind };
        self.acc.event(&e);
        self.rec.event(&e);
    }

    fn set_phase(&mut self, to: Phase, t_s: f64) {
        let from = self.mode.control.phase;
        self.mode.control.phase = to;
        self.emit(EventKind::PhaseChange { from, to }, t_s);
    }

    /// After a discontinuity of the commanded lengths, brings the slack flags in line with the
    /// sign of the stretch; true when a tether takes up tension again.
    fn resync_slack(&mut self, t: f64, y: &State) -> bool {
        let ts = self.model.tethers(&self.mode, t, y);
        let mut tightened = false;
        for i in 0..2 {
            let slack_now = ts.stretch_m[i] <= 0.0;
            if slack_now != self.mode.slack[i] {
                self.toggle_slack(i, t);
                tightened |= !slack_now;
            }
        }
        tightened
    }

    fn toggle_slack(&mut self, i: usize, t: f64) {
        self.mode.slack[i] = !self.mode.slack[i];
        let tether = i as u8 + 1;
        let kind = if self.mode.slack[i] {
            EventKind::SlackOnset { tether }
        } else {
            EventKind::SlackEnd { tether }
        };
        self.emit(kind, t);
    }

    /// Feeds the samples due in (ta, t_hit] and the point t_hit itself.
    fn observe_step<F>(
        &mut self,
        ig: &mut Dop853<STATE_LEN>,
        f: &mut F,
        t_hit: f64,
        y_hit: &State,
        ts: &TetherState,
    ) -> Result<(), SimError>
    where
        F: FnMut(f64, &State, &mut State) -> TetherState,
    {
        if let Some(mut grid) = self.trace.take() {
            while grid.next() <= t_hit {
                let t = grid.next();
                let y = ig.dense(f, t);
                let ts = self.model.tethers(&self.mode, t, &y);
                self.rec
                    .sample(&sample_of(self.model, &self.mode, t, &y, &ts));
                grid.k += 1;
            }
            self.trace = Some(grid);
        }
        while self.accel.next() <= t_hit {
            let t = self.accel.next();
            let y = ig.dense(f, t);
            let ts = self.model.tethers(&self.mode, t, &y);
            let a = ts.accel_lab_g(self.model.mass_kg[1]);
            self.acc.accel_sample((a[0] * a[0] + a[1] * a[1]).sqrt());
            self.accel.k += 1;
        }
        let mut att_once = None;
        let mut att = || *att_once.get_or_insert_with(|| attitude(y_hit));
        self.acc
            .observe(t_hit, ts.tension_n, || att().theta_rad.to_degrees());
        let exceeding = self.settling.exceeded(att, ts.l_m[0]);
        let crossing = if self.acc.is_exceeding() && !exceeding {
            let settle = &self.settling;
            let g = |_: f64, y: &State| settle.excess(attitude(y), tether_vector(y, 0).1);
            Some(locate(ig, f, g, ig.t_prev(), t_hit))
        } else {
            None
        };
        self.acc.settle(t_hit, exceeding, crossing);
        if ts.lc_m.iter().any(|&l| l.is_nan() || l <= 0.0) {
            return Err(SimError::Unphysical(format!(
                "commanded lengths {:?} m are not positive at t = {t_hit:.3} s",
                ts.lc_m
            )));
        }
        Ok(())
    }
}

/// Runs from an explicit initial condition, with a sensor model, asking `watch` now and then
/// whether to go on. `model` must be built from `p`.
pub fn simulate_from(
    p: &Params,
    model: &Model,
    ic: InitialCondition,
    opts: &SimOptions,
    sensor: &mut dyn Sensor,
    rec: &mut dyn Recorder,
    watch: &dyn Watchdog,
) -> Result<RunResult, SimError> {
    opts.validate()?;
    let t0 = ic.t_s;
    let t_end = t0 + opts.duration_s;
    let l_short = {
        let ts = model.tethers(&ic.mode, t0, &ic.y);
        ts.lc_m[0].min(ts.lc_m[1])
    };
    let tol = tolerances(opts.rtol, l_short, model.omega_rad_s);
    let window_start = (t_end - p.accel_window_s).max(t0);
    let theta_from = if ic.mode.control.phase == Phase::StationKeeping
        || ic.mode.control.phase == Phase::Fixed
    {
        t0
    } else {
        f64::INFINITY
    };
    let mut run = Run {
        model,
        mode: ic.mode,
        acc: MetricsAccumulator::new(theta_from),
        settling: Settling {
            theta_rad: p.settle_theta_deg.to_radians(),
            eps_m: p.settle_eps_m,
            l1_eq_m: station_keeping_equilibrium(p).l_m[0],
            length_frac: p.settle_length_frac,
        },
        rec,
        trace: None,
        accel: Grid {
            t0: window_start,
            dt: ACCEL_SAMPLE_DT_S,
            k: 0,
        },
    };
    run.trace = run.rec.sample_interval_s().map(|dt| Grid { t0, dt, k: 0 });
    // Sensor errors due at the start apply before anything moves; a tether that starts slack
    // (stretch not positive under the first command) is reported as a slack onset at t0.
    while sensor.next_update_s() <= t0 {
        run.mode.control.measurement = sensor.update();
    }
    run.mode.slack = [false; 2];
    run.resync_slack(t0, &ic.y);

    // The start is a point of its own: sample and observe t0.
    let ts0 = model.tethers(&run.mode, t0, &ic.y);
    let mut cap_lc_m = ts0.lc_m;
    let mut ig = Dop853::new(
        &mut rhs_for(model, run.mode),
        t0,
        ic.y,
        tol,
        stable_max_step_s(model, opts, cap_lc_m),
    );
    if let Some(grid) = run.trace.as_mut() {
        run.rec
            .sample(&sample_of(model, &run.mode, t0, &ic.y, &ts0));
        grid.k = 1;
    }
    run.acc
        .observe(t0, ts0.tension_n, || attitude(&ic.y).theta_rad.to_degrees());
    let exceeding0 = run.settling.exceeded(|| attitude(&ic.y), ts0.l_m[0]);
    run.acc.settle(t0, exceeding0, None);

    let mut unwatched_steps = 0;
    let mut dips = DipWatch::new();
    while ig.t() < t_end {
        let evals = ig.stats().rhs_evals;
        if evals > opts.max_rhs_evals {
            return Err(SimError::Budget {
                budget: opts.max_rhs_evals,
                t_s: ig.t(),
            });
        }
        unwatched_steps += 1;
        if unwatched_steps == WATCH_EVERY_STEPS {
            unwatched_steps = 0;
            if let Some(reason) = watch.check() {
                return Err(SimError::Stopped {
                    reason,
                    t_s: ig.t(),
                });
            }
        }
        let law = &model.law;
        let phase_time = match run.mode.control.phase {
            Phase::Acceleration => law.decel_start_s,
            Phase::Transition => law.transition_end_s(&run.mode.control),
            _ => f64::INFINITY,
        };
        let t_stop = t_end.min(phase_time).min(sensor.next_update_s());
        let mode = run.mode;
        let mut f = rhs_for(model, mode);
        // The tether state at the step's end comes with it (the last stage, first same as last).
        let ts_b = ig
            .step(&mut f, t_stop)
            .map_err(|e| failed_at(e, model, &mode, ig.t(), ig.y()))?;
        let (ta, tb) = (ig.t_prev(), ig.t());
        let yb = *ig.y();
        if yb.iter().any(|v| !v.is_finite()) {
            let e = IntegratorError::NotFinite { t_s: tb };
            return Err(failed_at(e, model, &mode, ta, ig.y_prev()));
        }

        // State events: the earliest sign change inside the step.
        let mut first: Option<(f64, Crossing)> = None;
        let abs_b = ts_b.stretch_m.map(f64::abs);
        let abs_a = dips.start_m.unwrap_or_else(|| {
            model
                .tethers(&mode, ta, ig.y_prev())
                .stretch_m
                .map(f64::abs)
        });
        let suspect = dips.suspect(abs_a, abs_b);
        let stretch =
            |i: usize| move |t: f64, y: &State| event_stretch(&model.tethers(&mode, t, y), i);
        for (i, suspect) in suspect.into_iter().enumerate() {
            let g = event_stretch(&ts_b, i);
            let crossed = if mode.slack[i] { g > 0.0 } else { g < 0.0 };
            let bracket_end = if crossed {
                Some(tb)
            } else if suspect {
                interior_crossing(&mut ig, &mut f, (model, &mode), &ts_b, i)
            } else {
                None
            };
            if let Some(end) = bracket_end {
                let t = locate(&mut ig, &mut f, stretch(i), ta, end);
                if first.is_none_or(|(t0, _)| t < t0) {
                    first = Some((t, Crossing::Slack(i)));
                }
            }
        }
        if mode.control.phase == Phase::Deceleration
            && law.trigger(tb, theta1_rate_rad_s(&yb)) <= 0.0
        {
            let g = |t: f64, y: &State| law.trigger(t, theta1_rate_rad_s(y));
            let t = locate(&mut ig, &mut f, g, ta, tb);
            if first.is_none_or(|(t0, _)| t < t0) {
                first = Some((t, Crossing::Trigger));
            }
        }

        let (t_hit, y_hit, ts_hit) = match first {
            Some((t, crossing)) => {
                let y = ig.dense(&mut f, t);
                let mut ts = model.tethers(&mode, t, &y);
                if let Crossing::Slack(i) = crossing {
                    // The root is the instant the tension is zero; its last bits are not a
                    // push.
                    ts.tension_n[i] = 0.0;
                    ts.force_per_m[i] = 0.0;
                }
                (t, y, ts)
            }
            None => (tb, yb, ts_b),
        };
        run.observe_step(&mut ig, &mut f, t_hit, &y_hit, &ts_hit)?;

        let mut tightened = false;
        let discontinuity = match first {
            Some((t, Crossing::Slack(i))) => {
                run.toggle_slack(i, t);
                tightened = !run.mode.slack[i];
                true
            }
            Some((t, Crossing::Trigger)) => {
                law.latch_transition(&mut run.mode.control, t, &y_hit, ts_hit.l_m);
                run.set_phase(Phase::Transition, t);
                run.acc.transition_start_s = Some(t);
                true
            }
            None if tb == t_stop && tb < t_end => {
                if tb == phase_time {
                    match run.mode.control.phase {
                        Phase::Acceleration => {
                            run.set_phase(Phase::Deceleration, tb);
                            run.acc.decel_start_s = Some(tb);
                        }
                        Phase::Transition => {
                            run.set_phase(Phase::StationKeeping, tb);
                            run.acc.transition_end_s = Some(tb);
                            run.acc.count_theta_from(tb);
                        }
                        _ => {}
                    }
                }
                if tb == sensor.next_update_s() {
                    run.mode.control.measurement = sensor.update();
                }
                tightened = run.resync_slack(tb, &yb);
                true
            }
            None => false,
        };
        for i in 0..2 {
            if run.mode.slack[i] != mode.slack[i] {
                dips.restart_tether(i);
            }
        }
        if discontinuity {
            dips.start_m = None;
        }
        // The cap for the steps to come, from the commanded lengths as the (new) mode has
        // them: after a discontinuity, or once a length has moved by 1 % since the cap was set
        // (the bound goes as lc^-1/2, so a cap is at most 0.5 % stale).
        let moved = (0..2).any(|i| (ts_hit.lc_m[i] - cap_lc_m[i]).abs() > 0.01 * cap_lc_m[i]);
        if discontinuity || moved {
            cap_lc_m = if discontinuity {
                model.tethers(&run.mode, t_hit, &y_hit).lc_m
            } else {
                ts_hit.lc_m
            };
            ig.set_max_step(stable_max_step_s(model, opts, cap_lc_m));
        }
        if tightened {
            ig.restart_stiffer(&mut rhs_for(model, run.mode), t_hit, y_hit);
        } else if discontinuity {
            ig.restart(&mut rhs_for(model, run.mode), t_hit, y_hit);
        }
    }

    let y = *ig.y();
    let att = attitude(&y);
    let metrics = run
        .acc
        .finish(ig.t(), att.theta_rad.to_degrees(), att.eps_m, ig.stats());
    Ok(RunResult {
        metrics,
        final_t_s: ig.t(),
        final_state: y,
        final_mode: run.mode,
    })
}
