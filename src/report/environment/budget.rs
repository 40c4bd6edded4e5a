//! The micro-g budget of the nominal station-keeping case: what each perturbation of the
//! environment adds to the lab's residual acceleration, alone and among all the others.
//!
//! A contribution is the RMS over the micro-g window of the difference between the lab's
//! acceleration in two runs that differ by that perturbation alone: the same draws, the same
//! grid, so what is left is what the perturbation does. Contributions add in quadrature only
//! where they are uncorrelated.

use crate::physics::constants::G0_M_S2;
use crate::physics::microg::Spectrum;
use crate::physics::params::{Params, Scenario};
use crate::physics::recorder::{MemoryRecorder, Sample};
use crate::physics::scenario::station_keeping_equilibrium;
use crate::physics::sim::{simulate, SimOptions};
use crate::report::reference::PageError;

/// The lab's acceleration is sampled this often: Nyquist at 1 Hz, the top of the crew forcing.
pub const SAMPLE_S: f64 = 0.5;

/// One perturbation of the environment: how to switch it on and off.
pub struct Perturbation {
    pub name: &'static str,
    /// What it is, with its numbers, for the table.
    pub what: &'static str,
    pub on: fn(&mut Params),
    pub off: fn(&mut Params),
    pub is_on: fn(&Params) -> bool,
}

/// The perturbations of the budget, in the order of the table.
/// Eccentricity needs exact gravity: switching exact gravity off switches it off too.
pub const PERTURBATIONS: [Perturbation; 5] = [
    Perturbation {
        name: "exact gravity",
        what: "inverse-square gravity, the frame on the orbit centre (Eq. 1)",
        on: |p| p.exact_gravity = true,
        off: |p| {
            p.exact_gravity = false;
            p.eccentricity = 0.0;
        },
        is_on: |p| p.exact_gravity,
    },
    Perturbation {
        name: "eccentricity",
        what: "e = 0.001, from perigee (with exact gravity)",
        on: |p| {
            p.exact_gravity = true;
            p.eccentricity = 0.001;
        },
        off: |p| p.eccentricity = 0.0,
        is_on: |p| p.eccentricity > 0.0,
    },
    Perturbation {
        name: "drag",
        what: "exponential air at 500 km, density factor 1, C_D 2.2 on 1,000/20/40 m^2",
        on: |p| p.drag = true,
        off: |p| p.drag = false,
        is_on: |p| p.drag,
    },
    Perturbation {
        name: "reboost or docking",
        what: "20 N along the flight from 13,200 s for 600 s (inside the window)",
        on: |p| {
            p.reboost_thrust_n = 20.0;
            p.reboost_start_s = 13_200.0;
            p.reboost_duration_s = 600.0;
        },
        off: |p| {
            p.reboost_thrust_n = 0.0;
            p.docking_impulse_n_s = 0.0;
        },
        is_on: |p| p.reboost_thrust_n > 0.0 || p.docking_impulse_n_s > 0.0,
    },
    Perturbation {
        name: "crew activity",
        what: "random forcing of 1 N^2/Hz per axis over 0.01-1 Hz (1 N rms) on the Station",
        on: |p| {
            p.station_psd_n2_per_hz = 1.0;
            p.station_psd_f_lo_hz = 0.01;
            p.station_psd_f_hi_hz = 1.0;
        },
        off: |p| p.station_psd_n2_per_hz = 0.0,
        is_on: |p| p.station_psd_n2_per_hz > 0.0,
    },
];

/// The lab's acceleration over the window of one run, g0, sampled every `dt_s` from `t0_s`.
#[derive(Debug, Clone)]
pub struct Window {
    pub t0_s: f64,
    pub dt_s: f64,
    pub accel_g: Vec<[f64; 2]>,
}

impl Window {
    /// The lab's acceleration in the `samples`, taken every `dt_s`, from `from_s` on.
    pub fn of(samples: &[Sample], dt_s: f64, from_s: f64) -> Self {
        let window: Vec<&Sample> = samples.iter().filter(|s| s.t_s >= from_s).collect();
        Window {
            t0_s: window.first().map_or(from_s, |s| s.t_s),
            dt_s,
            accel_g: window.iter().map(|s| s.accel_lab_g).collect(),
        }
    }

    /// Runs the nominal station-keeping case with `p` and keeps its micro-g window.
    pub fn simulate(p: &Params) -> Result<Self, PageError> {
        let scenario = Scenario::Stationkeeping;
        let opts = SimOptions::for_scenario(scenario);
        let mut rec = MemoryRecorder::every(SAMPLE_S);
        simulate(p, scenario, &opts, &mut rec).map_err(|source| PageError::Sim {
            what: "the budget's station-keeping run".into(),
            source,
        })?;
        let from_s = opts.duration_s - p.accel_window_s;
        Ok(Window::of(&rec.samples, SAMPLE_S, from_s))
    }

    /// RMS of |a|, g0.
    pub fn rms_g(&self) -> f64 {
        rms(self.accel_g.iter().map(|a| a[0].hypot(a[1])))
    }

    /// RMS of |a - other's a| on the same grid, g0.
    pub fn rms_difference_g(&self, other: &Window) -> f64 {
        let diff = self.accel_g.iter().zip(&other.accel_g);
        rms(diff.map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1])))
    }

    /// Its spectrum ([`crate::physics::microg`]): bands, quasi-steady and vibratory parts.
    pub fn spectrum(&self) -> Spectrum {
        Spectrum::of(self.t0_s, self.dt_s, self.accel_g.clone())
    }
}

/// Each perturbation with what it adds to the lab's residual, g0.
pub type Contributions = Vec<(&'static Perturbation, f64)>;

/// What each perturbation that `base` has on adds to the lab's residual with all the others
/// on: (perturbation, contribution in g0), from `run`, which gives the window of a run of
/// `base` with some of them switched off.
pub fn among_all<E>(
    base: &Params,
    run: impl Fn(&Params) -> Result<Window, E>,
) -> Result<(Window, Contributions), E> {
    let all = run(base)?;
    let mut lines = Vec::new();
    for x in PERTURBATIONS.iter().filter(|x| (x.is_on)(base)) {
        let mut without = base.clone();
        (x.off)(&mut without);
        lines.push((x, all.rms_difference_g(&run(&without)?)));
    }
    Ok((all, lines))
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    (sum / n as f64).sqrt()
}

/// One line of the budget.
#[derive(Debug, Clone)]
pub struct Line {
    pub name: &'static str,
    pub what: &'static str,
    /// The paper's model with this perturbation alone: its residual RMS and its difference
    /// from the same run with it switched off again, g0.
    pub alone_rms_g: f64,
    pub alone_contribution_g: f64,
    /// All perturbations on: the difference when this one is switched off, g0.
    pub among_all_contribution_g: f64,
}

/// The budget: the paper's model, each perturbation, and all of them together.
#[derive(Debug, Clone)]
pub struct Budget {
    pub paper_rms_g: f64,
    /// Everything on: the parameters and the lab's window.
    pub all_params: Params,
    pub all: Window,
    /// The gravity gradient at the C.M., which is where the lab sits, 3 Omega^2 l_oc, g0, with
    /// l_oc the distance from the C.M. to the orbit centre (Eq. 1) under exact gravity, m.
    pub gradient_g: f64,
    pub cm_to_orbit_centre_m: f64,
    pub lines: Vec<Line>,
}

impl Budget {
    /// Runs the station-keeping cases of the budget: the paper's model, everything on, and
    /// each perturbation alone and switched off among all (13 runs).
    pub fn simulate() -> Result<Self, PageError> {
        let paper = Params::nominal(Scenario::Stationkeeping);
        let mut all = paper.clone();
        PERTURBATIONS.iter().for_each(|x| (x.on)(&mut all));
        let paper_run = Window::simulate(&paper)?;
        let (all_run, among) = among_all(&all, Window::simulate)?;
        let mut lines = Vec::new();
        for (x, among_all_contribution_g) in among {
            // Alone: on the paper's model, against the same with it switched off again (for
            // the eccentricity: against exact gravity on a circular orbit).
            let mut alone = paper.clone();
            (x.on)(&mut alone);
            let mut reference = alone.clone();
            (x.off)(&mut reference);
            let alone_run = Window::simulate(&alone)?;
            // Mostly the paper's model itself, already run.
            let reference_run = if reference == paper {
                paper_run.clone()
            } else {
                Window::simulate(&reference)?
            };
            lines.push(Line {
                name: x.name,
                what: x.what,
                alone_rms_g: alone_run.rms_g(),
                alone_contribution_g: alone_run.rms_difference_g(&reference_run),
                among_all_contribution_g,
            });
        }
        let exact = Params {
            exact_gravity: true,
            ..paper.clone()
        };
        let l_oc_m = station_keeping_equilibrium(&exact).cm_z_m.abs();
        let omega = exact.omega_rad_s();
        Ok(Budget {
            paper_rms_g: paper_run.rms_g(),
            all: all_run,
            all_params: all,
            gradient_g: 3.0 * omega * omega * l_oc_m / G0_M_S2,
            cm_to_orbit_centre_m: l_oc_m,
            lines,
        })
    }
}
