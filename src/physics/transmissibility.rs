//! How much of a force on the Station reaches the g-laboratory: the transmissibility of the
//! tether chain in closed form, the check of the paper's claim of isolation above 0.1 Hz
//! (MODEL.md, "Station disturbances").
//!
//! Along the tethers (radial, z) the chain m1 - tether 1 - m2 - tether 2 - m3 is linear: each
//! tether is a spring EA/l_c in series with its damper (a spring k and a dashpot b in
//! parallel, Eq. 29), so at angular frequency w it is the complex stiffness
//! k_t (k + i w b)/(k_t + k + i w b). Far above the orbital rate (f >> Omega/2 pi, 1.8e-4 Hz)
//! Hill's terms are negligible against these springs, and the station-keeping law does not
//! move the commanded lengths for a radial motion (it reads the angles only, Eq. 37).

use super::params::Params;
use rustfft::num_complex::Complex;
use std::f64::consts::TAU;

/// |a_lab| / |F / m1| at `f_hz` for a force F on m1 along the tethers, at the station-keeping
/// lengths of `p`: 1 far below the chain's modes would be m1/M (the system moves as one),
/// and above them the springs isolate the lab.
pub fn radial_transmissibility(p: &Params, f_hz: f64) -> f64 {
    let w = TAU * f_hz;
    let k = [0, 1].map(|i| tether_stiffness(p, i, w));
    let [m1, m2, m3] = [p.m1_kg, p.m2_kg, p.m3_kg].map(|m| Complex::new(m, 0.0));
    let w2 = Complex::new(w * w, 0.0);
    // Eliminating x3 and then x1 from the three equations of motion,
    // -w^2 m_i x_i = (spring forces) + F on m1, leaves x2 = F / d.
    let d2 = k[0] + k[1] - w2 * m2 - k[1] * k[1] / (k[1] - w2 * m3);
    let d = (k[0] - w2 * m1) * d2 / k[0] - k[0];
    // a_lab = -w^2 x2, over F/m1.
    (w2 * m1 / d).norm()
}

/// The complex stiffness of tether `i` with its damper at angular frequency `w_rad_s`.
fn tether_stiffness(p: &Params, i: usize, w_rad_s: f64) -> Complex<f64> {
    let (ea_n, l_m) = [(p.ea1_n, p.l_sk1_m), (p.ea2_n, p.l_sk2_m)][i];
    let k_t = Complex::new(ea_n / l_m, 0.0);
    if !p.dampers_on {
        return k_t;
    }
    let (k_n_m, b_n_s_m) = [
        (p.damper_k1_n_per_m, p.damper_b1_n_s_per_m),
        (p.damper_k2_n_per_m, p.damper_b2_n_s_per_m),
    ][i];
    let damper = Complex::new(k_n_m, w_rad_s * b_n_s_m);
    k_t * damper / (k_t + damper)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::params::Scenario;

    #[test]
    fn slowly_the_system_moves_as_one_and_fast_the_springs_isolate() {
        let p = Params::nominal(Scenario::Stationkeeping);
        // Below the modes the whole mass follows F: a_lab = F/M, so m1/M of F/m1.
        let slow = radial_transmissibility(&p, 1e-5);
        assert!(
            (slow / (p.m1_kg / p.total_mass_kg()) - 1.0).abs() < 1e-3,
            "{slow}"
        );
        // Far above them the spring between m1 and the lab isolates: a_lab falls as f^-2.
        let rigid = Params {
            dampers_on: false,
            ..p.clone()
        };
        let (a, b) = (
            radial_transmissibility(&rigid, 1.0),
            radial_transmissibility(&rigid, 2.0),
        );
        assert!((a / b / 4.0 - 1.0).abs() < 0.01, "{a} {b}");
    }
}
