//! The run's mode and what watches it: the metrics, the settling criterion, the trace and the
//! micro-g grid. Every mode change passes through here, so that each is reported as an event.

use super::events::locate;
use super::extremes::{search_step, Probe};
use super::options::SimError;
use crate::physics::constants::{damper, pos_x, STATE_LEN};
use crate::physics::control::Phase;
use crate::physics::dynamics::{Mode, Model, TetherState};
use crate::physics::geometry::{
    along_across, attitude, tether_rate_m_s, tether_vector, Attitude, State,
};
use crate::physics::integrator::Stats;
use crate::physics::metrics::{Metrics, MetricsAccumulator};
use crate::physics::microg::Spectrum;
use crate::physics::params::Params;
use crate::physics::recorder::{Event, EventKind, Reading, Recorder, Sample};
use crate::physics::scenario::station_keeping_equilibrium;
use crate::physics::step_control::Tracked;
use crate::physics::stepping::Integrator;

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

fn sample_of(model: &Model, mode: &Mode, t: f64, y: &State, ts: &TetherState) -> Sample {
    let att = attitude(y);
    let a = model.lab_specific_force_g(t, y, ts);
    let (crawl_m, crawl_speed_m_s) = mode.control.crawl.at(t);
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
        accel_along_across_g: along_across(a, y),
        crawl_m,
        crawl_speed_m_s,
        g_target_g: mode.control.g_target_g,
    }
}

/// Observes a point of the dense output, (t, y) with tether state `ts`: a taut tether past
/// the root of its slack onset pulls nothing.
fn see(acc: &mut MetricsAccumulator, t: f64, ts: &TetherState, y: &State) {
    let tension_n = ts.tension_n.map(|v| v.max(0.0));
    acc.observe(t, tension_n, ts.stretch_m, || {
        attitude(y).theta_rad.to_degrees()
    });
}

/// The mode of a run and its observers.
pub(super) struct Observer<'a> {
    model: &'a Model,
    pub(super) mode: Mode,
    pub(super) acc: MetricsAccumulator,
    settling: Settling,
    rec: &'a mut dyn Recorder,
    trace: Option<Grid>,
    accel: Grid,
    /// a_lab (x, z) at the points of `accel`, for the window's spectrum.
    accel_window_g: Vec<[f64; 2]>,
    /// The end of the last step as the extremes search saw it, while no discontinuity has
    /// changed the quantities there.
    start_probe: Option<Probe>,
    /// When the least stretch starts counting (the campaign's `slack_grace_s`).
    grace_s: f64,
}

impl<'a> Observer<'a> {
    /// The observers of a run from `t0_s` to `t_end_s` in mode `mode`, not yet started; the
    /// least stretch counts from `grace_s` on.
    pub(super) fn new(
        model: &'a Model,
        p: &Params,
        mode: Mode,
        (t0_s, t_end_s, grace_s): (f64, f64, f64),
        rec: &'a mut dyn Recorder,
    ) -> Self {
        let phase = mode.control.phase;
        let theta_from = if phase == Phase::StationKeeping || phase == Phase::Fixed {
            t0_s
        } else {
            f64::INFINITY
        };
        let trace = rec
            .sample_interval_s()
            .map(|dt| Grid { t0: t0_s, dt, k: 0 });
        Observer {
            model,
            mode,
            acc: MetricsAccumulator::new(theta_from, grace_s),
            settling: Settling {
                theta_rad: p.settle_theta_deg.to_radians(),
                eps_m: p.settle_eps_m,
                l1_eq_m: station_keeping_equilibrium(p).l_m[0],
                length_frac: p.settle_length_frac,
            },
            rec,
            trace,
            accel: Grid {
                t0: (t_end_s - p.accel_window_s).max(t0_s),
                dt: p.accel_sample_dt_s,
                k: 0,
            },
            accel_window_g: Vec::new(),
            start_probe: None,
            grace_s,
        }
    }

    /// The start is a point of its own: samples and observes (t0, y0), whose tether state is
    /// `ts0`.
    pub(super) fn observe_start(&mut self, t0: f64, y0: &State, ts0: &TetherState) {
        if let Some(grid) = self.trace.as_mut() {
            self.rec
                .sample(&sample_of(self.model, &self.mode, t0, y0, ts0));
            grid.k = 1;
        }
        self.acc.observe(t0, ts0.tension_n, ts0.stretch_m, || {
            attitude(y0).theta_rad.to_degrees()
        });
        let exceeding0 = self.settling.exceeded(|| attitude(y0), ts0.l_m[0]);
        self.acc.settle(t0, exceeding0, None);
    }

    /// The metrics of a run that ended at (t, y); the recorder gets the window's spectrum.
    pub(super) fn finish(mut self, t: f64, y: &State, stats: Stats) -> Metrics {
        let spectrum = Spectrum::of(self.accel.t0, self.accel.dt, self.accel_window_g);
        self.rec.microg(t, &spectrum);
        self.acc.residual(&spectrum);
        let att = attitude(y);
        self.acc
            .finish(t, att.theta_rad.to_degrees(), att.eps_m, stats)
    }

    fn emit(&mut self, kind: EventKind, t_s: f64) {
        let e = Event { t_s, kind };
        self.acc.event(&e);
        self.rec.event(&e);
    }

    /// Passes an accelerometer sample to the recorder.
    pub(super) fn record_reading(&mut self, reading: &Reading) {
        self.rec.accelerometer(reading);
    }

    pub(super) fn set_phase(&mut self, to: Phase, t_s: f64) {
        let from = self.mode.control.phase;
        self.mode.control.phase = to;
        self.emit(EventKind::PhaseChange { from, to }, t_s);
    }

    /// After a discontinuity of the commanded lengths, brings the slack flags in line with the
    /// sign of the stretch; true when a tether takes up tension again.
    pub(super) fn resync_slack(&mut self, t: f64, y: &State) -> bool {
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

    pub(super) fn toggle_slack(&mut self, i: usize, t: f64) {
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
    pub(super) fn observe_step<F>(
        &mut self,
        ig: &mut Integrator<STATE_LEN>,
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
            let a = self.model.lab_specific_force_g(t, &y, &ts);
            self.accel_window_g.push(a);
            self.accel.k += 1;
        }
        self.observe_inside(ig, f, (t_hit, y_hit, ts));
        self.acc
            .set_crawling(self.mode.control.crawl.is_moving(t_hit));
        let mut att_once = None;
        let mut att = || *att_once.get_or_insert_with(|| attitude(y_hit));
        self.acc.observe(t_hit, ts.tension_n, ts.stretch_m, || {
            att().theta_rad.to_degrees()
        });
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
            return Err(SimError::Unphysical {
                quantity: "commanded lengths",
                values_m: ts.lc_m.to_vec(),
                t_s: t_hit,
            });
        }
        Ok(())
    }

    /// The discontinuity the last step ended on changed the quantities at its end: the next
    /// step's start is probed anew.
    pub(super) fn forget_probe(&mut self) {
        self.start_probe = None;
    }

    /// Observes the extremes inside the last step of `ig`, from its start to the point it
    /// ends on (`hit`), located on its dense output (see [`super::extremes`]); also the
    /// start of a step that follows a discontinuity, and the grace time inside a step.
    fn observe_inside<F>(
        &mut self,
        ig: &mut Integrator<STATE_LEN>,
        f: &mut F,
        (t_hit, y_hit, ts_hit): (f64, &State, &TetherState),
    ) where
        F: FnMut(f64, &State, &mut State) -> TetherState,
    {
        let (model, mode) = (self.model, self.mode);
        let with_theta = self.acc.bars(t_hit).high[4].is_some();
        let at = (model, &mode, with_theta);
        let (ta, tb) = (ig.t_prev(), ig.t());
        let h = tb - ta;
        let ya = *ig.y_prev();
        let (dya, dyb) = (*ig.slopes().0, *ig.slopes().1);
        self.acc
            .set_crawling(mode.control.crawl.is_moving(0.5 * (ta + t_hit)));
        let start = self.start_probe.take().unwrap_or_else(|| {
            let ts_a = model.tethers(&mode, ta, &ya);
            see(&mut self.acc, ta, &ts_a, &ya);
            Probe::along(at, (ta, &ya, &ts_a), &dya, h)
        });
        let end = if t_hit == tb {
            Probe::along(at, (tb, y_hit, ts_hit), &dyb, h)
        } else {
            let t2 = t_hit - 1e-3 * (t_hit - ta);
            let y2 = ig.dense(f, t2);
            Probe::beside(at, (t_hit, y_hit, ts_hit), (t2, &y2))
        };
        if ta < self.grace_s && self.grace_s <= t_hit {
            let y = ig.dense(f, self.grace_s);
            let ts = model.tethers(&mode, self.grace_s, &y);
            see(&mut self.acc, self.grace_s, &ts, &y);
        }
        let bars = self.acc.bars(t_hit);
        let acc = &mut self.acc;
        let mut seen = |t: f64, ts: &TetherState, y: &State| see(acc, t, ts, y);
        search_step(ig, f, at, (&start, &end), &bars, &mut seen);
        self.start_probe = (t_hit == tb).then_some(end);
    }
}
