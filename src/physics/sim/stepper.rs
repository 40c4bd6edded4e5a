//! The run loop: one step to the next stop, the first event inside it located, observed and
//! applied, the integration restarted at it. No step straddles a kink.

use super::events::{first_crossing, Crossing, DipWatch};
use super::hooks::{Sensor, Watchdog, WATCH_EVERY_STEPS};
use super::observe::Observer;
use super::options::{
    failed_at, tolerances, RunResult, SimError, SimOptions, Simulation, ToleranceScale,
};
use crate::physics::constants::STATE_LEN;
use crate::physics::control::Phase;
use crate::physics::dynamics::{Mode, Model, TetherState};
use crate::physics::gcontrol::{GControl, Look};
use crate::physics::geometry::{along_across, attitude, State};
use crate::physics::integrator::IntegratorError;
use crate::physics::recorder::Reading;
use crate::physics::scenario::InitialCondition;
use crate::physics::step_control::Tracked;
use crate::physics::stepping::Integrator;

/// The largest step: the user's, or less where the fastest mode of the tethers (for the
/// commanded lengths `lc_m`) needs it to stay inside the integrator's stability region
/// (`h_lambda`, the method's [`crate::physics::stepping::Method::stable_h_lambda`]). Left to
/// itself, the step-size controller probed past the region's boundary in station-keeping: a
/// third of the steps were rejected, and the accepted ones near it carried dense-output errors
/// of up to 5e-9 g in a_lab at rtol 1e-9 (2.5e-10 g at rtol 1e-12). Capped, rtol 1e-9 gives the converged figure with 15 % fewer evaluations.
fn stable_max_step_s(model: &Model, opts: &SimOptions, lc_m: [f64; 2], h_lambda: f64) -> f64 {
    let rate = model.fastest_rate_rad_s(lc_m);
    if rate.is_finite() && rate > 0.0 {
        opts.max_step_s.min(h_lambda / rate)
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

/// A run in progress: the integrator, its mode and observers, and the budgets it runs under.
pub(super) struct Stepper<'a> {
    model: &'a Model,
    opts: SimOptions,
    t_end_s: f64,
    obs: Observer<'a>,
    ig: Integrator<STATE_LEN>,
    dips: DipWatch,
    /// The commanded lengths the step cap was last set for.
    cap_lc_m: [f64; 2],
    /// The shortest commanded length at the start, which scales the tolerances of positions
    /// and damper lengths.
    l_start_m: f64,
    sensor: &'a mut dyn Sensor,
    watch: &'a dyn Watchdog,
    unwatched_steps: u32,
    /// The crawler's g-control, when the run has one.
    gc: Option<GControl>,
}

/// A point of the run: time, state and the tether state there.
type Point<'p> = (f64, &'p State, &'p TetherState);

impl<'a> Stepper<'a> {
    /// Starts `sim` from `ic` with `model`, which is built from `sim.params`, and the
    /// g-control `gc`, which starts with station-keeping.
    pub(super) fn start<'s: 'a>(
        model: &'a Model,
        ic: InitialCondition,
        sim: Simulation<'s>,
        mut gc: Option<GControl>,
    ) -> Self {
        let opts = sim.options;
        let t0 = ic.t_s;
        let t_end_s = t0 + opts.duration_s;
        let l_short = {
            let ts = model.tethers(&ic.mode, t0, &ic.y);
            ts.lc_m[0].min(ts.lc_m[1])
        };
        let tol = tolerances(opts.rtol, [l_short; 2], model.omega_rad_s);
        let span = (t0, t_end_s, sim.slack_grace_s);
        let mut obs = Observer::new(model, sim.params, ic.mode, span, sim.recorder);
        // Sensor errors due at the start apply before anything moves; a tether that starts
        // slack (stretch not positive under the first command) is reported as a slack onset
        // at t0.
        while sim.sensor.next_update_s() <= t0 {
            obs.mode.control.measurement = sim.sensor.update();
        }
        obs.mode.slack = [false; 2];
        obs.resync_slack(t0, &ic.y);
        let ts0 = model.tethers(&obs.mode, t0, &ic.y);
        let cap_lc_m = ts0.lc_m;
        let method = opts.method.resolve(sim.sensor.next_update_s() - t0);
        let h_max = stable_max_step_s(model, &opts, cap_lc_m, method.stable_h_lambda());
        let f = &mut rhs_for(model, obs.mode);
        let ig = Integrator::new(method, f, (t0, ic.y), tol, h_max);
        obs.observe_start(t0, &ic.y, &ts0);
        if let Some(g) = gc.as_mut() {
            if matches!(obs.mode.control.phase, Phase::StationKeeping | Phase::Fixed) {
                g.start(t0);
            }
        }
        Stepper {
            model,
            opts,
            t_end_s,
            obs,
            ig,
            dips: DipWatch::new(),
            cap_lc_m,
            l_start_m: l_short,
            sensor: sim.sensor,
            watch: sim.watchdog,
            unwatched_steps: 0,
            gc,
        }
    }

    /// Whether the run has yet to reach its end.
    pub(super) fn unfinished(&self) -> bool {
        self.ig.t() < self.t_end_s
    }

    /// Takes one step to the next stop, then observes and applies the first event inside it.
    pub(super) fn step(&mut self) -> Result<(), SimError> {
        self.check_budgets()?;
        let phase_end_s = self.phase_end_s();
        let station_s = self.model.next_station_event_s(&self.obs.mode, self.ig.t());
        let t_stop = self
            .t_end_s
            .min(phase_end_s)
            .min(self.sensor.next_update_s())
            .min(station_s)
            .min(self.crawl_stop_s());
        let (model, mode) = (self.model, self.obs.mode);
        let mut f = rhs_for(model, mode);
        // The tether state at the step's end comes with it (the last stage, first same as last).
        let ts_b = self
            .ig
            .step(&mut f, t_stop)
            .map_err(|e| failed_at(e, model, &mode, self.ig.t(), self.ig.y()))?;
        let (ta, tb) = (self.ig.t_prev(), self.ig.t());
        let yb = *self.ig.y();
        if yb.iter().any(|v| !v.is_finite()) {
            let e = IntegratorError::NotFinite { t_s: tb };
            return Err(failed_at(e, model, &mode, ta, self.ig.y_prev()));
        }
        let first = first_crossing(&mut self.ig, &mut f, (model, &mode), &ts_b, &mut self.dips);
        let (t_hit, mut y_hit, ts_hit) = match first {
            Some((t, crossing)) => {
                let y = self.ig.dense(&mut f, t);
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
        self.obs
            .observe_step(&mut self.ig, &mut f, t_hit, &y_hit, &ts_hit)?;
        self.feed_accelerometer(&mut f, t_hit);
        if first.is_none() && t_hit == station_s && t_hit < self.t_end_s {
            // A stop the restart below carries out: the burn on or off, the impulse's jump.
            self.model
                .apply_station_events(&mut self.obs.mode, t_hit, &mut y_hit);
        }
        let hit = (t_hit, &y_hit, &ts_hit);
        let change = self.apply_discontinuity(first, hit, t_stop, phase_end_s);
        self.prepare_next(&mode, change, hit);
        Ok(())
    }

    /// The budget checks before a step: the right-hand-side evaluations, and every
    /// [`WATCH_EVERY_STEPS`] steps the watchdog.
    fn check_budgets(&mut self) -> Result<(), SimError> {
        let evals = self.ig.stats().rhs_evals;
        if evals > self.opts.max_rhs_evals {
            return Err(SimError::Budget {
                budget: self.opts.max_rhs_evals,
                t_s: self.ig.t(),
            });
        }
        self.unwatched_steps += 1;
        if self.unwatched_steps == WATCH_EVERY_STEPS {
            self.unwatched_steps = 0;
            if let Some(reason) = self.watch.check() {
                return Err(SimError::Stopped {
                    reason,
                    t_s: self.ig.t(),
                });
            }
        }
        Ok(())
    }

    /// When the current phase ends by the clock (infinite if it ends on an event or never).
    fn phase_end_s(&self) -> f64 {
        let law = &self.model.law;
        match self.obs.mode.control.phase {
            Phase::Acceleration => law.decel_start_s,
            Phase::Transition => law.transition_end_s(&self.obs.mode.control),
            _ => f64::INFINITY,
        }
    }

    /// Applies the discontinuity the step ended on at `hit`: the crossing `first`, or the stop
    /// `t_stop` before the end. Returns `Some(tightened)` after a discontinuity, true when a
    /// tether takes up tension again; `None` when the step ended on nothing.
    fn apply_discontinuity(
        &mut self,
        first: Option<(f64, Crossing)>,
        (t_hit, y_hit, ts_hit): Point<'_>,
        t_stop: f64,
        phase_end_s: f64,
    ) -> Option<bool> {
        let obs = &mut self.obs;
        match first {
            Some((t, Crossing::Slack(i))) => {
                obs.toggle_slack(i, t);
                if obs.mode.slack[i] && obs.mode.control.crawl.is_moving(t) {
                    if let Some(g) = self.gc.as_mut() {
                        g.slack_while_crawling();
                    }
                }
                Some(!obs.mode.slack[i])
            }
            Some((t, Crossing::Trigger)) => {
                let law = &self.model.law;
                law.latch_transition(&mut obs.mode.control, t, y_hit, ts_hit.l_m);
                obs.set_phase(Phase::Transition, t);
                obs.acc.transition_start_s = Some(t);
                Some(false)
            }
            None if t_hit == t_stop && t_hit < self.t_end_s => {
                Some(self.apply_stop(t_hit, y_hit, phase_end_s))
            }
            None => None,
        }
    }

    /// A stop at `t_s` with state `y`: the clock end of a phase, a sensor update, a Station
    /// event (applied by [`Self::step`]), or several.
    /// Returns whether a tether takes up tension again under the new command.
    fn apply_stop(&mut self, t_s: f64, y: &State, phase_end_s: f64) -> bool {
        let obs = &mut self.obs;
        if t_s == phase_end_s {
            match obs.mode.control.phase {
                Phase::Acceleration => {
                    obs.set_phase(Phase::Deceleration, t_s);
                    obs.acc.decel_start_s = Some(t_s);
                }
                Phase::Transition => {
                    obs.set_phase(Phase::StationKeeping, t_s);
                    obs.acc.transition_end_s = Some(t_s);
                    obs.acc.count_theta_from(t_s);
                    if let Some(g) = self.gc.as_mut() {
                        g.start(t_s);
                    }
                }
                _ => {}
            }
        }
        if t_s == self.sensor.next_update_s() {
            obs.mode.control.measurement = self.sensor.update();
        }
        if let Some(g) = self.gc.as_mut() {
            let control = &mut obs.mode.control;
            if let Some(m) = g.decide(t_s, &control.crawl) {
                control.crawl = m;
            }
            control.g_target_g = g.target_g();
        }
        obs.resync_slack(t_s, y)
    }

    /// The next stop the crawler needs after now: a kink of its move, a decision of the
    /// g-control.
    fn crawl_stop_s(&self) -> f64 {
        let t = self.ig.t();
        let kink_s = self.obs.mode.control.crawl.next_kink_s(t);
        let decision_s = self
            .gc
            .as_ref()
            .map_or(f64::INFINITY, GControl::next_decision_s);
        kink_s.min(if decision_s > t {
            decision_s
        } else {
            f64::INFINITY
        })
    }

    /// Reads the accelerometer at its samples due by `t_hit`, from the dense output of the
    /// step just taken, and passes each reading to the recorder.
    fn feed_accelerometer<F>(&mut self, f: &mut F, t_hit: f64)
    where
        F: FnMut(f64, &State, &mut State) -> TetherState,
    {
        let Some(gc) = self.gc.as_mut() else {
            return;
        };
        while gc.next_sample_s() <= t_hit {
            let t = gc.next_sample_s();
            let y = self.ig.dense(f, t);
            let mode = &self.obs.mode;
            let ts = self.model.tethers(mode, t, &y);
            let a = self.model.lab_specific_force_g(t, &y, &ts);
            let look = Look {
                truth_g: along_across(a, &y),
                theta_deg: attitude(&y).theta_rad.to_degrees(),
                tension_n: ts.tension_n,
            };
            let [along_g, across_g] = gc.take_sample(&look, mode.control.crawl.is_moving(t));
            let target_g = gc.target_g();
            self.obs.record_reading(&Reading {
                t_s: t,
                along_g,
                across_g,
                target_g,
            });
        }
    }

    /// Readies the steps to come after a step that began in mode `before` and ended at `hit`:
    /// the dip watch, the step cap, and the restart after a discontinuity (`change`, as
    /// [`Self::apply_discontinuity`] returns it).
    fn prepare_next(&mut self, before: &Mode, change: Option<bool>, hit: Point<'_>) {
        let (t_hit, y_hit, ts_hit) = hit;
        for i in 0..2 {
            if self.obs.mode.slack[i] != before.slack[i] {
                self.dips.restart_tether(i);
            }
        }
        let discontinuity = change.is_some();
        if discontinuity {
            self.dips.start_m = None;
            self.obs.forget_probe();
        }
        // The cap for the steps to come, from the commanded lengths as the (new) mode has
        // them: after a discontinuity, or once a length has moved by 1 % since the cap was set.
        // The bound goes as lc^-1/2, so a cap is at most 0.5 % stale. The velocities'
        // tolerances follow the same lengths (at most 1 % stale) unless they keep the start's.
        let cap = self.cap_lc_m;
        let moved = (0..2).any(|i| (ts_hit.lc_m[i] - cap[i]).abs() > 0.01 * cap[i]);
        if discontinuity || moved {
            self.cap_lc_m = if discontinuity {
                self.model.tethers(&self.obs.mode, t_hit, y_hit).lc_m
            } else {
                ts_hit.lc_m
            };
            let h_lambda = self.ig.method().stable_h_lambda();
            let h_max = stable_max_step_s(self.model, &self.opts, self.cap_lc_m, h_lambda);
            self.ig.set_max_step(h_max);
            if self.opts.tolerance_scale == ToleranceScale::Current {
                let l_now_m = self.cap_lc_m[0].min(self.cap_lc_m[1]);
                let lengths = [self.l_start_m, l_now_m];
                let tol = tolerances(self.opts.rtol, lengths, self.model.omega_rad_s);
                self.ig.set_tolerances(tol);
            }
        }
        let f = &mut rhs_for(self.model, self.obs.mode);
        match change {
            Some(true) => self.ig.restart_stiffer(f, t_hit, *y_hit),
            Some(false) => self.ig.restart(f, t_hit, *y_hit),
            None => {}
        }
    }

    /// The outcome of a run that has reached its end.
    pub(super) fn finish(self) -> RunResult {
        let (t, y) = (self.ig.t(), *self.ig.y());
        let final_mode = self.obs.mode;
        let mut metrics = self.obs.finish(t, &y, self.ig.stats());
        metrics.crawl = self.gc.map(GControl::finish);
        RunResult {
            metrics,
            final_t_s: t,
            final_state: y,
            final_mode,
        }
    }
}
