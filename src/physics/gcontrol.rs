//! The crawler's g-control: the trim that nulls the lab's steady acceleration and the
//! variable-g profile (MODEL.md, "The crawler").
//!
//! A target is an along-tether specific force at the lab, positive toward the Station (the
//! lab above the orbit centre reads +3 Omega^2 d). When the target changes the crawler goes
//! open-loop to the position the model predicts, d s = d a / G with G = 3 Omega^2 (1 - m2/M)
//! (Eq. 2; moving the lab by d s moves it by (1 - m2/M) d s from the C.M.). Then it closes on
//! the accelerometer: a settling time after each stop it averages the readings over a window
//! and, when the error is outside the dead band, moves by -error/G, at most a number of
//! times per target. The reels' station-keeping law keeps acting throughout.

use super::accelerometer::Accelerometer;
use super::constants::G0_M_S2;
use super::crawler::{CrawlLimits, Move};
use super::params::{Excursion, Params};

/// An average over the samples in (start, end]: the trim's window, an excursion's hold.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Window {
    start_s: f64,
    end_s: f64,
    sum_g: f64,
    n: u32,
}

impl Window {
    fn new(start_s: f64, end_s: f64) -> Self {
        Window {
            start_s,
            end_s,
            sum_g: 0.0,
            n: 0,
        }
    }

    /// Adds the value of the sample at `t_s` if it lies in the window.
    fn add(&mut self, t_s: f64, value_g: f64) {
        if t_s > self.start_s && t_s <= self.end_s {
            self.sum_g += value_g;
            self.n += 1;
        }
    }

    /// The mean; NaN without samples.
    fn mean_g(&self) -> f64 {
        if self.n > 0 {
            self.sum_g / self.n as f64
        } else {
            f64::NAN
        }
    }
}

/// A change of target: when, from what level to what.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Step {
    t_s: f64,
    from_g: f64,
    to_g: f64,
    reach_1pct_s: Option<f64>,
    reach_5pct_s: Option<f64>,
    overshoot_frac: f64,
}

/// What the g-control reports of a run (MODEL.md, "The crawler": metrics).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CrawlReport {
    pub travel_m: f64,
    /// Peak |theta| and least tension at the samples while the crawler moves; `None` when it
    /// never moved.
    pub theta_max_deg: Option<f64>,
    pub tension_min_n: Option<f64>,
    pub slack_events: u32,
    /// Over the changes of target: the slowest to come within 1 % and 5 % of the step, the
    /// largest overshoot past the target as a fraction of the step, how many never came
    /// within 1 %.
    pub reach_1pct_s: Option<f64>,
    pub reach_5pct_s: Option<f64>,
    pub overshoot_frac: Option<f64>,
    pub targets_missed: u32,
    /// Over the excursions: the largest |mean true level over the hold - target|.
    pub level_error_g: Option<f64>,
    pub trim_moves: u32,
    /// |averaged reading - target| at the last check; whether it was inside the dead band.
    pub trim_residual_g: Option<f64>,
    pub trim_converged: bool,
    /// The dead band the trim's checks are judged against (`trim_dead_band_g`).
    pub trim_dead_band_g: f64,
}

/// What one accelerometer sample saw: the true specific force (along, across) and, for the
/// report, the attitude and tensions at that instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Look {
    pub truth_g: [f64; 2],
    pub theta_deg: f64,
    pub tension_n: [f64; 2],
}

/// The g-control of a run: targets, windows, moves and what it reports.
#[derive(Debug)]
pub struct GControl {
    limits: CrawlLimits,
    /// G of the module doc, in g per metre.
    gain_g_per_m: f64,
    settle_s: f64,
    window_s: f64,
    dead_band_g: f64,
    max_moves: u32,
    excursions: Vec<Excursion>,
    pub accelerometer: Accelerometer,
    /// Not yet started: the deployment starts it at the end of its transition.
    started: bool,
    next_excursion: usize,
    target_g: f64,
    /// A target to head for once the crawler stops.
    pending_g: Option<f64>,
    /// The hold of the excursion in progress.
    hold: Option<Window>,
    window: Option<Window>,
    moves_this_target: u32,
    next_sample: u64,
    steps: Vec<Step>,
    report: CrawlReport,
}

impl GControl {
    /// The g-control `p` asks for (`trim = 1`), reading an accelerometer seeded by the case.
    pub fn of(p: &Params, seed: u64, case_id: u64) -> Option<Self> {
        if !p.crawler.trim {
            return None;
        }
        let w = p.omega_rad_s();
        let gain = 3.0 * w * w * (1.0 - p.m2_kg / p.total_mass_kg()) / G0_M_S2;
        Some(GControl {
            limits: CrawlLimits::of(p),
            gain_g_per_m: gain,
            settle_s: p.crawler.trim_settle_s,
            window_s: p.crawler.trim_window_s,
            dead_band_g: p.crawler.trim_dead_band_g,
            max_moves: p.crawler.trim_max_moves as u32,
            excursions: p.crawler.excursions(),
            accelerometer: Accelerometer::of(p, seed, case_id),
            started: false,
            next_excursion: 0,
            target_g: 0.0,
            pending_g: None,
            hold: None,
            window: None,
            moves_this_target: 0,
            next_sample: 0,
            steps: Vec::new(),
            report: CrawlReport {
                trim_dead_band_g: p.crawler.trim_dead_band_g,
                ..CrawlReport::default()
            },
        })
    }

    /// Starts the control at `t_s` with the crawler parked: the first window opens after the
    /// settling time.
    pub fn start(&mut self, t_s: f64) {
        self.started = true;
        self.next_sample = self.accelerometer.first_sample_from(t_s);
        self.open_window(t_s);
    }

    /// The current target.
    pub fn target_g(&self) -> f64 {
        self.target_g
    }

    /// The next time the control decides something: the end of its window, the start of an
    /// excursion, the end of a hold. The crawler's own kinks are the move's.
    pub fn next_decision_s(&self) -> f64 {
        if !self.started {
            return f64::INFINITY;
        }
        let window_s = self.window.map_or(f64::INFINITY, |w| w.end_s);
        let start_s = self
            .excursions
            .get(self.next_excursion)
            .map_or(f64::INFINITY, |e| e.start_s);
        let hold_s = self.hold.map_or(f64::INFINITY, |h| h.end_s);
        window_s.min(start_s).min(hold_s)
    }

    /// The time of the next accelerometer sample (infinite before the start).
    pub fn next_sample_s(&self) -> f64 {
        if self.started {
            self.accelerometer.sample_time_s(self.next_sample)
        } else {
            f64::INFINITY
        }
    }

    /// Takes the sample due at [`Self::next_sample_s`], whose truth is `look`, the crawler
    /// being `moving`; returns what the accelerometer read (along, across).
    pub fn take_sample(&mut self, look: &Look, moving: bool) -> [f64; 2] {
        let t_s = self.next_sample_s();
        let reading = self.accelerometer.read(self.next_sample, look.truth_g);
        self.next_sample += 1;
        if let Some(w) = self.window.as_mut() {
            w.add(t_s, reading[0]);
        }
        self.watch(t_s, look, moving);
        reading
    }

    /// The report's share of a sample: the step response, the hold's level, and the attitude
    /// and tensions while crawling.
    fn watch(&mut self, t_s: f64, look: &Look, moving: bool) {
        let a = look.truth_g[0];
        if let Some(step) = self.steps.last_mut() {
            let size = (step.to_g - step.from_g).abs();
            let off = (a - step.to_g).abs();
            if off <= 0.01 * size && step.reach_1pct_s.is_none() {
                step.reach_1pct_s = Some(t_s - step.t_s);
            }
            if off <= 0.05 * size && step.reach_5pct_s.is_none() {
                step.reach_5pct_s = Some(t_s - step.t_s);
            }
            let beyond = (a - step.to_g) * (step.to_g - step.from_g).signum();
            step.overshoot_frac = step.overshoot_frac.max(beyond / size);
        }
        if let Some(h) = self.hold.as_mut() {
            h.add(t_s, a);
        }
        if moving {
            let r = &mut self.report;
            let theta = look.theta_deg.abs();
            let tension = look.tension_n[0].min(look.tension_n[1]);
            r.theta_max_deg = Some(r.theta_max_deg.map_or(theta, |m| m.max(theta)));
            r.tension_min_n = Some(r.tension_min_n.map_or(tension, |m| m.min(tension)));
        }
    }

    /// Decides at `t_s`, the crawler's move being `crawl`: returns the move to make, if any.
    pub fn decide(&mut self, t_s: f64, crawl: &Move) -> Option<Move> {
        if !self.started {
            return None;
        }
        self.advance_profile(t_s);
        if crawl.is_moving(t_s) {
            return None;
        }
        let s_m = crawl.position_m(t_s);
        if let Some(level_g) = self.pending_g.take() {
            return Some(self.head_for(t_s, s_m, level_g));
        }
        let w = self.window.filter(|w| w.end_s <= t_s)?;
        self.window = None;
        let error_g = w.mean_g() - self.target_g;
        self.report.trim_residual_g = Some(error_g.abs());
        self.report.trim_converged = error_g.abs() <= self.dead_band_g;
        if self.report.trim_converged || self.moves_this_target >= self.max_moves {
            self.open_window(t_s);
            return None;
        }
        self.moves_this_target += 1;
        self.report.trim_moves += 1;
        Some(self.go(t_s, s_m, s_m - error_g / self.gain_g_per_m))
    }

    /// Switches targets whose time has come: an excursion's start, its hold's end.
    fn advance_profile(&mut self, t_s: f64) {
        if self.hold.is_some_and(|h| h.end_s <= t_s) {
            self.close_hold();
            self.pending_g = Some(0.0);
        }
        if let Some(e) = self.excursions.get(self.next_excursion) {
            if e.start_s <= t_s {
                // An excursion cuts short the hold of the one before.
                self.next_excursion += 1;
                self.pending_g = Some(e.level_g);
                self.close_hold();
            }
        }
    }

    /// The open-loop move to `level_g` from rest at `s_m`; an excursion's hold starts when it
    /// ends.
    fn head_for(&mut self, t_s: f64, s_m: f64, level_g: f64) -> Move {
        self.steps.push(Step {
            t_s,
            from_g: self.target_g,
            to_g: level_g,
            reach_1pct_s: None,
            reach_5pct_s: None,
            overshoot_frac: f64::NEG_INFINITY,
        });
        let to_m = s_m + (level_g - self.target_g) / self.gain_g_per_m;
        self.target_g = level_g;
        self.moves_this_target = 0;
        let m = self.go(t_s, s_m, to_m);
        let excursion = self
            .next_excursion
            .checked_sub(1)
            .map(|k| self.excursions[k]);
        if let Some(e) = excursion.filter(|e| e.level_g == level_g && level_g != 0.0) {
            self.hold = Some(Window::new(m.end_s(), m.end_s() + e.hold_s));
        }
        m
    }

    /// Plans a move from rest at `s_m` to `to_m` and opens the window that follows it.
    fn go(&mut self, t_s: f64, s_m: f64, to_m: f64) -> Move {
        let m = Move::plan(t_s, s_m, to_m, &self.limits);
        self.report.travel_m += m.travel_m();
        self.open_window(m.end_s());
        m
    }

    fn open_window(&mut self, from_s: f64) {
        let start_s = from_s + self.settle_s;
        self.window = Some(Window::new(start_s, start_s + self.window_s));
    }

    /// Ends the hold in progress, if any: its mean true level against its target.
    fn close_hold(&mut self) {
        if let Some(h) = self.hold.take() {
            let err = (h.mean_g() - self.target_g).abs();
            let r = &mut self.report;
            r.level_error_g = Some(r.level_error_g.map_or(err, |e: f64| e.max(err)));
        }
    }

    /// Counts a slack onset while the crawler moves.
    pub fn slack_while_crawling(&mut self) {
        self.report.slack_events += 1;
    }

    /// The report at the end of the run.
    pub fn finish(mut self) -> CrawlReport {
        self.close_hold();
        let mut r = self.report;
        for s in &self.steps {
            match s.reach_1pct_s {
                Some(t) => r.reach_1pct_s = Some(r.reach_1pct_s.map_or(t, |w: f64| w.max(t))),
                None => r.targets_missed += 1,
            }
            if let Some(t) = s.reach_5pct_s {
                r.reach_5pct_s = Some(r.reach_5pct_s.map_or(t, |w: f64| w.max(t)));
            }
            if s.overshoot_frac.is_finite() {
                let o = s.overshoot_frac.max(0.0);
                r.overshoot_frac = Some(r.overshoot_frac.map_or(o, |w: f64| w.max(o)));
            }
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::params::Scenario;

    /// Runs the g-control of `p` for `t_end_s` on a lab whose true along reading is `gain` per
    /// metre of crawl and no dynamics, stopping as the run loop does: at samples, decisions and
    /// the move's kinks. Returns the report and the final crawl.
    fn on_a_static_plant(p: &Params, gain_g_per_m: f64, t_end_s: f64) -> (CrawlReport, Move) {
        let mut gc = GControl::of(p, 1, 2).unwrap();
        let mut crawl = Move::parked(0.0);
        gc.start(0.0);
        let mut t = 0.0;
        loop {
            let decision_s = gc.next_decision_s();
            let decision_s = if decision_s > t {
                decision_s
            } else {
                f64::INFINITY
            };
            t = crawl.next_kink_s(t).min(decision_s).min(gc.next_sample_s());
            if t > t_end_s {
                break;
            }
            while gc.next_sample_s() <= t {
                let ts = gc.next_sample_s();
                let look = Look {
                    truth_g: [gain_g_per_m * crawl.position_m(ts), 0.0],
                    theta_deg: 0.0,
                    tension_n: [300.0; 2],
                };
                gc.take_sample(&look, crawl.is_moving(ts));
            }
            if let Some(m) = gc.decide(t, &crawl) {
                crawl = m;
            }
        }
        (gc.finish(), crawl)
    }

    #[test]
    fn an_excursion_goes_open_loop_then_closes_on_the_readings_and_comes_back() {
        let mut p = Params::nominal(Scenario::Crawl);
        p.crawler.trim_dead_band_g = 1e-9;
        let model_gain = GControl::of(&p, 0, 0).unwrap().gain_g_per_m;
        // The lab reads 5 % more per metre than the model says: the open-loop move overshoots
        // the level by 5 %, one closed-loop move takes most of it out.
        let (r, crawl) = on_a_static_plant(&p, 1.05 * model_gain, 30_000.0);
        let overshoot = r.overshoot_frac.unwrap();
        assert!((overshoot - 0.05).abs() < 1e-3, "{r:?}");
        assert_eq!(r.targets_missed, 0);
        assert!(r.trim_converged && r.trim_moves >= 2, "{r:?}");
        // The hold's mean level is within the dead band of a few corrections of 1e-3 g.
        assert!(r.level_error_g.unwrap() < 5e-5 * 1.05, "{r:?}");
        // Out and back: about twice the level's distance.
        let out_m = 1e-3 / model_gain;
        assert!((r.travel_m / (2.0 * out_m) - 1.0).abs() < 0.1, "{r:?}");
        // Back at micro-g, within the dead band.
        assert!((1.05 * model_gain * crawl.to_m).abs() <= 1e-9);
        // 5 % of the step is reached no later than 1 %.
        assert!(
            r.reach_1pct_s.unwrap() > 0.0 && r.reach_5pct_s.unwrap() <= r.reach_1pct_s.unwrap()
        );
    }

    #[test]
    fn a_trim_that_runs_out_of_moves_says_it_did_not_converge() {
        let mut p = Params::nominal(Scenario::Stationkeeping);
        p.crawler.trim = true;
        p.crawler.trim_max_moves = 2.0;
        p.crawler.trim_dead_band_g = 0.0;
        // A lab that reads a constant 1e-6 g whatever the crawler does.
        let (r, _) = on_a_static_plant(&p, 0.0, 10_000.0);
        assert_eq!(r.trim_moves, 0, "no offset to remove: {r:?}");
        let mut gc = GControl::of(&p, 0, 0).unwrap();
        gc.start(0.0);
        let look = Look {
            truth_g: [1e-6, 0.0],
            theta_deg: 0.0,
            tension_n: [300.0; 2],
        };
        let mut crawl = Move::parked(0.0);
        for k in 1..=40 {
            let t = 500.0 * k as f64;
            while gc.next_sample_s() <= t {
                gc.take_sample(&look, false);
            }
            if let Some(m) = gc.decide(t, &crawl) {
                crawl = Move::parked(m.to_m);
            }
        }
        let r = gc.finish();
        assert_eq!(r.trim_moves, 2);
        assert!(!r.trim_converged);
        assert!((r.trim_residual_g.unwrap() - 1e-6).abs() < 1e-15);
    }
}
