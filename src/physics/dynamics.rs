//! Model 2 of the paper: Hill's equations for three point masses joined by two elastic,
//! massless tethers, each in series with a spring-dashpot damper (Eqs. 21-23, 27-29).
//!
//! With `exact_gravity` the masses feel inverse-square gravity instead, in the frame of a
//! Keplerian reference orbit ([`super::orbit`]); the tethers and dampers are the same.

use super::constants::{damper, pos_x, vel_x, G0_M_S2};
use super::control::{ControlLaw, ControlState};
use super::disturbance::{Burn, Impulse, RandomForcing};
use super::drag::Drag;
use super::geometry::{tether_rate_m_s, tether_vector, State};
use super::orbit::{Orbit, OrbitPoint};
use super::params::Params;

/// The step of the backward difference that gives the rate of the commanded lengths.
const COMMAND_RATE_DT_S: f64 = 1e-3;

/// The discrete part of the hybrid state: the controller and which tethers are slack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    pub control: ControlState,
    /// A slack tether carries no tension (Eq. 27 applies only for positive stretch). The flag,
    /// not the sign of the stretch, decides, so the right-hand side is smooth within a mode and
    /// every change of sign is an event located on the dense output.
    pub slack: [bool; 2],
    /// The Station's reboost burn is on: switched at its start and end, events of the run, so
    /// that no step straddles them.
    pub thrusting: bool,
}

/// Everything about the tethers at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TetherState {
    /// Lengths l_i = |r_{i+1} - r_i| (Eq. 24).
    pub l_m: [f64; 2],
    /// Vectors r_{i+1} - r_i.
    pub d_m: [[f64; 2]; 2],
    /// Commanded lengths l_ci.
    pub lc_m: [f64; 2],
    /// Stretch l_ti = l_i - l_di - l_ci (Eq. 29).
    pub stretch_m: [f64; 2],
    /// Tensions T_i (zero when slack).
    pub tension_n: [f64; 2],
    /// T_i / l_i: the force on mass i per metre of r_{i+1} - r_i.
    pub force_per_m: [f64; 2],
}

impl TetherState {
    /// What the g-laboratory's accelerometer reads: a_lab = (T_2 e_2 - T_1 e_1)/m2, in g0.
    pub fn accel_lab_g(&self, m2_kg: f64) -> [f64; 2] {
        let s = 1.0 / (m2_kg * G0_M_S2);
        let [f1, f2] = self.force_per_m;
        [
            (f2 * self.d_m[1][0] - f1 * self.d_m[0][0]) * s,
            (f2 * self.d_m[1][1] - f1 * self.d_m[0][1]) * s,
        ]
    }
}

/// The gravity the masses feel.
#[derive(Debug, Clone, PartialEq)]
pub enum Gravity {
    /// Hill's equations (Eq. 21): the potential to second order about a circular orbit.
    Hill,
    /// Inverse-square gravity, exact, in the frame of this reference orbit.
    Exact(Orbit),
}

impl Gravity {
    /// The gravity model `p` asks for: the reference orbit has semi-major axis R_E +
    /// altitude, eccentricity and initial true anomaly as given.
    pub fn of(p: &Params) -> Self {
        if p.exact_gravity {
            let nu0 = p.true_anomaly_i_deg.to_radians();
            Gravity::Exact(Orbit::new(p.orbit_radius_m(), p.eccentricity, nu0))
        } else {
            Gravity::Hill
        }
    }
}

/// The force of the tethers on mass i: +T_i e_i from tether i, -T_(i-1) e_(i-1) from the one
/// below (Eq. 28).
#[inline(always)]
fn tether_force_n(ts: &TetherState, i: usize) -> (f64, f64) {
    let f = ts.force_per_m;
    let mut fx = 0.0;
    let mut fz = 0.0;
    if i < 2 {
        fx += f[i] * ts.d_m[i][0];
        fz += f[i] * ts.d_m[i][1];
    }
    if i > 0 {
        fx -= f[i - 1] * ts.d_m[i - 1][0];
        fz -= f[i - 1] * ts.d_m[i - 1][1];
    }
    (fx, fz)
}

/// The right-hand side of model 2 with its constants computed once.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub omega_rad_s: f64,
    pub mass_kg: [f64; 3],
    inv_mass: [f64; 3],
    pub ea_n: [f64; 2],
    pub damper_k_n_per_m: [f64; 2],
    inv_damper_b: [f64; 2],
    pub dampers_on: bool,
    pub law: ControlLaw,
    pub gravity: Gravity,
    /// Air drag on the bodies, when on (MODEL.md, "Air drag").
    pub drag: Option<Drag>,
    /// The circular orbit of Hill's frame, which drag reads for the frame's motion.
    hill_frame: OrbitPoint,
    /// The Station's reboost burn and docking impulse, if any (MODEL.md, "Station
    /// disturbances").
    pub burn: Option<Burn>,
    pub impulse: Option<Impulse>,
    /// The Station's random forcing, once drawn ([`Model::with_station_forcing`]).
    pub forcing: Option<RandomForcing>,
}

impl Model {
    pub fn new(p: &Params) -> Self {
        let mass_kg = [p.m1_kg, p.m2_kg, p.m3_kg];
        Model {
            omega_rad_s: p.omega_rad_s(),
            mass_kg,
            inv_mass: mass_kg.map(|m| 1.0 / m),
            ea_n: [p.ea1_n, p.ea2_n],
            damper_k_n_per_m: [p.damper_k1_n_per_m, p.damper_k2_n_per_m],
            inv_damper_b: [1.0 / p.damper_b1_n_s_per_m, 1.0 / p.damper_b2_n_s_per_m],
            dampers_on: p.dampers_on,
            law: ControlLaw::new(p),
            gravity: Gravity::of(p),
            drag: Drag::of(p),
            hill_frame: Orbit::new(p.orbit_radius_m(), 0.0, 0.0).circular(),
            burn: Burn::of(p),
            impulse: Impulse::of(p),
            forcing: None,
        }
    }

    /// The model with the random forcing `p` asks for, drawn from the stream of case
    /// `case_id` of a campaign seeded `seed` ([`RandomForcing::of`]).
    pub fn with_station_forcing(self, p: &Params, seed: u64, case_id: u64) -> Self {
        Model {
            forcing: RandomForcing::of(p, seed, case_id),
            ..self
        }
    }

    /// Lengths, commanded lengths, stretches and tensions (Eqs. 24, 27, 29).
    #[inline(always)]
    pub fn tethers(&self, mode: &Mode, t: f64, y: &State) -> TetherState {
        let (d1, l1) = tether_vector(y, 0);
        let (d2, l2) = tether_vector(y, 1);
        let l_m = [l1, l2];
        let lc_m = self.law.commanded(&mode.control, t, y, l_m);
        let mut stretch_m = [0.0; 2];
        let mut force_per_m = [0.0; 2];
        for i in 0..2 {
            stretch_m[i] = l_m[i] - y[damper(i)] - lc_m[i];
            if !mode.slack[i] {
                // T_i / l_i with a single division on the critical path.
                force_per_m[i] = self.ea_n[i] * stretch_m[i] / (lc_m[i] * l_m[i]);
            }
        }
        TetherState {
            l_m,
            d_m: [d1, d2],
            lc_m,
            stretch_m,
            tension_n: [force_per_m[0] * l1, force_per_m[1] * l2],
            force_per_m,
        }
    }

    /// dy/dt of the 14 states (Eqs. 28-29); returns the tether state it used.
    ///
    /// The paper's model (Hill's equations, no drag, no thrust) is the path inlined into the
    /// integrator's step; the others go through calls of their own, so that they do not
    /// crowd its registers.
    #[inline(always)]
    pub fn rhs(&self, mode: &Mode, t: f64, y: &State, dy: &mut State) -> TetherState {
        let ts = self.tethers(mode, t, y);
        let orbit_at = match &self.gravity {
            Gravity::Hill => {
                self.hill_rates(&ts, y, dy);
                None
            }
            Gravity::Exact(orbit) => Some(self.exact_rates(orbit, t, &ts, y, dy)),
        };
        if self.drag.is_some() || mode.thrusting || self.forcing.is_some() {
            self.add_external(mode, t, orbit_at.as_ref(), y, dy);
        }
        for i in 0..2 {
            dy[damper(i)] = self.damper_rate_m_s(i, ts.tension_n[i], y);
        }
        ts
    }

    /// Adds the forces from outside the system to the velocity rates: drag on each body, the
    /// Station's make-up thrust, its reboost burn and its random forcing. `orbit_at` is where
    /// the exact gravity's reference orbit is now (solved once per evaluation), `None` in
    /// Hill's frame.
    #[inline(never)]
    fn add_external(
        &self,
        mode: &Mode,
        t: f64,
        orbit_at: Option<&OrbitPoint>,
        y: &State,
        dy: &mut State,
    ) {
        if let Some(drag) = &self.drag {
            let frame = orbit_at.unwrap_or(&self.hill_frame);
            for (i, a) in self.drag_accels_m_s2(drag, frame, y).iter().enumerate() {
                dy[vel_x(i)] += a[0];
                dy[vel_x(i) + 1] += a[1];
            }
        }
        let burn_n = match (mode.thrusting, &self.burn) {
            (true, Some(burn)) => burn.force_n(),
            _ => [0.0; 2],
        };
        let random_n = self.forcing.as_ref().map_or([0.0; 2], |f| f.force_n(t));
        dy[vel_x(0)] += (burn_n[0] + random_n[0]) * self.inv_mass[0];
        dy[vel_x(0) + 1] += (burn_n[1] + random_n[1]) * self.inv_mass[0];
    }

    /// The time of the next Station event after `t_s` in `mode`: the burn's start or end, the
    /// docking impulse; infinite if none is left.
    pub fn next_station_event_s(&self, mode: &Mode, t_s: f64) -> f64 {
        let burn_s = match &self.burn {
            Some(b) if mode.thrusting => b.end_s(),
            Some(b) if t_s < b.start_s => b.start_s,
            _ => f64::INFINITY,
        };
        let impulse_s = match &self.impulse {
            Some(i) if t_s < i.time_s => i.time_s,
            _ => f64::INFINITY,
        };
        burn_s.min(impulse_s)
    }

    /// Applies the Station events due at `t_s`: the burn switched on or off, the impulse added
    /// to m1's velocity (J/m1).
    pub fn apply_station_events(&self, mode: &mut Mode, t_s: f64, y: &mut State) {
        if let Some(b) = &self.burn {
            mode.thrusting = b.is_on(t_s);
        }
        if let Some(i) = self.impulse.as_ref().filter(|i| i.time_s == t_s) {
            let j = i.impulse_n_s();
            y[vel_x(0)] += j[0] * self.inv_mass[0];
            y[vel_x(0) + 1] += j[1] * self.inv_mass[0];
        }
    }

    /// Where the frame's reference orbit is at `t`: what drag needs of the frame's motion.
    fn frame_at(&self, t: f64) -> OrbitPoint {
        match &self.gravity {
            Gravity::Hill => self.hill_frame,
            Gravity::Exact(orbit) => orbit.at(t),
        }
    }

    /// The drag acceleration of each body in `frame`, and the Station's make-up thrust: when
    /// it flies one, m1 also feels -sum(m_i a_i)/m1, so that the C.M. feels no drag.
    fn drag_accels_m_s2(&self, drag: &Drag, frame: &OrbitPoint, y: &State) -> [[f64; 2]; 3] {
        let mut a = [0, 1, 2].map(|i| {
            let (px, vx) = (pos_x(i), vel_x(i));
            drag.accel_m_s2(i, [y[px], y[px + 1]], [y[vx], y[vx + 1]], frame)
        });
        if drag.makeup {
            let total_n = [0, 1].map(|c| (0..3).map(|i| self.mass_kg[i] * a[i][c]).sum::<f64>());
            a[0] = [0, 1].map(|c| a[0][c] - total_n[c] * self.inv_mass[0]);
        }
        a
    }

    /// What the g-laboratory's accelerometer reads, in g0: its non-gravitational specific
    /// force, the tethers' pull (MODEL.md, "What the g-laboratory feels") and its own drag.
    pub fn lab_specific_force_g(&self, t: f64, y: &State, ts: &TetherState) -> [f64; 2] {
        let a = ts.accel_lab_g(self.mass_kg[1]);
        let Some(drag) = &self.drag else {
            return a;
        };
        let (px, vx) = (pos_x(1), vel_x(1));
        let d = drag.accel_m_s2(1, [y[px], y[px + 1]], [y[vx], y[vx + 1]], &self.frame_at(t));
        [a[0] + d[0] / G0_M_S2, a[1] + d[1] / G0_M_S2]
    }

    /// Position and velocity rates of the masses under Hill's equations (Eq. 21).
    #[inline(always)]
    fn hill_rates(&self, ts: &TetherState, y: &State, dy: &mut State) {
        let w = self.omega_rad_s;
        let w2_3 = 3.0 * w * w;
        for i in 0..3 {
            let (fx, fz) = tether_force_n(ts, i);
            let (px, vx) = (pos_x(i), vel_x(i));
            dy[px] = y[vx];
            dy[px + 1] = y[vx + 1];
            dy[vx] = 2.0 * w * y[vx + 1] + fx * self.inv_mass[i];
            dy[vx + 1] = w2_3 * y[px + 1] - 2.0 * w * y[vx] + fz * self.inv_mass[i];
        }
    }

    /// Position and velocity rates of the masses under exact gravity in the frame of `orbit`
    /// at `t` ([`super::orbit::OrbitPoint::accel`]); returns where the orbit is at `t`.
    #[inline(never)]
    fn exact_rates(
        &self,
        orbit: &Orbit,
        t: f64,
        ts: &TetherState,
        y: &State,
        dy: &mut State,
    ) -> OrbitPoint {
        let at = orbit.at(t);
        for i in 0..3 {
            let (fx, fz) = tether_force_n(ts, i);
            let (px, vx) = (pos_x(i), vel_x(i));
            dy[px] = y[vx];
            dy[px + 1] = y[vx + 1];
            let a = at.accel(y[px], y[px + 1], y[vx], y[vx + 1]);
            dy[vx] = a[0] + fx * self.inv_mass[i];
            dy[vx + 1] = a[1] + fz * self.inv_mass[i];
        }
        at
    }

    /// An upper bound on the fastest rate |lambda| of the linearised dynamics, for commanded
    /// lengths `lc_m`: the larger of the highest longitudinal frequency of the three masses on
    /// the two tethers with the dampers' dashpots locked (each tether a spring EA_i/l_ci,
    /// Eq. 27: the chain as stiff as it can be; the mode in which m2 rings between m1 and m3,
    /// 0.125 rad/s at the station-keeping lengths) and, with dampers fitted, the decay rate of
    /// each damper against its tether, (EA_i/l_ci + k_i)/b_i (Eq. 29; 0.03 1/s nominally).
    /// Hill's terms move these by ~Omega^2/omega. The chain's frequencies are the roots of
    /// omega^4 - (a + b) omega^2 + a b - k1 k2/m2^2 = 0 with a = k1 (1/m1 + 1/m2),
    /// b = k2 (1/m2 + 1/m3), written so that the discriminant is a sum of squares.
    pub fn fastest_rate_rad_s(&self, lc_m: [f64; 2]) -> f64 {
        let [m1, m2, m3] = self.mass_kg;
        let k = [0, 1].map(|i| self.ea_n[i] / lc_m[i]);
        let a = k[0] * (1.0 / m1 + 1.0 / m2);
        let b = k[1] * (1.0 / m2 + 1.0 / m3);
        let disc = (a - b) * (a - b) + 4.0 * k[0] * k[1] / (m2 * m2);
        let chain = (0.5 * (a + b + disc.sqrt())).sqrt();
        if self.dampers_on {
            let decay = [0, 1].map(|i| (k[i] + self.damper_k_n_per_m[i]) * self.inv_damper_b[i]);
            chain.max(decay[0]).max(decay[1])
        } else {
            chain
        }
    }

    /// Eq. 29: the damper carries the tether tension, b l_d' = T - k l_d.
    #[inline(always)]
    fn damper_rate_m_s(&self, i: usize, tension_n: f64, y: &State) -> f64 {
        if self.dampers_on {
            (tension_n - self.damper_k_n_per_m[i] * y[damper(i)]) * self.inv_damper_b[i]
        } else {
            0.0
        }
    }

    /// Rates of the stretches, l_ti' = l_i' - l_di' - l_ci' (Eq. 29), at (t, y) whose tether
    /// state is `ts`. The law reads positions only, so l_ci' is its backward difference along
    /// the motion over 1 ms (an estimate, good to ~1e-3 s times l_ci'').
    pub fn stretch_rates_m_s(&self, mode: &Mode, t: f64, y: &State, ts: &TetherState) -> [f64; 2] {
        let dt = COMMAND_RATE_DT_S;
        let mut back = *y;
        for i in 0..3 {
            back[pos_x(i)] -= dt * y[vel_x(i)];
            back[pos_x(i) + 1] -= dt * y[vel_x(i) + 1];
        }
        let l_back = [tether_vector(&back, 0).1, tether_vector(&back, 1).1];
        let lc_back = self.law.commanded(&mode.control, t - dt, &back, l_back);
        [0, 1].map(|i| {
            tether_rate_m_s(y, i)
                - self.damper_rate_m_s(i, ts.tension_n[i], y)
                - (ts.lc_m[i] - lc_back[i]) / dt
        })
    }

    /// The Jacobi integral plus the elastic energy of the taut tethers (MODEL.md, "Checks");
    /// conserved with dampers off and fixed lengths on a circular orbit. Under exact gravity
    /// its potential is that of [`super::orbit::OrbitPoint::potential_j_per_kg`].
    pub fn jacobi_j(&self, mode: &Mode, t: f64, y: &State) -> f64 {
        let w = self.omega_rad_s;
        let mut e = 0.0;
        for i in 0..3 {
            let (px, vx) = (pos_x(i), vel_x(i));
            let v2 = y[vx] * y[vx] + y[vx + 1] * y[vx + 1];
            let potential = match &self.gravity {
                Gravity::Hill => -1.5 * w * w * y[px + 1] * y[px + 1],
                Gravity::Exact(orbit) => orbit.at(t).potential_j_per_kg(y[px], y[px + 1]),
            };
            e += self.mass_kg[i] * (0.5 * v2 + potential);
        }
        let ts = self.tethers(mode, t, y);
        for i in 0..2 {
            if ts.stretch_m[i] > 0.0 {
                e += self.ea_n[i] * ts.stretch_m[i] * ts.stretch_m[i] / (2.0 * ts.lc_m[i]);
            }
        }
        e
    }
}
