//! The flat state record: the numeric fields of a sample, named with their units.

use crate::physics::recorder::Sample;

/// Number of numeric fields of a flat state record.
pub const STATE_FIELD_COUNT: usize = 27;

/// Number of [`crawl_fields`].
pub const CRAWL_FIELD_COUNT: usize = 5;

/// The crawler's fields of a sample (MODEL.md, "The crawler"): the lab's specific force along
/// the tether (toward the Station) and across it, the crawler's displacement and speed, and
/// the g-control's target (all 0 without the crawler, but the along and across force).
pub fn crawl_fields(s: &Sample) -> [(&'static str, f64); CRAWL_FIELD_COUNT] {
    [
        ("accel_along_g", s.accel_along_across_g[0]),
        ("accel_across_g", s.accel_along_across_g[1]),
        ("crawl_m", s.crawl_m),
        ("crawl_speed_m_s", s.crawl_speed_m_s),
        ("g_target_g", s.g_target_g),
    ]
}

/// The numeric fields of a sample, flat and named with their units, in trace order (the
/// crawler's [`crawl_fields`] last). With the phase name (a string) this is one message of the
/// `/state` channel.
pub fn state_fields(s: &Sample) -> [(&'static str, f64); STATE_FIELD_COUNT] {
    let [m1, m2, m3] = s.position_m;
    let [along, across, crawl, speed, target] = crawl_fields(s);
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
        along,
        across,
        crawl,
        speed,
        target,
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
