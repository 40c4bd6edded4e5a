//! The table of every parameter by name: unit, range, meaning and accessors (`tethermc
//! params` prints it).

use super::param_spec::{ParamSpec, Range};

fn flag(v: f64) -> bool {
    v != 0.0
}

fn flag_value(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

macro_rules! param {
    ($name:ident, $unit:expr, $range:expr, $doc:expr) => {
        param!(@at [$name] $name, $unit, $range, $doc)
    };
    (@at [$($field:ident).+] $name:ident, $unit:expr, $range:expr, $doc:expr) => {
        ParamSpec {
            name: stringify!($name),
            unit: $unit,
            doc: $doc,
            range: $range,
            get: |p| p.$($field).+,
            set: |p, v| p.$($field).+ = v,
        }
    };
}

macro_rules! flag_param {
    ($name:ident, $doc:expr) => {
        ParamSpec {
            name: stringify!($name),
            unit: "flag",
            doc: $doc,
            range: Range::Flag,
            get: |p| flag_value(p.$name),
            set: |p, v| p.$name = flag(v),
        }
    };
}

/// A parameter of [`super::nominal::CrawlerParams`].
macro_rules! crawler_param {
    ($name:ident, $($rest:tt)*) => {
        param!(@at [crawler.$name] $name, $($rest)*)
    };
}

pub(super) static PARAM_TABLE: &[ParamSpec] = &[
    param!(
        m1_kg,
        "kg",
        Range::Positive,
        "Space Station mass (lower, Earth side)"
    ),
    param!(m2_kg, "kg", Range::Positive, "g-laboratory mass"),
    param!(m3_kg, "kg", Range::Positive, "end platform mass (upper)"),
    ParamSpec {
        name: "ea_n",
        unit: "N",
        doc: "axial stiffness EA of both tethers (reads tether 1)",
        range: Range::Positive,
        get: |p| p.ea1_n,
        set: |p, v| {
            p.ea1_n = v;
            p.ea2_n = v;
        },
    },
    param!(
        ea1_n,
        "N",
        Range::Positive,
        "axial stiffness EA of tether 1"
    ),
    param!(
        ea2_n,
        "N",
        Range::Positive,
        "axial stiffness EA of tether 2"
    ),
    param!(
        altitude_m,
        "m",
        Range::Positive,
        "altitude of the circular orbit (elliptic: semi-major axis - R_E)"
    ),
    flag_param!(
        exact_gravity,
        "gravity: 0 Hill's equations (the paper), 1 exact inverse-square in the reference orbit's frame"
    ),
    param!(
        eccentricity,
        "-",
        Range::NonNegative,
        "eccentricity of the reference orbit (> 0 needs exact_gravity)"
    ),
    param!(
        true_anomaly_i_deg,
        "deg",
        Range::Finite,
        "true anomaly of the reference orbit at t = 0"
    ),
    flag_param!(
        drag,
        "air drag on the three bodies (MODEL.md, \"Air drag\")"
    ),
    flag_param!(
        harris_priester,
        "atmosphere: 0 exponential (rho_ref_kg_m3, scale_height_m), 1 the Harris-Priester table"
    ),
    flag_param!(
        hp_maximum,
        "Harris-Priester: 1 its maximum column (the diurnal bulge's apex), 0 its minimum"
    ),
    param!(
        rho_ref_kg_m3,
        "kg/m^3",
        Range::Positive,
        "exponential atmosphere: density at rho_ref_altitude_m"
    ),
    param!(
        rho_ref_altitude_m,
        "m",
        Range::Finite,
        "exponential atmosphere: altitude of rho_ref_kg_m3"
    ),
    param!(
        scale_height_m,
        "m",
        Range::Positive,
        "exponential atmosphere: scale height"
    ),
    param!(
        density_factor,
        "-",
        Range::NonNegative,
        "factor on the atmosphere's density (disperse it log-normally)"
    ),
    flag_param!(
        corotating_air,
        "the air turns with the Earth (omega_E cos i about the orbit normal); 0: still air"
    ),
    param!(
        inclination_deg,
        "deg",
        Range::Finite,
        "orbit inclination, for the co-rotating air"
    ),
    param!(drag_cd1, "-", Range::NonNegative, "drag coefficient of the Station"),
    param!(drag_cd2, "-", Range::NonNegative, "drag coefficient of the g-laboratory"),
    param!(drag_cd3, "-", Range::NonNegative, "drag coefficient of the end platform"),
    param!(
        drag_area1_m2,
        "m^2",
        Range::NonNegative,
        "drag reference area of the Station"
    ),
    param!(
        drag_area2_m2,
        "m^2",
        Range::NonNegative,
        "drag reference area of the g-laboratory"
    ),
    param!(
        drag_area3_m2,
        "m^2",
        Range::NonNegative,
        "drag reference area of the end platform"
    ),
    flag_param!(
        drag_makeup,
        "the Station thrusts against the whole system's drag (its C.M. then feels none)"
    ),
    param!(
        reboost_thrust_n,
        "N",
        Range::NonNegative,
        "reboost burn on the Station: thrust (0: no burn)"
    ),
    param!(
        reboost_start_s,
        "s",
        Range::NonNegative,
        "reboost burn: start"
    ),
    param!(
        reboost_duration_s,
        "s",
        Range::Positive,
        "reboost burn: duration"
    ),
    param!(
        reboost_direction_deg,
        "deg",
        Range::Finite,
        "reboost burn: direction in the orbital plane, 0 along the flight, 90 to nadir"
    ),
    param!(
        docking_impulse_n_s,
        "N s",
        Range::NonNegative,
        "impulse on the Station, a docking (0: none)"
    ),
    param!(
        docking_time_s,
        "s",
        Range::Positive,
        "docking impulse: time"
    ),
    param!(
        docking_direction_deg,
        "deg",
        Range::Finite,
        "docking impulse: direction, as reboost_direction_deg"
    ),
    param!(
        station_psd_n2_per_hz,
        "N^2/Hz",
        Range::NonNegative,
        "random forcing on the Station (crew activity): one-sided PSD of each in-plane component (0: none)"
    ),
    param!(
        station_psd_f_lo_hz,
        "Hz",
        Range::NonNegative,
        "random forcing: lowest frequency of its flat band"
    ),
    param!(
        station_psd_f_hi_hz,
        "Hz",
        Range::Positive,
        "random forcing: highest frequency of its flat band (the integrator resolves it)"
    ),
    param!(
        l_sk1_m,
        "m",
        Range::Positive,
        "station-keeping natural length of tether 1"
    ),
    param!(
        l_sk2_m,
        "m",
        Range::Positive,
        "station-keeping natural length of tether 2"
    ),
    param!(
        damper_k1_n_per_m,
        "N/m",
        Range::Positive,
        "damper 1 spring k1 (Eq. 39)"
    ),
    param!(
        damper_k2_n_per_m,
        "N/m",
        Range::Positive,
        "damper 2 spring k2 (Eq. 39)"
    ),
    param!(
        damper_b1_n_s_per_m,
        "N s/m",
        Range::Positive,
        "damper 1 dashpot b1 (Eq. 39)"
    ),
    param!(
        damper_b2_n_s_per_m,
        "N s/m",
        Range::Positive,
        "damper 2 dashpot b2 (Eq. 39, m3 not m2)"
    ),
    flag_param!(
        dampers_on,
        "longitudinal dampers fitted (0: damper lengths stay zero)"
    ),
    param!(
        k_theta_per_rad,
        "1/rad",
        Range::Finite,
        "libration/lateral gain K_theta (Eq. 37)"
    ),
    param!(
        theta_c_deg,
        "deg",
        Range::Open(0.0, 45.0),
        "deployment angle theta_c (Eq. 40)"
    ),
    param!(
        l_e1_m,
        "m",
        Range::Positive,
        "tether 1 length ending phase I (Eq. 44)"
    ),
    param!(
        sigma_m,
        "m",
        Range::Positive,
        "deceleration overshoot, l_f1 = l_sk1 + sigma (Eq. 44)"
    ),
    param!(
        transition_s,
        "s",
        Range::Positive,
        "transition duration Delta T (Eq. 43)"
    ),
    param!(
        l_i1_m,
        "m",
        Range::Positive,
        "initial commanded length of tether 1 (deployment)"
    ),
    param!(
        l_i2_m,
        "m",
        Range::Positive,
        "initial commanded length of tether 2 (deployment)"
    ),
    param!(
        theta_i_deg,
        "deg",
        Range::Open(-60.0, 60.0),
        "initial libration angle"
    ),
    param!(
        eps_i_m,
        "m",
        Range::Finite,
        "initial lateral displacement of m2"
    ),
    ParamSpec {
        name: "reel_speed_factor",
        unit: "-",
        doc: "initial separation rate of both tethers / design rate alpha l_I (reads tether 1)",
        range: Range::NonNegative,
        get: |p| p.reel_speed_factor1,
        set: |p, v| {
            p.reel_speed_factor1 = v;
            p.reel_speed_factor2 = v;
        },
    },
    param!(
        reel_speed_factor1,
        "-",
        Range::NonNegative,
        "initial rate of tether 1 / alpha l_I1 (deployment)"
    ),
    param!(
        reel_speed_factor2,
        "-",
        Range::NonNegative,
        "initial rate of tether 2 / alpha l_I2 (deployment)"
    ),
    flag_param!(
        unmatched_start,
        "station-keeping: start at the natural-length equilibrium (reels step at t = 0)"
    ),
    param!(
        settle_theta_deg,
        "deg",
        Range::Positive,
        "settling tolerance on |theta|"
    ),
    param!(
        settle_eps_m,
        "m",
        Range::Positive,
        "settling tolerance on |eps|"
    ),
    param!(
        settle_length_frac,
        "-",
        Range::Positive,
        "settling tolerance on |l1 - l1_eq|/l1_eq"
    ),
    param!(
        accel_window_s,
        "s",
        Range::Positive,
        "window at the end of the run for residual micro-g"
    ),
    param!(
        accel_sample_dt_s,
        "s",
        Range::Positive,
        "spacing of the residual micro-g samples (Nyquist 1/(2 dt)); at most accel_window_s / 8"
    ),
    ParamSpec {
        name: "trim",
        unit: "flag",
        doc: "crawler: g-nulling trim on the accelerometer, and the variable-g profile",
        range: Range::Flag,
        get: |p| flag_value(p.crawler.trim),
        set: |p, v| p.crawler.trim = flag(v),
    },
    crawler_param!(
        trim_window_s,
        "s",
        Range::Positive,
        "trim: each check averages the accelerometer over this window"
    ),
    crawler_param!(
        trim_settle_s,
        "s",
        Range::NonNegative,
        "trim: wait after the crawler stops before a window starts"
    ),
    crawler_param!(
        trim_dead_band_g,
        "g",
        Range::NonNegative,
        "trim: no move while the averaged error is within it"
    ),
    crawler_param!(
        trim_max_moves,
        "-",
        Range::NonNegative,
        "trim: most closed-loop moves per target (a whole number)"
    ),
    crawler_param!(crawl_speed_m_s, "m/s", Range::Positive, "crawler: top speed"),
    crawler_param!(
        crawl_accel_m_s2,
        "m/s^2",
        Range::Positive,
        "crawler: peak acceleration (its ramps are raised cosines)"
    ),
    crawler_param!(
        crawl_ramp_min_s,
        "s",
        Range::NonNegative,
        "crawler: shortest ramp of speed, so that short moves do not ring the lab"
    ),
    crawler_param!(
        crawl_margin_m,
        "m",
        Range::Positive,
        "crawler: least commanded length left on either side of the lab"
    ),
    crawler_param!(
        accel_rate_hz,
        "Hz",
        Range::Positive,
        "accelerometer: sample rate"
    ),
    crawler_param!(
        accel_bias_g,
        "g",
        Range::Finite,
        "accelerometer: bias on the along-tether axis (toward the Station)"
    ),
    crawler_param!(
        accel_scale_error,
        "-",
        Range::Open(-1.0, 1.0),
        "accelerometer: scale-factor error (reading = (1 + it) truth + ...)"
    ),
    crawler_param!(
        accel_noise_g_rt_hz,
        "g/sqrt(Hz)",
        Range::NonNegative,
        "accelerometer: white noise density on each axis"
    ),
    crawler_param!(
        accel_bias_walk_g_rt_s,
        "g/sqrt(s)",
        Range::NonNegative,
        "accelerometer: random walk of the along-tether bias"
    ),
    crawler_param!(
        profile1_start_s,
        "s",
        Range::NonNegative,
        "variable-g excursion 1: when the crawler heads for its level"
    ),
    crawler_param!(
        profile1_level_g,
        "g",
        Range::Finite,
        "variable-g excursion 1: target along-tether acceleration (> 0: lab above the orbit centre)"
    ),
    crawler_param!(
        profile1_hold_s,
        "s",
        Range::NonNegative,
        "variable-g excursion 1: held this long once the crawler arrives (0: no excursion)"
    ),
    crawler_param!(
        profile2_start_s,
        "s",
        Range::NonNegative,
        "variable-g excursion 2: when the crawler heads for its level"
    ),
    crawler_param!(
        profile2_level_g,
        "g",
        Range::Finite,
        "variable-g excursion 2: target along-tether acceleration (> 0: lab above the orbit centre)"
    ),
    crawler_param!(
        profile2_hold_s,
        "s",
        Range::NonNegative,
        "variable-g excursion 2: held this long once the crawler arrives (0: no excursion)"
    ),
    crawler_param!(
        profile3_start_s,
        "s",
        Range::NonNegative,
        "variable-g excursion 3: when the crawler heads for its level"
    ),
    crawler_param!(
        profile3_level_g,
        "g",
        Range::Finite,
        "variable-g excursion 3: target along-tether acceleration (> 0: lab above the orbit centre)"
    ),
    crawler_param!(
        profile3_hold_s,
        "s",
        Range::NonNegative,
        "variable-g excursion 3: held this long once the crawler arrives (0: no excursion)"
    ),
];
