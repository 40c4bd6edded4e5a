//! Model 1 of the paper (Eqs. 8-17): the same system in the Lagrangian coordinates
//! q = (theta, eps, l_1, l_2), on a circular orbit with the C.M. fixed at the origin. It serves
//! as the paper's own check of model 2 ("Results for test cases ... have been identical").
//!
//! The kinematics are Eq. 8 (body coordinates of each mass, linear in eps, l_1, l_2) and Eq. 16
//! (rotation by theta); the equations of motion are Lagrange's, written as
//! M q'' = Q + sum_i m_i J_i^T (g_i - R (2 theta' P b_i' - theta'^2 b_i)), with g_i the Hill
//! accelerations (Eq. 21), J_i = dr_i/dq, and the generalised tether forces of Eq. 17
//! (Q_theta = 0, Q_eps = -eps (T_1/l_1 + T_2/l_2), Q_li = -T_i), which the paper derives for
//! eps << l. Tensions and dampers are those of model 2 (Eqs. 27, 29) with l_i the coordinate.
//! Station-keeping law (Eq. 37) only; no slack (the state must stay taut).

use super::control::ControlLaw;
use super::geometry::{attitude, State as State2};
use super::params::Params;

/// theta, eps, l1, l2, their rates, and the damper lengths l_d1, l_d2.
pub type State1 = [f64; 10];

/// The coefficients of Eq. 8 and the constants of the run.
pub struct Model1 {
    omega_rad_s: f64,
    mass_kg: [f64; 3],
    /// b_i = A_i (eps, l1, l2): rows x_B, z_B of each mass (Eq. 8).
    a: [[[f64; 3]; 2]; 3],
    ea_n: [f64; 2],
    damper_k_n_per_m: [f64; 2],
    damper_b_n_s_per_m: [f64; 2],
    dampers_on: bool,
    law: ControlLaw,
}

/// Solves the 4x4 system m x = r by Gaussian elimination with partial pivoting.
fn solve4(mut m: [[f64; 4]; 4], mut r: [f64; 4]) -> [f64; 4] {
    for c in 0..4 {
        let p = (c..4)
            .max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))
            .unwrap_or(c);
        m.swap(c, p);
        r.swap(c, p);
        let pivot = m[c];
        for i in c + 1..4 {
            let f = m[i][c] / pivot[c];
            for (mij, pj) in m[i][c..].iter_mut().zip(&pivot[c..]) {
                *mij -= f * pj;
            }
            r[i] -= f * r[c];
        }
    }
    let mut x = [0.0; 4];
    for c in (0..4).rev() {
        let s: f64 = (c + 1..4).map(|j| m[c][j] * x[j]).sum();
        x[c] = (r[c] - s) / m[c][c];
    }
    x
}

impl Model1 {
    pub fn new(p: &Params) -> Self {
        let m_tot = p.total_mass_kg();
        let (r1, r2, r3) = (p.m1_kg / m_tot, p.m2_kg / m_tot, p.m3_kg / m_tot);
        // Eq. 8: x_B = (eps coefficient, l1, l2), z_B likewise.
        let a = [
            [[-r2, 0.0, 0.0], [0.0, 1.0 - r1, r3]],
            [[1.0 - r2, 0.0, 0.0], [0.0, -r1, r3]],
            [[-r2, 0.0, 0.0], [0.0, -r1, r3 - 1.0]],
        ];
        Model1 {
            omega_rad_s: p.omega_rad_s(),
            mass_kg: [p.m1_kg, p.m2_kg, p.m3_kg],
            a,
            ea_n: [p.ea1_n, p.ea2_n],
            damper_k_n_per_m: [p.damper_k1_n_per_m, p.damper_k2_n_per_m],
            damper_b_n_s_per_m: [p.damper_b1_n_s_per_m, p.damper_b2_n_s_per_m],
            dampers_on: p.dampers_on,
            law: ControlLaw::new(p),
        }
    }

    /// Body coordinates b_i = (x_B, z_B) of mass i and their rates.
    fn body(&self, i: usize, s: &[f64; 3]) -> [f64; 2] {
        let a = &self.a[i];
        [
            a[0][0] * s[0] + a[0][1] * s[1] + a[0][2] * s[2],
            a[1][0] * s[0] + a[1][1] * s[1] + a[1][2] * s[2],
        ]
    }

    /// Eq. 16: (x, z) = R(theta) (x_B, z_B).
    fn rotate(theta: f64, v: [f64; 2]) -> [f64; 2] {
        let (sn, cs) = theta.sin_cos();
        [v[0] * cs + v[1] * sn, -v[0] * sn + v[1] * cs]
    }

    /// Model-2 positions and velocities of a model-1 state (dampers copied).
    pub fn to_cartesian(&self, q: &State1) -> State2 {
        let (th, dth) = (q[0], q[4]);
        let s = [q[1], q[2], q[3]];
        let ds = [q[5], q[6], q[7]];
        let mut y = [0.0; 14];
        for i in 0..3 {
            let b = self.body(i, &s);
            let db = self.body(i, &ds);
            // r' = R (theta' P b + b'), P (x, z) = (z, -x).
            let v = [dth * b[1] + db[0], -dth * b[0] + db[1]];
            let r = Self::rotate(th, b);
            let rv = Self::rotate(th, v);
            y[2 * i] = r[0];
            y[2 * i + 1] = r[1];
            y[6 + 2 * i] = rv[0];
            y[7 + 2 * i] = rv[1];
        }
        y[12] = q[8];
        y[13] = q[9];
        y
    }

    /// The model-1 state of a model-2 state at rest relative to the orbiting frame's C.M.
    /// (velocities must be zero: the station-keeping start).
    pub fn from_cartesian_at_rest(y: &State2) -> State1 {
        let att = attitude(y);
        let z_b = [att.theta_rad.sin(), att.theta_rad.cos()];
        let along = |i: usize| y[2 * i] * z_b[0] + y[2 * i + 1] * z_b[1];
        let mut q = [0.0; 10];
        q[0] = att.theta_rad;
        q[1] = att.eps_m;
        q[2] = along(0) - along(1);
        q[3] = along(1) - along(2);
        q[8] = y[12];
        q[9] = y[13];
        q
    }

    /// dq/dt (Eqs. 11-17 in matrix form, 29 for the dampers).
    pub fn rhs(&self, _t: f64, q: &State1, dq: &mut State1) {
        let (th, eps, l1, l2) = (q[0], q[1], q[2], q[3]);
        let (dth, deps, dl1, dl2) = (q[4], q[5], q[6], q[7]);
        let s = [eps, l1, l2];
        let ds = [deps, dl1, dl2];
        let w = self.omega_rad_s;
        // Eq. 37 with the model-1 coordinates as the measurements.
        let lc = self.law.station_keeping([th - eps / l1, th + eps / l2]);
        let l = [l1, l2];
        let mut tension = [0.0; 2];
        for i in 0..2 {
            tension[i] = self.ea_n[i] / lc[i] * (l[i] - q[8 + i] - lc[i]);
            dq[8 + i] = if self.dampers_on {
                (tension[i] - self.damper_k_n_per_m[i] * q[8 + i]) / self.damper_b_n_s_per_m[i]
            } else {
                0.0
            };
        }
        // Eq. 17.
        let mut rhs = [
            0.0,
            -eps * (tension[0] / l1 + tension[1] / l2),
            -tension[0],
            -tension[1],
        ];
        let mut m = [[0.0; 4]; 4];
        for i in 0..3 {
            let b = self.body(i, &s);
            let db = self.body(i, &ds);
            // Columns of the body-frame Jacobian: P b for theta, A_i for (eps, l1, l2).
            let cols = [
                [b[1], -b[0]],
                [self.a[i][0][0], self.a[i][1][0]],
                [self.a[i][0][1], self.a[i][1][1]],
                [self.a[i][0][2], self.a[i][1][2]],
            ];
            let r = Self::rotate(th, b);
            let v = Self::rotate(th, [dth * b[1] + db[0], -dth * b[0] + db[1]]);
            // Hill accelerations (Eq. 21) without the tether forces, in the orbiting frame.
            let g = [2.0 * w * v[1], 3.0 * w * w * r[1] - 2.0 * w * v[0]];
            // Velocity-dependent part of r'' in body axes: 2 theta' P b' - theta'^2 b.
            let c_body = [
                2.0 * dth * db[1] - dth * dth * b[0],
                -2.0 * dth * db[0] - dth * dth * b[1],
            ];
            // Bring g to body axes (R^T) and subtract.
            let (sn, cs) = th.sin_cos();
            let g_body = [g[0] * cs - g[1] * sn, g[0] * sn + g[1] * cs];
            let f = [g_body[0] - c_body[0], g_body[1] - c_body[1]];
            for (row, cr) in cols.iter().enumerate() {
                rhs[row] += self.mass_kg[i] * (cr[0] * f[0] + cr[1] * f[1]);
                for (col, cc) in cols.iter().enumerate() {
                    m[row][col] += self.mass_kg[i] * (cr[0] * cc[0] + cr[1] * cc[1]);
                }
            }
        }
        let acc = solve4(m, rhs);
        dq[..4].copy_from_slice(&[dth, deps, dl1, dl2]);
        dq[4..8].copy_from_slice(&acc);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve4_inverts_a_known_system() {
        let m = [
            [4.0, 1.0, 0.0, 2.0],
            [1.0, 3.0, 1.0, 0.0],
            [0.0, 1.0, 5.0, 1.0],
            [2.0, 0.0, 1.0, 6.0],
        ];
        let x = [1.0, -2.0, 0.5, 3.0];
        let r: [f64; 4] = std::array::from_fn(|i| (0..4).map(|j| m[i][j] * x[j]).sum());
        let got = solve4(m, r);
        for i in 0..4 {
            assert!((got[i] - x[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn coordinates_round_trip_through_cartesian() {
        let p = Params::nominal(super::super::params::Scenario::Stationkeeping);
        let m1 = Model1::new(&p);
        let q: State1 = [0.2, 0.3, 918.0, 9180.0, 0.0, 0.0, 0.0, 0.0, 4.5, 45.0];
        let y = m1.to_cartesian(&q);
        let back = Model1::from_cartesian_at_rest(&y);
        for i in 0..10 {
            assert!((back[i] - q[i]).abs() < 1e-9 * q[i].abs().max(1.0), "{i}");
        }
        // The C.M. stays at the origin (Eq. 8).
        let cm: f64 = (0..3).map(|i| m1.mass_kg[i] * y[2 * i]).sum();
        assert!(cm.abs() < 1e-6);
    }
}
