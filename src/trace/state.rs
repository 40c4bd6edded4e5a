//! The flat state record: the numeric fields of a sample, named with their units.

use crate::physics::recorder::Sample;

/// Number of numeric fields of a flat state record.
pub const STATE_FIELD_COUNT: usize = 22;

/// The numeric fields of a sample, flat and named with their units, in trace order. With the
/// phase name (a string) this is one message of the `/state` channel.
pub fn state_fields(s: &Sample) -> [(&'static str, f64); STATE_FIELD_COUNT] {
    let [m1, m2, m3] = s.position_m;
    [
        ("t_s", s.t_s),
        ("theta_deg", s.theta_deg),
        ("eps_m", s.eps_m),
        ("l1_m", s.l_m[0]),
        ("l2_m", s.l_m[1]),
        ("l1_rate_m_s", s.l_rate_m_s[0]),
        ("l2_rate_m_s", s.l_rate_m_s[1]),
        ("lc1_m", s.lc_m[0]),
        ("lc2_m", s.lc_m[1]),
        ("ld1_m", s.ld_m[0]),
        ("ld2_m", s.ld_m[1]),
        ("tension1_n", s.tension_n[0]),
        ("tension2_n", s.tension_n[1]),
        ("accel_lab_x_g", s.accel_lab_g[0]),
        ("accel_lab_z_g", s.accel_lab_g[1]),
        ("accel_lab_g", s.accel_lab_abs_g),
        ("m1_x_m", m1[0]),
        ("m1_z_m", m1[1]),
        ("m2_x_m", m2[0]),
        ("m2_z_m", m2[1]),
        ("m3_x_m", m3[0]),
        ("m3_z_m", m3[1]),
    ]
}

/// The names of [`state_fields`], in the same order.
pub fn state_field_names() -> [&'static str; STATE_FIELD_COUNT] {
    state_fields(&Sample::zero()).map(|(name, _)| name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_field_names_are_unique() {
        let mut names = state_field_names().to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), STATE_FIELD_COUNT);
    }
}
