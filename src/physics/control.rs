//! The reel control laws: the deployment phase machine (Eqs. 40-43) and the station-keeping
//! libration/lateral damper (Eq. 37).

use super::crawler::Move;
use super::geometry::{attitude, tether_angles, State};
use super::params::Params;

/// Which law commands the reels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Phase I: l_ci = l_Ii e^(alpha t) (Eq. 40).
    Acceleration,
    /// Phase II: l_ci = (l_Ei - l_fi) e^(-beta (t - t_E)) + l_fi (Eq. 41).
    Deceleration,
    /// Phase III: l_ci = l_sk_i (1 - f_Ti - K theta_i) (Eq. 43).
    Transition,
    /// Station-keeping: l_ci = l_sk_i (1 - K theta_i) (Eq. 37).
    #[serde(rename = "stationkeeping")]
    StationKeeping,
    /// Reels locked at constant lengths (validation runs only).
    Fixed,
}

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::Acceleration => "acceleration",
            Phase::Deceleration => "deceleration",
            Phase::Transition => "transition",
            Phase::StationKeeping => "stationkeeping",
            Phase::Fixed => "fixed",
        }
    }

    /// A small integer for traces: 1, 2, 3 for the deployment phases, 4 for station-keeping.
    pub fn number(self) -> u8 {
        match self {
            Phase::Acceleration => 1,
            Phase::Deceleration => 2,
            Phase::Transition => 3,
            Phase::StationKeeping => 4,
            Phase::Fixed => 0,
        }
    }
}

/// Offsets added to what the control law measures (sensor noise and bias), held constant between
/// sensor samples. Zero offsets give exactly the noiseless law.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeasurementError {
    pub theta_rad: f64,
    pub eps_m: f64,
    pub l1_m: f64,
    pub l2_m: f64,
}

/// The discrete state of the controller: the phase and what was latched at the trigger.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlState {
    pub phase: Phase,
    /// Time of the Eq. 42 trigger (start of phase III).
    pub transition_start_s: f64,
    /// f_0Ti of Eq. 43, latched at the trigger so that the commanded lengths are continuous.
    pub f0: [f64; 2],
    /// The sensor error currently held.
    pub measurement: MeasurementError,
    /// The crawler's move (parked at 0 unless the g-control moves it).
    pub crawl: Move,
    /// The g-control's target, the lab's along-tether acceleration it heads for.
    pub g_target_g: f64,
}

impl ControlState {
    pub fn new(phase: Phase) -> Self {
        ControlState {
            phase,
            transition_start_s: f64::NAN,
            f0: [0.0; 2],
            measurement: MeasurementError::default(),
            crawl: Move::parked(0.0),
            g_target_g: 0.0,
        }
    }
}

/// The constants of the laws, computed once from the parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlLaw {
    pub k_theta: f64,
    pub l_sk_m: [f64; 2],
    pub alpha_per_s: f64,
    pub beta_per_s: f64,
    pub l_i_m: [f64; 2],
    /// End of phase I, t_E.
    pub decel_start_s: f64,
    /// Commanded lengths at t_E: phase II starts where phase I ends, for each tether.
    pub l_e_m: [f64; 2],
    /// Asymptotes of phase II: l_f1 = l_sk1 + sigma, l_f2 = l_f1 l_sk2/l_sk1.
    pub l_f_m: [f64; 2],
    pub transition_s: f64,
    /// Lengths held in [`Phase::Fixed`].
    pub fixed_m: [f64; 2],
}

impl ControlLaw {
    pub fn new(p: &Params) -> Self {
        let alpha = p.alpha_per_s();
        let t_e = p.decel_start_s();
        let growth = (alpha * t_e).exp();
        let l_f1 = p.l_f1_m();
        ControlLaw {
            k_theta: p.k_theta_per_rad,
            l_sk_m: [p.l_sk1_m, p.l_sk2_m],
            alpha_per_s: alpha,
            beta_per_s: p.beta_per_s(),
            l_i_m: [p.l_i1_m, p.l_i2_m],
            decel_start_s: t_e,
            // Tether 1 reaches l_E1 exactly; tether 2 continues from where phase I leaves it
            // (l_E2 = l_E1 l_sk2/l_sk1 when l_I2/l_I1 = l_sk2/l_sk1, as in the paper).
            l_e_m: [p.l_e1_m, p.l_i2_m * growth],
            l_f_m: [l_f1, l_f1 * p.l_sk2_m / p.l_sk1_m],
            transition_s: p.transition_s,
            fixed_m: [p.l_sk1_m, p.l_sk2_m],
        }
    }

    /// The tether angles theta_1, theta_2 as the sensors report them (Eq. 37).
    #[inline(always)]
    pub fn measured_angles(&self, st: &ControlState, y: &State, l_m: [f64; 2]) -> [f64; 2] {
        let mut att = attitude(y);
        let e = &st.measurement;
        att.theta_rad += e.theta_rad;
        att.eps_m += e.eps_m;
        tether_angles(att, l_m[0] + e.l1_m, l_m[1] + e.l2_m)
    }

    /// Commanded (reeled-out, unstretched) lengths l_c1, l_c2 at time t in state y, given the
    /// current tether lengths `l_m`: the reels' and the crawler's, l_c1 = reel 1 + s and
    /// l_c2 = reel 2 - s (MODEL.md, "The crawler").
    #[inline(always)]
    pub fn commanded(&self, st: &ControlState, t: f64, y: &State, l_m: [f64; 2]) -> [f64; 2] {
        let reels = self.reeled(st, t, y, l_m);
        let s = st.crawl.position_m(t);
        [reels[0] + s, reels[1] - s]
    }

    /// What the reels pay out at time t in state y (Eqs. 37, 40-43).
    #[inline(always)]
    fn reeled(&self, st: &ControlState, t: f64, y: &State, l_m: [f64; 2]) -> [f64; 2] {
        match st.phase {
            Phase::Acceleration => {
                let g = (self.alpha_per_s * t).exp();
                [self.l_i_m[0] * g, self.l_i_m[1] * g]
            }
            Phase::Deceleration => self.decelerating(t),
            Phase::Transition => {
                let th = self.measured_angles(st, y, l_m);
                let c = (std::f64::consts::FRAC_PI_2 * (t - st.transition_start_s)
                    / self.transition_s)
                    .cos();
                [
                    self.l_sk_m[0] * (1.0 - st.f0[0] * c - self.k_theta * th[0]),
                    self.l_sk_m[1] * (1.0 - st.f0[1] * c - self.k_theta * th[1]),
                ]
            }
            Phase::StationKeeping => self.station_keeping(self.measured_angles(st, y, l_m)),
            Phase::Fixed => self.fixed_m,
        }
    }

    /// Phase II (Eq. 41): l_ci = (l_Ei - l_fi) e^(-beta (t - t_E)) + l_fi.
    #[inline(always)]
    fn decelerating(&self, t: f64) -> [f64; 2] {
        let g = (-self.beta_per_s * (t - self.decel_start_s)).exp();
        [
            (self.l_e_m[0] - self.l_f_m[0]) * g + self.l_f_m[0],
            (self.l_e_m[1] - self.l_f_m[1]) * g + self.l_f_m[1],
        ]
    }

    /// Eq. 37: l_ci = l_sk_i (1 - K_theta theta_i).
    #[inline(always)]
    pub fn station_keeping(&self, theta_m: [f64; 2]) -> [f64; 2] {
        [
            self.l_sk_m[0] * (1.0 - self.k_theta * theta_m[0]),
            self.l_sk_m[1] * (1.0 - self.k_theta * theta_m[1]),
        ]
    }

    /// Eq. 42 trigger function: phase-II reel speed of tether 1 minus the speed the
    /// station-keeping law would command, beta (l_f1 - l_c1) + l_sk1 K_theta theta_1'.
    /// The transition starts when it first falls to zero.
    pub fn trigger(&self, t: f64, theta1_rate_rad_s: f64) -> f64 {
        let l_c1 = self.decelerating(t)[0];
        self.beta_per_s * (self.l_f_m[0] - l_c1) + self.l_sk_m[0] * self.k_theta * theta1_rate_rad_s
    }

    /// Latches f_0Ti = 1 - K theta_i(t_T) - l_ci(t_T)/l_sk_i (Eq. 43) at the trigger time t_T,
    /// while still in phase II; the caller then switches to phase III.
    pub fn latch_transition(&self, st: &mut ControlState, t: f64, y: &State, l_m: [f64; 2]) {
        let lc = self.commanded(st, t, y, l_m);
        let th = self.measured_angles(st, y, l_m);
        for i in 0..2 {
            st.f0[i] = 1.0 - self.k_theta * th[i] - lc[i] / self.l_sk_m[i];
        }
        st.transition_start_s = t;
    }

    /// End of phase III, t_T + Delta T.
    pub fn transition_end_s(&self, st: &ControlState) -> f64 {
        st.transition_start_s + self.transition_s
    }
}
