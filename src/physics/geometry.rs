//! What can be measured from a state: tether lengths and directions (Eq. 24), the libration
//! angle theta, the lateral displacement eps (Eq. 25 in the body axes of MODEL.md) and the
//! tether angles theta_1, theta_2 of Eq. 37.

use super::constants::{pos_x, vel_x, STATE_LEN};

pub type State = [f64; STATE_LEN];

/// Position of mass i (0-based) as (x, z).
#[inline(always)]
pub fn position(y: &State, i: usize) -> [f64; 2] {
    [y[pos_x(i)], y[pos_x(i) + 1]]
}

/// Velocity of mass i (0-based) as (x', z').
#[inline(always)]
pub fn velocity(y: &State, i: usize) -> [f64; 2] {
    [y[vel_x(i)], y[vel_x(i) + 1]]
}

/// Tether i (0-based) joins mass i and mass i + 1: its vector r_{i+1} - r_i and length l_i.
#[inline(always)]
pub fn tether_vector(y: &State, i: usize) -> ([f64; 2], f64) {
    let d = [
        y[pos_x(i + 1)] - y[pos_x(i)],
        y[pos_x(i + 1) + 1] - y[pos_x(i) + 1],
    ];
    (d, (d[0] * d[0] + d[1] * d[1]).sqrt())
}

/// The attitude of the line m3 -> m1 and where m2 sits across it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    /// theta = atan2(x1 - x3, z1 - z3) (Eq. 24).
    pub theta_rad: f64,
    /// eps = (r2 - r3) . x_B, x_B = (cos theta, -sin theta) (Eq. 25 without the tan singularity).
    pub eps_m: f64,
}

/// theta and eps of a state, given the tether lengths are not needed.
#[inline(always)]
pub fn attitude(y: &State) -> Attitude {
    let dx = y[pos_x(0)] - y[pos_x(2)];
    let dz = y[pos_x(0) + 1] - y[pos_x(2) + 1];
    let span = (dx * dx + dz * dz).sqrt();
    let rx = y[pos_x(1)] - y[pos_x(2)];
    let rz = y[pos_x(1) + 1] - y[pos_x(2) + 1];
    // atan(dx/dz) is half the cost of atan2 and equal to it while m1 is below m3 (dz > 0).
    let theta_rad = if dz > 0.0 {
        (dx / dz).atan()
    } else {
        dx.atan2(dz)
    };
    Attitude {
        theta_rad,
        eps_m: (rx * dz - rz * dx) / span,
    }
}

/// The tether angles fed to the reels, theta_1 = theta - eps/l_1 and theta_2 = theta + eps/l_2
/// (Eq. 37).
#[inline(always)]
pub fn tether_angles(att: Attitude, l1_m: f64, l2_m: f64) -> [f64; 2] {
    [
        att.theta_rad - att.eps_m / l1_m,
        att.theta_rad + att.eps_m / l2_m,
    ]
}

/// Time derivative of theta_1, from positions and velocities (used by the Eq. 42 trigger).
pub fn theta1_rate_rad_s(y: &State) -> f64 {
    let (r1, v1) = (position(y, 0), velocity(y, 0));
    let (r2, v2) = (position(y, 1), velocity(y, 1));
    let (r3, v3) = (position(y, 2), velocity(y, 2));
    let d = [r1[0] - r3[0], r1[1] - r3[1]];
    let dd = [v1[0] - v3[0], v1[1] - v3[1]];
    let span2 = d[0] * d[0] + d[1] * d[1];
    let span = span2.sqrt();
    // theta = atan2(dx, dz): theta' = (dz dx' - dx dz') / |d|^2.
    let theta_rate = (d[1] * dd[0] - d[0] * dd[1]) / span2;
    // eps = (r x d)/|d| with r = r2 - r3 and the 2-D cross product r_x d_z - r_z d_x.
    let r = [r2[0] - r3[0], r2[1] - r3[1]];
    let dr = [v2[0] - v3[0], v2[1] - v3[1]];
    let cross = r[0] * d[1] - r[1] * d[0];
    let cross_rate = dr[0] * d[1] + r[0] * dd[1] - dr[1] * d[0] - r[1] * dd[0];
    let span_rate = (d[0] * dd[0] + d[1] * dd[1]) / span;
    let eps = cross / span;
    let eps_rate = cross_rate / span - cross * span_rate / span2;
    let l1 = [r2[0] - r1[0], r2[1] - r1[1]];
    let dl1 = [v2[0] - v1[0], v2[1] - v1[1]];
    let l1_len = (l1[0] * l1[0] + l1[1] * l1[1]).sqrt();
    let l1_rate = (l1[0] * dl1[0] + l1[1] * dl1[1]) / l1_len;
    theta_rate - eps_rate / l1_len + eps * l1_rate / (l1_len * l1_len)
}

/// A vector (x, z) in the body axes: its components along z_B = (r1 - r3)/|r1 - r3|, down
/// the tether toward the Station, and across it along x_B (MODEL.md, "Measured angles").
pub fn along_across(v: [f64; 2], y: &State) -> [f64; 2] {
    let d = [y[pos_x(0)] - y[pos_x(2)], y[pos_x(0) + 1] - y[pos_x(2) + 1]];
    let span = (d[0] * d[0] + d[1] * d[1]).sqrt();
    let z_b = [d[0] / span, d[1] / span];
    [v[0] * z_b[0] + v[1] * z_b[1], v[0] * z_b[1] - v[1] * z_b[0]]
}

/// Rate of change of tether i's length, l_i' (m/s).
pub fn tether_rate_m_s(y: &State, i: usize) -> f64 {
    let (d, l) = tether_vector(y, i);
    let dv = [
        y[vel_x(i + 1)] - y[vel_x(i)],
        y[vel_x(i + 1) + 1] - y[vel_x(i) + 1],
    ];
    (d[0] * dv[0] + d[1] * dv[1]) / l
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state_at(t: f64, base: &State, rate: &State) -> State {
        let mut y = *base;
        for i in 0..6 {
            y[pos_x(0) + i] = base[pos_x(0) + i] + t * rate[pos_x(0) + i];
            y[vel_x(0) + i] = rate[pos_x(0) + i];
        }
        y
    }

    #[test]
    fn theta_and_eps_follow_the_conventions() {
        // m1 below (z > 0) and ahead (x > 0) of m3: theta > 0.
        let mut y = [0.0; STATE_LEN];
        let th = 0.3_f64;
        y[pos_x(0)] = 100.0 * th.sin();
        y[pos_x(0) + 1] = 100.0 * th.cos();
        y[pos_x(2)] = -900.0 * th.sin();
        y[pos_x(2) + 1] = -900.0 * th.cos();
        // m2 at the origin moved by 0.2 m along x_B = (cos, -sin).
        y[pos_x(1)] = 0.2 * th.cos();
        y[pos_x(1) + 1] = -0.2 * th.sin();
        let att = attitude(&y);
        assert!((att.theta_rad - th).abs() < 1e-12);
        assert!((att.eps_m - 0.2).abs() < 1e-12);
    }

    #[test]
    fn theta1_rate_matches_a_finite_difference() {
        let base: State = [
            10.0, 95.0, 0.3, -0.2, -50.0, -880.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ];
        let rate: State = [
            0.01, -0.02, 0.003, 0.004, -0.05, 0.03, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ];
        let theta1 = |t: f64| {
            let y = state_at(t, &base, &rate);
            let (_, l1) = tether_vector(&y, 0);
            let (_, l2) = tether_vector(&y, 1);
            tether_angles(attitude(&y), l1, l2)[0]
        };
        let h = 1e-3;
        let fd = (theta1(h) - theta1(-h)) / (2.0 * h);
        let exact = theta1_rate_rad_s(&state_at(0.0, &base, &rate));
        assert!(
            (fd - exact).abs() < 1e-9 * exact.abs().max(1e-6),
            "{fd} vs {exact}"
        );
        let fd_l = {
            let l = |t: f64| tether_vector(&state_at(t, &base, &rate), 1).1;
            (l(h) - l(-h)) / (2.0 * h)
        };
        assert!((fd_l - tether_rate_m_s(&state_at(0.0, &base, &rate), 1)).abs() < 1e-9);
    }
}
