//! Every parameter of the model in one typed struct, with the paper's values as defaults.
//!
//! Design values that the paper derives (damper tuning, Eqs. 38-39; `l_sk2` from
//! `m1 l_sk1 = m3 l_sk2`) are computed in [`Params::nominal`], never typed in. Once built, each
//! field is independent: changing a mass does not retune the dampers or the station-keeping
//! lengths, because the hardware was built for the design ("reality differs from the design").

use super::constants::{orbital_rate_rad_s, R_EARTH_M};
use std::fmt;

/// The two nominal scenarios of the paper, and the crawler's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scenario {
    /// Fig. 5: deployment from 20 m / 200 m through phases I, II, III to station-keeping.
    Deployment,
    /// Fig. 4: station-keeping at the natural lengths, theta_I = 1 deg, eps_I = 0.1 m.
    Stationkeeping,
    /// The crawler's variable-g profile from the matched station-keeping equilibrium, the lab
    /// at the C.M. (MODEL.md, "The crawler").
    Crawl,
}

impl Scenario {
    pub fn name(self) -> &'static str {
        match self {
            Scenario::Deployment => "deployment",
            Scenario::Stationkeeping => "stationkeeping",
            Scenario::Crawl => "crawl",
        }
    }

    /// The run length the paper shows (Fig. 4: 14,000 s; Fig. 5: 20,000 s).
    pub fn nominal_duration_s(self) -> f64 {
        match self {
            Scenario::Deployment => 20_000.0,
            Scenario::Stationkeeping => 14_000.0,
            Scenario::Crawl => 20_000.0,
        }
    }

    /// Whether a run of this scenario reads the parameter `name`: the deployment's own
    /// (phases I-III, Eqs. 40-44, and its start) mean nothing to station-keeping, the
    /// unmatched start nothing to the deployment.
    pub fn uses(self, name: &str) -> bool {
        match self {
            Scenario::Deployment => name != "unmatched_start",
            Scenario::Stationkeeping => !DEPLOYMENT_ONLY.contains(&name),
            Scenario::Crawl => !DEPLOYMENT_ONLY.contains(&name) && name != "unmatched_start",
        }
    }
}

/// The parameters only the deployment reads ([`Scenario::uses`]).
pub(super) const DEPLOYMENT_ONLY: [&str; 9] = [
    "theta_c_deg",
    "l_e1_m",
    "sigma_m",
    "transition_s",
    "l_i1_m",
    "l_i2_m",
    "reel_speed_factor",
    "reel_speed_factor1",
    "reel_speed_factor2",
];

impl std::str::FromStr for Scenario {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "deployment" => Ok(Scenario::Deployment),
            "stationkeeping" => Ok(Scenario::Stationkeeping),
            "crawl" => Ok(Scenario::Crawl),
            other => Err(format!(
                "unknown scenario '{other}': expected 'deployment', 'stationkeeping' or 'crawl'"
            )),
        }
    }
}

impl fmt::Display for Scenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// All parameters of a run. SI units, named in the field.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Params {
    /// Space Station, the lower (Earth-side) mass.
    pub m1_kg: f64,
    /// g-laboratory.
    pub m2_kg: f64,
    /// End platform, the upper mass.
    pub m3_kg: f64,
    /// Axial stiffness E A of tether 1 (Eq. 27).
    pub ea1_n: f64,
    /// Axial stiffness E A of tether 2.
    pub ea2_n: f64,
    /// Altitude of the circular orbit of the C.M.
    pub altitude_m: f64,
    /// Station-keeping natural length of tether 1 (l_sk1).
    pub l_sk1_m: f64,
    /// Station-keeping natural length of tether 2 (l_sk2 = l_sk1 m1/m3 by design).
    pub l_sk2_m: f64,
    /// Longitudinal damper springs k_i (Eq. 39: EA/l_sk_i).
    pub damper_k1_n_per_m: f64,
    pub damper_k2_n_per_m: f64,
    /// Longitudinal damper dashpots b_i (Eq. 39, with the m3 misprint corrected).
    pub damper_b1_n_s_per_m: f64,
    pub damper_b2_n_s_per_m: f64,
    /// With dampers off the damper lengths stay zero (tether and reel only).
    pub dampers_on: bool,
    /// Libration/lateral gain K_theta of Eq. 37, per radian.
    pub k_theta_per_rad: f64,
    /// Deployment angle theta_c (Eq. 40).
    pub theta_c_deg: f64,
    /// Tether-1 length at the end of phase I (Eq. 44).
    pub l_e1_m: f64,
    /// Overshoot sigma of the deceleration target, l_f1 = l_sk1 + sigma (Eq. 44).
    pub sigma_m: f64,
    /// Duration Delta T of the transition (Eq. 43).
    pub transition_s: f64,
    /// Initial commanded lengths of the deployment (paper: 20 m, 200 m).
    pub l_i1_m: f64,
    pub l_i2_m: f64,
    /// Initial libration angle theta_I.
    pub theta_i_deg: f64,
    /// Initial lateral displacement eps_I of m2 along x_B.
    pub eps_i_m: f64,
    /// Initial separation rate of each tether as a fraction of the design rate alpha l_I.
    pub reel_speed_factor1: f64,
    pub reel_speed_factor2: f64,
    /// Station-keeping only: start from the equilibrium at the natural lengths, so that the
    /// law steps both reels at t = 0 (MODEL.md, "unmatched start").
    pub unmatched_start: bool,
    /// Settling tolerances (MODEL.md, "Settling").
    pub settle_theta_deg: f64,
    pub settle_eps_m: f64,
    pub settle_length_frac: f64,
    /// Window at the end of the run over which residual micro-g is measured.
    pub accel_window_s: f64,
    /// Spacing of the residual micro-g samples in that window: the Nyquist frequency of its
    /// spectrum is 1/(2 dt) (MODEL.md, "Micro-g in frequency bands").
    pub accel_sample_dt_s: f64,
    /// Gravity: Hill's equations (false, the paper) or exact inverse-square gravity in the
    /// frame of a Keplerian reference orbit (MODEL.md, "Exact gravity and the reference orbit").
    pub exact_gravity: bool,
    /// Eccentricity of the reference orbit, whose semi-major axis is R_E + altitude.
    pub eccentricity: f64,
    /// True anomaly of the reference orbit at t = 0.
    pub true_anomaly_i_deg: f64,
    /// Air drag on the three bodies (MODEL.md, "Air drag").
    pub drag: bool,
    /// The atmosphere: the Harris-Priester table (true) or the exponential model (false).
    pub harris_priester: bool,
    /// The Harris-Priester table's maximum column (true) or its minimum (false).
    pub hp_maximum: bool,
    /// Exponential model: density at `rho_ref_altitude_m`, and the scale height (by default
    /// Vallado's exponential atmosphere at 500 km).
    pub rho_ref_kg_m3: f64,
    pub rho_ref_altitude_m: f64,
    pub scale_height_m: f64,
    /// Multiplies the model's density (campaigns disperse it log-normally).
    pub density_factor: f64,
    /// The air turns with the Earth, at omega_E cos i about the orbit normal.
    pub corotating_air: bool,
    pub inclination_deg: f64,
    /// Drag coefficient C_D and reference area A of each body.
    pub drag_cd1: f64,
    pub drag_cd2: f64,
    pub drag_cd3: f64,
    pub drag_area1_m2: f64,
    pub drag_area2_m2: f64,
    pub drag_area3_m2: f64,
    /// The Station thrusts against the whole system's drag, so that its C.M. feels none.
    pub drag_makeup: bool,
    /// A reboost burn on the Station (MODEL.md, "Station disturbances"): thrust (0: none),
    /// start, duration, and direction in the orbital plane from the flight direction toward
    /// nadir.
    pub reboost_thrust_n: f64,
    pub reboost_start_s: f64,
    pub reboost_duration_s: f64,
    pub reboost_direction_deg: f64,
    /// An impulse on the Station, a docking (0: none): its size, time and direction.
    pub docking_impulse_n_s: f64,
    pub docking_time_s: f64,
    pub docking_direction_deg: f64,
    /// Random forcing on the Station, crew activity (0: none): its one-sided PSD in each
    /// in-plane component, flat over [f_lo, f_hi), drawn per case from the case's seed.
    pub station_psd_n2_per_hz: f64,
    pub station_psd_f_lo_hz: f64,
    pub station_psd_f_hi_hz: f64,
    /// The crawler, its accelerometer and its g-control (MODEL.md, "The crawler").
    #[serde(flatten)]
    pub crawler: CrawlerParams,
}

/// The parameters of the crawler: like the environment's, a resolved campaign writes them only
/// when they differ from their defaults.
pub const CRAWLER: [&str; 23] = [
    "trim",
    "trim_window_s",
    "trim_settle_s",
    "trim_dead_band_g",
    "trim_max_moves",
    "crawl_speed_m_s",
    "crawl_accel_m_s2",
    "crawl_ramp_min_s",
    "crawl_margin_m",
    "accel_rate_hz",
    "accel_bias_g",
    "accel_scale_error",
    "accel_noise_g_rt_hz",
    "accel_bias_walk_g_rt_s",
    "profile1_start_s",
    "profile1_level_g",
    "profile1_hold_s",
    "profile2_start_s",
    "profile2_level_g",
    "profile2_hold_s",
    "profile3_start_s",
    "profile3_level_g",
    "profile3_hold_s",
];

/// The parameters of the crawler, its accelerometer and its g-control (MODEL.md, "The
/// crawler"). Off by default (`trim = 0`); the crawl scenario turns them on.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CrawlerParams {
    /// The g-control: trimming the lab to the point where its steady along-tether
    /// acceleration vanishes, and the variable-g profile.
    pub trim: bool,
    /// Each check averages the accelerometer over this window, which starts this settling
    /// time after the crawler stops.
    pub trim_window_s: f64,
    pub trim_settle_s: f64,
    /// No move while the averaged error is within the dead band.
    pub trim_dead_band_g: f64,
    /// Most closed-loop moves per target.
    pub trim_max_moves: f64,
    /// The crawler's top speed, peak acceleration, shortest ramp and its margin from either
    /// end.
    pub crawl_speed_m_s: f64,
    pub crawl_accel_m_s2: f64,
    pub crawl_ramp_min_s: f64,
    pub crawl_margin_m: f64,
    /// The lab's accelerometer: sample rate, along-tether bias, scale-factor error, white
    /// noise density and the random walk of the bias.
    pub accel_rate_hz: f64,
    pub accel_bias_g: f64,
    pub accel_scale_error: f64,
    pub accel_noise_g_rt_hz: f64,
    pub accel_bias_walk_g_rt_s: f64,
    /// The variable-g profile: up to three excursions from micro-g, each a start time, a
    /// target along-tether acceleration and how long it is held once the crawler arrives
    /// (hold 0: no excursion).
    pub profile1_start_s: f64,
    pub profile1_level_g: f64,
    pub profile1_hold_s: f64,
    pub profile2_start_s: f64,
    pub profile2_level_g: f64,
    pub profile2_hold_s: f64,
    pub profile3_start_s: f64,
    pub profile3_level_g: f64,
    pub profile3_hold_s: f64,
}

/// One excursion of the variable-g profile: when the crawler heads for its level, the level
/// (the lab's along-tether acceleration, positive toward the Station) and how long it is held
/// once the crawler arrives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excursion {
    pub start_s: f64,
    pub level_g: f64,
    pub hold_s: f64,
}

impl CrawlerParams {
    /// The excursions asked for (hold > 0), in the order of their numbers.
    pub fn excursions(&self) -> Vec<Excursion> {
        let all = [
            (
                self.profile1_start_s,
                self.profile1_level_g,
                self.profile1_hold_s,
            ),
            (
                self.profile2_start_s,
                self.profile2_level_g,
                self.profile2_hold_s,
            ),
            (
                self.profile3_start_s,
                self.profile3_level_g,
                self.profile3_hold_s,
            ),
        ];
        all.into_iter()
            .filter(|&(_, _, hold_s)| hold_s > 0.0)
            .map(|(start_s, level_g, hold_s)| Excursion {
                start_s,
                level_g,
                hold_s,
            })
            .collect()
    }

    /// The defaults: no g-control, except in the crawl scenario, whose profile is micro-g,
    /// 1e-3 g held for an hour, micro-g again.
    pub fn nominal(scenario: Scenario) -> Self {
        let crawl = scenario == Scenario::Crawl;
        CrawlerParams {
            trim: crawl,
            trim_window_s: 600.0,
            trim_settle_s: 300.0,
            trim_dead_band_g: 1e-10,
            trim_max_moves: 10.0,
            crawl_speed_m_s: 0.5,
            crawl_accel_m_s2: 0.001,
            crawl_ramp_min_s: 300.0,
            crawl_margin_m: 100.0,
            accel_rate_hz: 0.1,
            accel_bias_g: 0.0,
            accel_scale_error: 0.0,
            accel_noise_g_rt_hz: 0.0,
            accel_bias_walk_g_rt_s: 0.0,
            profile1_start_s: if crawl { 2_000.0 } else { 0.0 },
            profile1_level_g: if crawl { 1e-3 } else { 0.0 },
            profile1_hold_s: if crawl { 3_600.0 } else { 0.0 },
            profile2_start_s: 0.0,
            profile2_level_g: 0.0,
            profile2_hold_s: 0.0,
            profile3_start_s: 0.0,
            profile3_level_g: 0.0,
            profile3_hold_s: 0.0,
        }
    }
}

/// The parameters of the environment: a resolved campaign writes them only when they differ
/// from their defaults, so that the campaigns written before them keep their hashes.
pub const ENVIRONMENT: [&str; 30] = [
    "exact_gravity",
    "eccentricity",
    "true_anomaly_i_deg",
    "drag",
    "harris_priester",
    "hp_maximum",
    "rho_ref_kg_m3",
    "rho_ref_altitude_m",
    "scale_height_m",
    "density_factor",
    "corotating_air",
    "inclination_deg",
    "drag_cd1",
    "drag_cd2",
    "drag_cd3",
    "drag_area1_m2",
    "drag_area2_m2",
    "drag_area3_m2",
    "drag_makeup",
    "reboost_thrust_n",
    "reboost_start_s",
    "reboost_duration_s",
    "reboost_direction_deg",
    "docking_impulse_n_s",
    "docking_time_s",
    "docking_direction_deg",
    "station_psd_n2_per_hz",
    "station_psd_f_lo_hz",
    "station_psd_f_hi_hz",
    "accel_sample_dt_s",
];

/// Damping ratio of the longitudinal dampers (paper, "Longitudinal Dampers").
pub const DAMPER_XI: f64 = 0.9;

impl Params {
    /// The paper's values for `scenario`, with derived design values computed.
    pub fn nominal(scenario: Scenario) -> Self {
        let m1_kg = 90_600.0;
        let m3_kg = 9_060.0;
        let ea_n: f64 = 61_645.0;
        let l_sk1_m = 909.0;
        let l_sk2_m = l_sk1_m * m1_kg / m3_kg;
        // Eq. 38: both tethers share one longitudinal frequency when m1 l_sk1 = m3 l_sk2.
        let omega_l = (ea_n / (l_sk1_m * m1_kg)).sqrt();
        let (theta_i_deg, eps_i_m) = match scenario {
            Scenario::Deployment => (30.0, 0.05),
            Scenario::Stationkeeping => (1.0, 0.10),
            Scenario::Crawl => (0.0, 0.0),
        };
        Params {
            m1_kg,
            m2_kg: 5_000.0,
            m3_kg,
            ea1_n: ea_n,
            ea2_n: ea_n,
            altitude_m: 500e3,
            l_sk1_m,
            l_sk2_m,
            damper_k1_n_per_m: ea_n / l_sk1_m,
            damper_k2_n_per_m: ea_n / l_sk2_m,
            damper_b1_n_s_per_m: 2.0 * DAMPER_XI * omega_l * m1_kg,
            damper_b2_n_s_per_m: 2.0 * DAMPER_XI * omega_l * m3_kg,
            dampers_on: true,
            k_theta_per_rad: 0.55,
            theta_c_deg: 30.0,
            l_e1_m: 500.0,
            sigma_m: 100.0,
            transition_s: 2_000.0,
            l_i1_m: 20.0,
            l_i2_m: 200.0,
            theta_i_deg,
            eps_i_m,
            reel_speed_factor1: 1.0,
            reel_speed_factor2: 1.0,
            unmatched_start: false,
            settle_theta_deg: 0.5,
            settle_eps_m: 0.01,
            settle_length_frac: 0.01,
            accel_window_s: 1_000.0,
            accel_sample_dt_s: 2.0,
            exact_gravity: false,
            eccentricity: 0.0,
            true_anomaly_i_deg: 0.0,
            drag: false,
            harris_priester: false,
            hp_maximum: false,
            rho_ref_kg_m3: 6.967e-13,
            rho_ref_altitude_m: 500e3,
            scale_height_m: 63_822.0,
            density_factor: 1.0,
            corotating_air: false,
            // Space Station Freedom's orbit.
            inclination_deg: 28.5,
            // Illustrative: C_D 2.2 for all; a Station of 1,000 m^2 with its arrays, a 20-m^2
            // laboratory, a 40-m^2 platform.
            drag_cd1: 2.2,
            drag_cd2: 2.2,
            drag_cd3: 2.2,
            drag_area1_m2: 1_000.0,
            drag_area2_m2: 20.0,
            drag_area3_m2: 40.0,
            drag_makeup: false,
            reboost_thrust_n: 0.0,
            reboost_start_s: 1_000.0,
            reboost_duration_s: 600.0,
            reboost_direction_deg: 0.0,
            docking_impulse_n_s: 0.0,
            docking_time_s: 1_000.0,
            docking_direction_deg: 0.0,
            // Crew activity spans ~0.01-10 Hz; 1 Hz is as fast as a campaign integrates cheaply.
            station_psd_n2_per_hz: 0.0,
            station_psd_f_lo_hz: 0.01,
            station_psd_f_hi_hz: 1.0,
            crawler: CrawlerParams::nominal(scenario),
        }
    }

    /// Radius of the circular orbit, or semi-major axis of the elliptic one, R_E + altitude.
    pub fn orbit_radius_m(&self) -> f64 {
        R_EARTH_M + self.altitude_m
    }

    /// Orbital rate Omega, rad/s (the mean motion of an elliptic orbit).
    pub fn omega_rad_s(&self) -> f64 {
        orbital_rate_rad_s(self.altitude_m)
    }

    pub fn total_mass_kg(&self) -> f64 {
        self.m1_kg + self.m2_kg + self.m3_kg
    }

    /// Longitudinal frequency of tether 1 at the station-keeping length, Eq. 38.
    pub fn omega_l_rad_s(&self) -> f64 {
        (self.ea1_n / (self.l_sk1_m * self.m1_kg)).sqrt()
    }

    /// Exponential deployment rate alpha = (3/4) Omega sin(2 theta_c), Eq. 40.
    pub fn alpha_per_s(&self) -> f64 {
        0.75 * self.omega_rad_s() * (2.0 * self.theta_c_deg.to_radians()).sin()
    }

    /// Final length of the deceleration, l_f1 = l_sk1 + sigma (Eq. 44).
    pub fn l_f1_m(&self) -> f64 {
        self.l_sk1_m + self.sigma_m
    }

    /// Deceleration rate beta = alpha / (l_f1/l_E1 - 1), Eq. 41 with l_E1 for l_T1.
    pub fn beta_per_s(&self) -> f64 {
        self.alpha_per_s() / (self.l_f1_m() / self.l_e1_m - 1.0)
    }

    /// End of phase I, t_E = ln(l_E1/l_I1)/alpha.
    pub fn decel_start_s(&self) -> f64 {
        (self.l_e1_m / self.l_i1_m).ln() / self.alpha_per_s()
    }
}
