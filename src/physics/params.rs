//! Every parameter by name: the table of units, meanings and physical ranges, reading and
//! setting by name, the checks between parameters, and the errors they give.

pub use super::nominal::{
    CrawlerParams, Excursion, Params, Scenario, CRAWLER, DAMPER_XI, ENVIRONMENT,
};
pub use super::param_spec::{shown, ParamError, ParamSpec, Range};
use super::param_table::PARAM_TABLE;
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
        if self.accel_sample_dt_s > self.accel_window_s / 8.0 {
            return invalid(format!(
                "accel_sample_dt_s = {} s must be at most accel_window_s / 8 = {} s (the \
                 residual micro-g window needs at least 8 samples for its spectrum)",
                shown(self.accel_sample_dt_s),
                shown(self.accel_window_s / 8.0)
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
        if self.station_psd_n2_per_hz > 0.0 && self.station_psd_f_lo_hz >= self.station_psd_f_hi_hz
        {
            return invalid(format!(
                "station_psd_f_lo_hz = {} must be below station_psd_f_hi_hz = {} (the random forcing's band)",
                self.station_psd_f_lo_hz, self.station_psd_f_hi_hz
            ));
        }
        self.orbit_problem()
            .or_else(|| self.crawler_problem())
            .map_or(Ok(()), invalid)
    }

    /// Why the crawler's settings cannot be run: a profile without the g-control, excursions
    /// out of order, a fractional number of moves.
    fn crawler_problem(&self) -> Option<String> {
        let c = &self.crawler;
        let excursions = c.excursions();
        if !c.trim && !excursions.is_empty() {
            return Some(
                "a variable-g profile (profileN_hold_s > 0) needs trim = 1: the g-control \
                 moves the crawler"
                    .into(),
            );
        }
        if excursions.windows(2).any(|w| w[1].start_s <= w[0].start_s) {
            return Some(
                "the profile's excursions must start in the order of their numbers \
                 (profile1_start_s < profile2_start_s < profile3_start_s)"
                    .into(),
            );
        }
        if c.trim_max_moves.fract() != 0.0 {
            return Some(format!(
                "trim_max_moves = {} must be a whole number",
                shown(c.trim_max_moves)
            ));
        }
        None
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
    fn a_micro_g_sample_spacing_over_an_eighth_of_the_window_is_refused() {
        let mut p = Params::nominal(Scenario::Stationkeeping);
        p.set("accel_sample_dt_s", 125.0).unwrap();
        assert_eq!(p.validate(), Ok(()));
        p.set("accel_sample_dt_s", 126.0).unwrap();
        let err = p.validate().unwrap_err().to_string();
        assert!(
            err.contains("accel_sample_dt_s = 126 s must be at most accel_window_s / 8 = 125 s"),
            "{err}"
        );
        assert!(p.set("accel_sample_dt_s", 0.0).is_err());
        assert!(p.set("accel_sample_dt_s", f64::INFINITY).is_err());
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
