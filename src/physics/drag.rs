//! Air drag on the three bodies (MODEL.md, "Air drag").
//!
//! Each body feels -1/2 rho B |v_r| v_r, with B = C_D A / m its ballistic coefficient and v_r
//! its velocity relative to the air. The air is at rest or turns with the Earth. The model is
//! planar: the air's velocity across the orbital plane (omega_E R sin i) is left out of v_r.

use super::atmosphere::{Atmosphere, HpColumn};
use super::constants::R_EARTH_M;
use super::orbit::OrbitPoint;
use super::params::Params;

/// Earth's rotation rate, rad/s (sidereal day).
pub const EARTH_RATE_RAD_S: f64 = 7.292_115e-5;

/// Drag on the bodies, and the Station's make-up thrust when it flies one.
#[derive(Debug, Clone, PartialEq)]
pub struct Drag {
    pub atmosphere: Atmosphere,
    /// Multiplies the model's density: the uncertainty campaigns disperse.
    pub density_factor: f64,
    /// The air's rotation rate about the orbit normal: omega_E cos i, or 0 for still air.
    pub air_rate_rad_s: f64,
    /// C_D A / m of each body, m^2/kg.
    pub ballistic_m2_kg: [f64; 3],
    /// The Station thrusts against the system's whole drag, so that the C.M. feels none.
    pub makeup: bool,
}

impl Drag {
    /// The drag `p` asks for, if any: ballistic coefficients C_D A / m from its masses.
    pub fn of(p: &Params) -> Option<Self> {
        if !p.drag {
            return None;
        }
        let atmosphere = if p.harris_priester {
            Atmosphere::HarrisPriester(if p.hp_maximum {
                HpColumn::Maximum
            } else {
                HpColumn::Minimum
            })
        } else {
            Atmosphere::Exponential {
                rho_ref_kg_m3: p.rho_ref_kg_m3,
                h_ref_m: p.rho_ref_altitude_m,
                scale_height_m: p.scale_height_m,
            }
        };
        let air_rate_rad_s = if p.corotating_air {
            EARTH_RATE_RAD_S * p.inclination_deg.to_radians().cos()
        } else {
            0.0
        };
        Some(Drag {
            atmosphere,
            density_factor: p.density_factor,
            air_rate_rad_s,
            ballistic_m2_kg: [
                p.drag_cd1 * p.drag_area1_m2 / p.m1_kg,
                p.drag_cd2 * p.drag_area2_m2 / p.m2_kg,
                p.drag_cd3 * p.drag_area3_m2 / p.m3_kg,
            ],
            makeup: p.drag_makeup,
        })
    }

    /// The drag acceleration of body `i` at frame position `r_m` = (x, z) moving at frame
    /// velocity `v_m_s`, in frame axes (x along the flight, z to nadir), the frame where the
    /// reference orbit `f` is; m/s^2.
    ///
    /// The inertial velocity in frame axes is (x' + nu' (r0 - z), z' + nu' x - r0'); the air
    /// turning at w_a moves at (w_a (r0 - z), w_a x).
    pub fn accel_m_s2(&self, i: usize, r_m: [f64; 2], v_m_s: [f64; 2], f: &OrbitPoint) -> [f64; 2] {
        let [x, z] = r_m;
        let radius_m = ((f.r_m - z) * (f.r_m - z) + x * x).sqrt();
        let rho = self.density_factor * self.atmosphere.density_kg_m3(radius_m - R_EARTH_M);
        let turn = f.nu_rate_rad_s - self.air_rate_rad_s;
        let v_r = [
            v_m_s[0] + turn * (f.r_m - z),
            v_m_s[1] + turn * x - f.r_rate_m_s,
        ];
        let speed = (v_r[0] * v_r[0] + v_r[1] * v_r[1]).sqrt();
        let k = -0.5 * rho * self.ballistic_m2_kg[i] * speed;
        [k * v_r[0], k * v_r[1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::orbit::Orbit;

    fn still_air() -> Drag {
        Drag {
            atmosphere: Atmosphere::Exponential {
                rho_ref_kg_m3: 1e-12,
                h_ref_m: 500e3,
                scale_height_m: 60e3,
            },
            density_factor: 1.0,
            air_rate_rad_s: 0.0,
            ballistic_m2_kg: [0.02, 0.01, 0.005],
            makeup: false,
        }
    }

    fn circular(r0_m: f64) -> OrbitPoint {
        Orbit::new(r0_m, 0.0, 0.0).circular()
    }

    #[test]
    fn a_body_at_the_origin_feels_the_drag_of_its_orbital_speed() {
        let r0 = R_EARTH_M + 500e3;
        let f = circular(r0);
        let drag = still_air();
        let v = f.nu_rate_rad_s * r0;
        let a = drag.accel_m_s2(0, [0.0, 0.0], [0.0, 0.0], &f);
        let want = -0.5 * 1e-12 * 0.02 * v * v;
        assert!((a[0] / want - 1.0).abs() < 1e-14, "{a:?} {want}");
        assert_eq!(a[1], 0.0);
        // Twice the density factor, twice the drag; a body with half the B, half.
        let doubled = Drag {
            density_factor: 2.0,
            ..still_air()
        };
        assert_eq!(doubled.accel_m_s2(0, [0.0; 2], [0.0; 2], &f)[0], 2.0 * a[0]);
        assert_eq!(drag.accel_m_s2(1, [0.0; 2], [0.0; 2], &f)[0], 0.5 * a[0]);
    }

    #[test]
    fn air_turning_with_the_frame_exerts_no_drag_on_a_body_at_rest_in_it() {
        let f = circular(R_EARTH_M + 500e3);
        let drag = Drag {
            air_rate_rad_s: f.nu_rate_rad_s,
            ..still_air()
        };
        assert_eq!(drag.accel_m_s2(2, [30.0, -900.0], [0.0; 2], &f), [0.0, 0.0]);
        // An Earth turning with a prograde orbit lowers the relative speed, 1 - w_E/n.
        let corotating = Drag {
            air_rate_rad_s: EARTH_RATE_RAD_S,
            ..still_air()
        };
        let ratio = corotating.accel_m_s2(0, [0.0; 2], [0.0; 2], &f)[0]
            / still_air().accel_m_s2(0, [0.0; 2], [0.0; 2], &f)[0];
        let want = (1.0 - EARTH_RATE_RAD_S / f.nu_rate_rad_s).powi(2);
        assert!((ratio - want).abs() < 1e-14);
    }

    #[test]
    fn a_body_above_the_origin_meets_thinner_air() {
        let f = circular(R_EARTH_M + 500e3);
        let drag = still_air();
        // 9 km up (z < 0 is away from the Earth): density e^(-9/60) lower, speed 9 km * nu'
        // higher in the inertial frame.
        let up = drag.accel_m_s2(0, [0.0, -9e3], [0.0; 2], &f)[0];
        let here = drag.accel_m_s2(0, [0.0; 2], [0.0; 2], &f)[0];
        let r0 = f.r_m;
        let want = (-9.0_f64 / 60.0).exp() * ((r0 + 9e3) / r0).powi(2);
        assert!((up / here / want - 1.0).abs() < 1e-12);
    }
}
