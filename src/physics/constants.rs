//! Named physical and numerical constants (MODEL.md, "System and orbit").

/// Earth's gravitational parameter, m^3/s^2.
pub const MU_EARTH_M3_S2: f64 = 3.986_004_418e14;
/// Earth's equatorial radius, m.
pub const R_EARTH_M: f64 = 6_378_137.0;
/// Standard gravity, the unit of every "g" figure, m/s^2.
pub const G0_M_S2: f64 = 9.806_65;

/// Number of state components of model 2: x, z of three masses, their rates, two damper lengths.
pub const STATE_LEN: usize = 14;

/// Index of mass i's x coordinate (i = 0, 1, 2); z is the next one.
pub const fn pos_x(i: usize) -> usize {
    2 * i
}
/// Index of mass i's x velocity (i = 0, 1, 2); z velocity is the next one.
pub const fn vel_x(i: usize) -> usize {
    6 + 2 * i
}
/// Index of damper i's length (i = 0, 1).
pub const fn damper(i: usize) -> usize {
    12 + i
}

/// Orbital rate of a circular orbit at altitude `altitude_m`, rad/s.
pub fn orbital_rate_rad_s(altitude_m: f64) -> f64 {
    let a_m = R_EARTH_M + altitude_m;
    (MU_EARTH_M3_S2 / (a_m * a_m * a_m)).sqrt()
}
