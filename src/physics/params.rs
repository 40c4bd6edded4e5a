//! Every parameter by name: the table of units, meanings and physical ranges, reading and
//! setting by name, the checks between parameters, and the errors they give.

pub use super::nominal::{Params, Scenario, DAMPER_XI, ENVIRONMENT};
use crate::suggest::closest;

impl Params {
    /// Every parameter by name, for `--set`, `tethermc params` and campaign dispersions.
    pub fn table() -> &'static [ParamSpec] {
        PARAM_TABLE
    }

    /// The value of the parameter `name` (flags read 0 or 1).
    pub fn get(&self, name: &str) -> Result<f64, ParamError> {
        let spec = find_spec(name)?;
        Ok((spec.get)(self))
    }

    /// Sets the parameter `name`; the value is checked against the parameter's physical range.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ParamError> {
        let spec = find_spec(name)?;
        spec.check(value)?;
        (spec.set)(self, value);
        Ok(())
    }

    /// Sets the flag `name` (a parameter whose range is 0 or 1) on or off.
    pub fn set_flag(&mut self, name: &str, on: bool) -> Result<(), ParamError> {
        let spec = find_spec(name)?;
        if spec.range != Range::Flag {
            return Err(ParamError::NotAFlag {
                name: name.to_string(),
                unit: spec.unit,
            });
        }
        (spec.set)(self, if on { 1.0 } else { 0.0 });
        Ok(())
    }

    /// Checks relations between parameters that no single range can express.
    pub fn validate(&self) -> Result<(), ParamError> {
        for spec in PARAM_TABLE {
            spec.check((spec.get)(self))?;
        }
        let invalid = |what: String| Err(ParamError::Inconsistent(what));
        if self.l_e1_m <= self.l_i1_m {
            return invalid(format!(
                "l_e1_m = {} must exceed l_i1_m = {} (phase I must pay out)",
                self.l_e1_m, self.l_i1_m
            ));
        }
        if self.l_f1_m() <= self.l_e1_m {
            return invalid(format!(
                "l_sk1_m + sigma_m = {} must exceed l_e1_m = {} (Eq. 41 needs l_f1 > l_E1)",
                self.l_f1_m(),
                self.l_e1_m
            ));
        }
        let orbit_radius_m = self.orbit_radius_m();
        let longest_m =
            self.l_sk1_m + self.l_sk2_m + self.sigma_m * (1.0 + self.l_sk2_m / self.l_sk1_m);
        if longest_m >= 0.1 * orbit_radius_m {
            return invalid(format!(
                "tethers of {longest_m:.0} m are too long for Hill's equations at an orbit radius of {orbit_radius_m:.0} m"
            ));
        }
        self.orbit_problem().map_or(Ok(()), invalid)
    }

    /// Why the reference orbit cannot be flown: an eccentric orbit under Hill's equations
    /// (their linearised elliptic form, Tschauner-Hempel, is not implemented), or a perigee
    /// below the Earth's surface.
    fn orbit_problem(&self) -> Option<String> {
        let e = self.eccentricity;
        if e > 0.0 && !self.exact_gravity {
            return Some(format!(
                "eccentricity = {e} needs exact_gravity = 1: Hill's equations hold on a circular \
                 orbit only (their elliptic form, Tschauner-Hempel, is not implemented)"
            ));
        }
        let a = self.orbit_radius_m();
        let perigee_m = a * (1.0 - e);
        if perigee_m <= super::constants::R_EARTH_M {
            return Some(format!(
                "eccentricity = {e} puts the perigee at {perigee_m:.0} m from the Earth's centre, \
                 below its surface (semi-major axis {a:.0} m from altitude_m)"
            ));
        }
        None
    }
}

/// Allowed range of a parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// Strictly positive.
    Positive,
    /// Zero or more.
    NonNegative,
    /// Any finite number.
    Finite,
    /// 0 or 1.
    Flag,
    /// Strictly between the two values.
    Open(f64, f64),
}

impl Range {
    fn admits(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Range::Positive => v > 0.0,
                Range::NonNegative => v >= 0.0,
                Range::Finite => true,
                Range::Flag => v == 0.0 || v == 1.0,
                Range::Open(lo, hi) => v > lo && v < hi,
            }
    }

    /// Whether some value of the closed interval [lo, hi] lies in the range.
    pub fn meets(self, lo: f64, hi: f64) -> bool {
        lo <= hi
            && match self {
                Range::Positive => hi > 0.0,
                Range::NonNegative => hi >= 0.0,
                Range::Finite => true,
                Range::Flag => lo <= 1.0 && hi >= 0.0,
                Range::Open(a, b) => lo < b && hi > a,
            }
    }

    pub fn describe(self) -> String {
        match self {
            Range::Positive => "> 0".into(),
            Range::NonNegative => ">= 0".into(),
            Range::Finite => "finite".into(),
            Range::Flag => "0 or 1".into(),
            Range::Open(lo, hi) => format!("in ({lo}, {hi})"),
        }
    }
}

/// One settable parameter: its name, unit, meaning, range and accessors.
pub struct ParamSpec {
    pub name: &'static str,
    pub unit: &'static str,
    pub doc: &'static str,
    pub range: Range,
    pub get: fn(&Params) -> f64,
    pub set: fn(&mut Params, f64),
}

impl ParamSpec {
    /// Names that write the same field: setting one changes what the other reads (`ea_n` and
    /// `ea1_n`, `reel_speed_factor` and `reel_speed_factor2`).
    pub fn overlaps(&self, other: &ParamSpec) -> bool {
        self.name != other.name && (self.moves(other) || other.moves(self))
    }

    /// A name that sets several parameters at once (`ea_n`, `reel_speed_factor`).
    pub fn is_alias(&self) -> bool {
        Params::table()
            .iter()
            .filter(|other| other.name != self.name && self.moves(other))
            .count()
            >= 2
    }

    /// Whether setting this parameter (on the nominal deployment) changes what `other` reads.
    fn moves(&self, other: &ParamSpec) -> bool {
        let p = Params::nominal(Scenario::Deployment);
        let mut q = p.clone();
        (self.set)(&mut q, self.probe_value(&p));
        (other.get)(&q) != (other.get)(&p)
    }

    /// A value different from the one `p` has, within the parameter's range.
    fn probe_value(&self, p: &Params) -> f64 {
        let v = (self.get)(p);
        match self.range {
            Range::Flag => 1.0 - v,
            Range::Open(lo, hi) => 0.5 * (v + if v < 0.5 * (lo + hi) { hi } else { lo }),
            _ => v * 1.5 + 1.0,
        }
    }

    fn check(&self, value: f64) -> Result<(), ParamError> {
        if self.range.admits(value) {
            Ok(())
        } else {
            Err(ParamError::OutOfRange {
                name: self.name.to_string(),
                value,
                range: self.range.describe(),
            })
        }
    }
}

/// A value as a person writes it: plain, or in exponent form when it is huge or tiny (1e308
/// rather than 309 digits).
pub fn shown(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-6..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error(
        "unknown parameter '{name}'{}; valid parameters: {valid}",
        meant.map_or(String::new(), |m| format!(" (did you mean {m}?)"))
    )]
    Unknown {
        name: String,
        /// The parameter the name most likely means ([`likely_meant`]).
        meant: Option<&'static str>,
        valid: String,
    },
    #[error("parameter {name} = {} is not physical: it must be {range}", shown(*value))]
    OutOfRange {
        name: String,
        value: f64,
        range: String,
    },
    #[error("inconsistent parameters: {0}")]
    Inconsistent(String),
    #[error("true/false is for flags; {name} takes a number ({unit})")]
    NotAFlag { name: String, unit: &'static str },
}

fn find_spec(name: &str) -> Result<&'static ParamSpec, ParamError> {
    PARAM_TABLE
        .iter()
        .find(|s| s.name == name)
        .ok_or_else(|| unknown(name))
}

/// The error for a name that is no parameter: what it most likely means, and every name.
pub fn unknown(name: &str) -> ParamError {
    ParamError::Unknown {
        name: name.to_string(),
        meant: likely_meant(name),
        valid: PARAM_TABLE
            .iter()
            .map(|s| s.name)
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// The parameter a mistyped `name` most likely means, by the rule of [`closest`].
///
/// `m3` gives `m3_kg`, `K_theta` gives `k_theta_per_rad`, `m1kg` gives `m1_kg`, `ea_kg`
/// gives `ea_n`; `mass1` gives `None`.
pub fn likely_meant(name: &str) -> Option<&'static str> {
    closest(name, PARAM_TABLE.iter().map(|s| s.name))
}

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
        ParamSpec {
            name: stringify!($name),
            unit: $unit,
            doc: $doc,
            range: $range,
            get: |p| p.$name,
            set: |p, v| p.$name = v,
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

static PARAM_TABLE: &[ParamSpec] = &[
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
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::nominal::DEPLOYMENT_ONLY;

    #[test]
    fn a_mistyped_name_finds_what_it_means() {
        for (typed, meant) in [
            ("m3", Some("m3_kg")),
            ("K_theta", Some("k_theta_per_rad")),
            ("m1kg", Some("m1_kg")),
            ("ea_kg", Some("ea_n")),
            ("theta_i", Some("theta_i_deg")),
            ("mass1", None),
            ("foo", None),
            // Begins several: no guess.
            ("m", None),
        ] {
            assert_eq!(likely_meant(typed), meant, "{typed}");
        }
        let shown = unknown("m3").to_string();
        assert!(
            shown.starts_with(
                "unknown parameter 'm3' (did you mean m3_kg?); valid parameters: m1_kg, "
            ),
            "{shown}"
        );
    }

    #[test]
    fn out_of_range_values_read_as_written() {
        let said = |value: f64| {
            ParamError::OutOfRange {
                name: "m2_kg".into(),
                value,
                range: "> 0".into(),
            }
            .to_string()
        };
        assert_eq!(
            said(-1.0),
            "parameter m2_kg = -1 is not physical: it must be > 0"
        );
        assert_eq!(
            said(-1.6e23),
            "parameter m2_kg = -1.6e23 is not physical: it must be > 0"
        );
        assert_eq!(
            said(-2.5e-9),
            "parameter m2_kg = -2.5e-9 is not physical: it must be > 0"
        );
    }

    #[test]
    fn derived_values_match_the_paper() {
        let p = Params::nominal(Scenario::Deployment);
        assert!((p.omega_rad_s() - 1.10678e-3).abs() < 1e-8);
        assert!((2.0 * std::f64::consts::PI / p.omega_rad_s() - 5677.0).abs() < 1.0);
        assert!((p.omega_l_rad_s() - 2.736e-2).abs() < 1e-5);
        assert!((p.damper_k1_n_per_m - 67.816).abs() < 1e-3);
        assert!((p.damper_k2_n_per_m - 6.7816).abs() < 1e-4);
        assert!((p.damper_b1_n_s_per_m - 4461.7).abs() < 0.1);
        assert!((p.damper_b2_n_s_per_m - 446.17).abs() < 0.01);
        assert!((p.alpha_per_s() - 7.189e-4).abs() < 1e-7);
        assert!((p.decel_start_s() - 4478.0).abs() < 1.0);
        assert_eq!(p.l_sk2_m, 9090.0);
    }

    #[test]
    fn set_rejects_unknown_and_unphysical_values() {
        let mut p = Params::nominal(Scenario::Stationkeeping);
        let err = p.set("m4_kg", 1.0).unwrap_err();
        assert!(err.to_string().contains("m1_kg"), "{err}");
        assert!(matches!(
            p.set("m1_kg", 0.0),
            Err(ParamError::OutOfRange { .. })
        ));
        assert!(matches!(
            p.set("ea_n", -5.0),
            Err(ParamError::OutOfRange { .. })
        ));
        assert!(matches!(
            p.set("dampers_on", 0.5),
            Err(ParamError::OutOfRange { .. })
        ));
        p.set("ea_n", 1000.0).unwrap();
        assert_eq!((p.ea1_n, p.ea2_n), (1000.0, 1000.0));
        assert_eq!(p.get("dampers_on").unwrap(), 1.0);
    }

    /// What `Scenario::uses` calls unused changes nothing in a run of the scenario, to the
    /// last bit of every metric.
    #[test]
    fn parameters_a_scenario_does_not_use_change_nothing_in_it() {
        use crate::physics::recorder::NullRecorder;
        use crate::physics::sim::{simulate, SimOptions};
        for name in DEPLOYMENT_ONLY {
            assert!(find_spec(name).is_ok(), "{name}");
        }
        for scenario in [Scenario::Stationkeeping, Scenario::Deployment] {
            let run = |p: &Params| {
                simulate(
                    p,
                    scenario,
                    &SimOptions::for_scenario(scenario),
                    &mut NullRecorder,
                )
                .unwrap()
                .metrics
            };
            let nominal = Params::nominal(scenario);
            let reference = run(&nominal);
            let unused: Vec<_> = Params::table()
                .iter()
                .filter(|s| !scenario.uses(s.name))
                .collect();
            assert!(!unused.is_empty());
            for spec in unused {
                let v = (spec.get)(&nominal);
                let moved = match spec.range {
                    Range::Flag => 1.0 - v,
                    _ => v * 1.01,
                };
                let mut p = nominal.clone();
                p.set(spec.name, moved).unwrap();
                assert_eq!(run(&p), reference, "{} in {}", spec.name, scenario.name());
            }
        }
    }

    #[test]
    fn table_names_are_unique_and_round_trip() {
        let mut p = Params::nominal(Scenario::Deployment);
        let mut names: Vec<_> = Params::table().iter().map(|s| s.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), Params::table().len());
        for spec in Params::table() {
            let v = (spec.get)(&p);
            p.set(spec.name, v).unwrap();
            assert_eq!(p.get(spec.name).unwrap(), v, "{}", spec.name);
        }
    }
}
