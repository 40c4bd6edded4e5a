//! What every column of the campaign tables means (`tethermc columns`): `cases`, `summary`,
//! `series` and a `[sensitivity]` campaign's `sensitivity`, with the conventions of MODEL.md
//! (x along the flight direction, z toward the Earth, theta and eps of Eqs. 24-25).

/// Stands for the sampled input columns, whose names are the campaign's.
pub const INPUTS_PLACEHOLDER: &str = "<input>";

/// One column: its table, its name (or `<input>` for the sampled inputs) and its meaning.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct ColumnDoc {
    pub table: &'static str,
    pub name: &'static str,
    pub meaning: &'static str,
}

const CASES: [(&str, &str); 71] = [
    (
        "case_id",
        "case number i; its inputs and noise come from (seed, i) alone (Latin hypercube: and \
         the number of cases; a [sensitivity] design: run i mod (d + 2) of base row \
         i / (d + 2), A, B, then AB_1..AB_d, whose noise it shares)",
    ),
    (
        INPUTS_PLACEHOLDER,
        "each sampled input under its parameter name (`tethermc params`; a relative dispersion \
         already times the nominal), then sensor_theta_bias_deg, sensor_eps_bias_m, \
         sensor_length_bias_m with a [sensor], and m1_estimate_error, m3_estimate_error, \
         l_sk2_m with trimmed lengths",
    ),
    (
        "decel_start_s",
        "end of phase I, t_E (Eq. 40); deployment only",
    ),
    (
        "transition_start_s",
        "the Eq. 42 trigger t_T, start of phase III; deployment only",
    ),
    (
        "transition_end_s",
        "t_T + Delta T, from which the station-keeping law holds; deployment only",
    ),
    (
        "slack_events_1",
        "slack onsets of tether 1 (stretch l_1 - l_d1 - l_c1 falls to 0)",
    ),
    ("slack_events_2", "slack onsets of tether 2"),
    ("slack_time_1_s", "total time tether 1 is slack"),
    ("slack_time_2_s", "total time tether 2 is slack"),
    (
        "first_slack_s",
        "first slack onset of either tether; null if none",
    ),
    (
        "max_slack_duration_s",
        "longest single slack episode of either tether",
    ),
    (
        "max_slack_after_grace_s",
        "longest slack episode of either tether that began at or after slack_grace_s (0 if none)",
    ),
    (
        "tension_min_1_n",
        "least tension of tether 1 over the run (0 while slack); extremes are located on the \
         integrator's dense output inside each step, not read at step ends",
    ),
    (
        "tension_max_1_n",
        "greatest tension of tether 1 over the run",
    ),
    ("tension_min_2_n", "least tension of tether 2 over the run"),
    (
        "tension_max_2_n",
        "greatest tension of tether 2 over the run",
    ),
    (
        "stretch_min_1_m",
        "least stretch l_t1 = l_1 - l_d1 - l_c1 of tether 1 (MODEL.md, \"Stretch\"; negative while \
         slack: the depth of the slack) from slack_grace_s on, leaving out a slack episode that \
         began before it until it ends; null if the run ends before slack_grace_s",
    ),
    ("stretch_min_2_m", "the same for tether 2"),
    (
        "settling_time_s",
        "last time any of |theta| > settle_theta_deg, |eps| > settle_eps_m, \
         |l_1 - l_1eq|/l_1eq > settle_length_frac (l_1eq: the station-keeping equilibrium, \
         918.01 m at nominal values); null if still exceeding at the end",
    ),
    (
        "unsettled_since_s",
        "for a run still outside its settling tolerances at the end: the last step end (or the \
         start) at which it was within them; null if it settled",
    ),
    (
        "residual_accel_peak_g",
        "max of |a_lab| = |T_2 e_2 - T_1 e_1|/m_2, what the laboratory's accelerometer reads, \
         over the last accel_window_s (1,000 s) of the run, sampled every accel_sample_dt_s \
         (2 s), in g0",
    ),
    (
        "residual_accel_rms_g",
        "RMS of |a_lab| over the same window",
    ),
    (
        "residual_accel_mean_g",
        "|mean of a_lab| over the window (its x and z averaged), in g0",
    ),
    (
        "residual_accel_qs_rms_g",
        "quasi-steady micro-g: RMS of the window's spectrum below 0.01 Hz, the mean included \
         (one-sided PSD of the N samples, rectangular window, bins at k/T, T = N \
         accel_sample_dt_s; qs^2 + vib^2 = rms^2)",
    ),
    (
        "residual_accel_vib_rms_g",
        "vibratory micro-g: RMS of the bins from 0.01 Hz to Nyquist, 1/(2 accel_sample_dt_s)",
    ),
    (
        "residual_accel_rms_e4_g",
        "RMS of the bins in [1e-4, 1e-3) Hz; null when no bin k/T lies there (T at most \
         1,000 s; the default window's 501 samples make T = 1,002 s, whose first bin, \
         0.998 mHz, lies in it); the decades leave the mean out: mean^2 + the four decades^2 = rms^2 when \
         T <= 10,000 s",
    ),
    ("residual_accel_rms_e3_g", "RMS of the bins in [1e-3, 1e-2) Hz"),
    ("residual_accel_rms_e2_g", "RMS of the bins in [1e-2, 1e-1) Hz"),
    (
        "residual_accel_rms_e1_g",
        "RMS of the bins from 0.1 Hz to Nyquist; null when Nyquist is below 0.1 Hz \
         (accel_sample_dt_s over 5 s)",
    ),
    (
        "final_theta_deg",
        "libration angle theta at the end (Eq. 24)",
    ),
    (
        "final_eps_m",
        "lateral offset eps of m2 from the line m3-m1 at the end (Eq. 25)",
    ),
    (
        "max_theta_after_transition_deg",
        "max |theta| after the end of the transition (station-keeping: the whole run); \
         null if the run ends before the transition does",
    ),
    (
        "rhs_evals",
        "right-hand-side evaluations of the steps (not the dense output's)",
    ),
    ("steps", "accepted integrator steps"),
    ("rejected_steps", "rejected integrator steps"),
    (
        "crawl_travel_m",
        "crawler: distance crawled (null without trim, as every crawler column)",
    ),
    (
        "crawl_theta_max_deg",
        "crawler: peak |theta| while the crawler moves, at the accelerometer's samples (null if it never moved)",
    ),
    (
        "crawl_tension_min_n",
        "crawler: least tension of either tether while it moves, at the samples",
    ),
    (
        "crawl_stretch_min_m",
        "crawler: least stretch of either tether while it moves, located on the dense output, \
         leaving out slack that began while it did not (null if it never moved)",
    ),
    (
        "crawl_slack_events",
        "crawler: slack onsets while it moves",
    ),
    (
        "g_reach_1pct_s",
        "crawler: the slowest change of target to come within 1 % of its step (true along-tether a_lab)",
    ),
    ("g_reach_5pct_s", "crawler: the same within 5 %"),
    (
        "g_overshoot_frac",
        "crawler: the largest overshoot past a target, as a fraction of its step",
    ),
    (
        "g_targets_missed",
        "crawler: changes of target never within 1 % of their step",
    ),
    (
        "g_level_error_g",
        "crawler: the largest |mean true level over a hold - its target| of the excursions",
    ),
    ("trim_moves", "crawler: closed-loop moves of the trim"),
    (
        "trim_residual_g",
        "crawler: |averaged accelerometer reading - target| at the trim's last check",
    ),
    (
        "trim_converged",
        "crawler: 1 when that last check was within trim_dead_band_g",
    ),
    (
        "margin_slack_m",
        "signed margin of flag_slack (every margin: negative exactly when its flag is raised, \
         null exactly when the flag cannot be judged and is false, -inf when its figure cannot \
         be computed): min(stretch_min_1_m, stretch_min_2_m); with slack_max_duration_s = D > 0 \
         and slack after the grace, that depth times (D - max_slack_after_grace_s) / D (positive \
         while every episode is shorter than D, zero at no slack and at exactly D: not monotone)",
    ),
    (
        "margin_overtension_n",
        "overtension_n - max(tension_max_1_n, tension_max_2_n)",
    ),
    (
        "margin_libration_deg",
        "libration_deg - max_theta_after_transition_deg; null when that is",
    ),
    (
        "margin_unsettled_s",
        "settled: the run's end - settling_time_s; unsettled: unsettled_since_s - the run's end \
         (how long it has been outside its tolerances). Not continuous: runs unsettled from the \
         start tie at minus the whole run",
    ),
    (
        "margin_microg_dex",
        "log10(microg_g / residual_accel_rms_g), decades",
    ),
    (
        "margin_crawl_slack_m",
        "crawler: crawl_stretch_min_m (flag_g_target, a count, has no margin)",
    ),
    (
        "margin_trim_g",
        "crawler: trim_dead_band_g - trim_residual_g; -inf if the trim never checked. Not \
         continuous: it jumps where the trim makes one move more or less",
    ),
    (
        "flag_slack",
        "a slack episode starting after slack_grace_s (and, if slack_max_duration_s > 0, \
         longer than it): margin_slack_m < 0, as every flag is its margin's sign",
    ),
    ("flag_overtension", "either tension above overtension_n"),
    (
        "flag_libration",
        "max_theta_after_transition_deg above libration_deg (not raised when it is null)",
    ),
    (
        "flag_unsettled",
        "settling_time_s is null: not settled by the end",
    ),
    ("flag_microg", "residual_accel_rms_g above microg_g"),
    (
        "flag_g_target",
        "crawler: g_targets_missed > 0, a change of target never within 1 % of its step \
         (false without trim, as every crawler flag)",
    ),
    (
        "flag_crawl_slack",
        "crawler: a tether went slack while the crawler moved, margin_crawl_slack_m < 0 (also \
         at a stop, which crawl_slack_events does not count)",
    ),
    (
        "flag_trim",
        "crawler: margin_trim_g < 0, the trim's last check outside trim_dead_band_g (or none)",
    ),
    (
        "failed",
        "any flag raised; null, like the metrics and flags, in rows that did not run",
    ),
    (
        "status",
        "ok, error (diverged, NaN, panic), timeout (budget) or rejected (impossible inputs)",
    ),
    ("error", "why the case is not ok; null if it is"),
    (
        "wall_ms",
        "wall time of the case (the one column a re-run does not reproduce)",
    ),
    (
        "level",
        "subset simulation only: the level the run belongs to (0: independent draws)",
    ),
    (
        "chain",
        "subset simulation only: the Markov chain of its level (null on level 0)",
    ),
    (
        "step",
        "subset simulation only: the step along its chain, 1 to 1/p0 - 1 (step 0 is the seed, a run of the level before; 0 on level 0)",
    ),
    (
        "limit_state",
        "subset simulation only: g = min over [reliability] limit_state of margin / scale, failing at or below 0; null for a run that did not finish (it counts as failing)",
    ),
];

const SUMMARY: [(&str, &str); 16] = [
    (
        "kind",
        "input, metric, flag (each flag, then failed) or status",
    ),
    (
        "name",
        "the column of cases (or the status) the row describes",
    ),
    (
        "count",
        "inputs and metrics: non-null values; flags: cases that ran; status: cases with it",
    ),
    ("mean", "inputs and metrics: mean of the non-null values"),
    ("std", "sample standard deviation (n - 1)"),
    ("min", "least value"),
    (
        "p01",
        "1st percentile (linear interpolation between order statistics)",
    ),
    ("p05", "5th percentile"),
    ("p50", "median"),
    ("p95", "95th percentile"),
    ("p99", "99th percentile"),
    ("max", "greatest value"),
    ("failures", "flags: cases with the flag raised"),
    (
        "probability",
        "flags: failures / count; status: count / all cases",
    ),
    (
        "wilson_low",
        "lower end of the 95 % Wilson score interval of probability",
    ),
    ("wilson_high", "upper end of the 95 % Wilson score interval"),
];

const SENSITIVITY: [(&str, &str); 11] = [
    (
        "metric",
        "the column of cases the indices are of ([sensitivity] metrics)",
    ),
    (
        "input",
        "a varied input (dispersed, biased or estimated, its distribution not fixed)",
    ),
    (
        "first_order",
        "Sobol' first-order index S_i, Saltelli 2010: mean((f_B - m)(f_ABi - f_A)) / V; null \
         with fewer than 2 complete base rows or a metric that does not vary",
    ),
    (
        "first_order_low",
        "lower end of the 95 % bootstrap interval of first_order (base rows resampled, \
         percentile)",
    ),
    ("first_order_high", "upper end of that interval"),
    (
        "total",
        "Sobol' total index ST_i, Jansen 1999: mean((f_A - f_ABi)^2) / 2V",
    ),
    (
        "total_low",
        "lower end of the 95 % bootstrap interval of total",
    ),
    ("total_high", "upper end of that interval"),
    (
        "variance",
        "V, the variance of the metric over the A and B runs of the complete base rows",
    ),
    (
        "complete_rows",
        "base rows whose d + 2 runs all have a value of the metric: those the indices use",
    ),
    (
        "incomplete_rows",
        "base rows left out: a run errored, timed out, was rejected or has a null value",
    ),
];

const SERIES: [(&str, &str); 17] = [
    ("case_id", "the case of cases.parquet"),
    ("t_s", "time since the start of the run"),
    (
        "theta_deg",
        "libration angle of the line m3 -> m1 from the local vertical (Eq. 24)",
    ),
    ("eps_m", "lateral offset of m2 from the line m3-m1 (Eq. 25)"),
    ("l1_m", "length of tether 1, mass to mass (m1 to m2)"),
    ("l2_m", "length of tether 2 (m2 to m3)"),
    (
        "lc1_m",
        "commanded (reeled-out, unstretched) length of tether 1",
    ),
    ("lc2_m", "commanded length of tether 2"),
    ("T1_N", "tension in tether 1"),
    ("T2_N", "tension in tether 2"),
    (
        "a_lab_g",
        "|a_lab|, the acceleration the laboratory feels, in g0",
    ),
    ("ld1_m", "length of damper 1 (Eq. 29)"),
    ("ld2_m", "length of damper 2"),
    ("l1_rate_m_s", "rate of change of l1_m"),
    ("l2_rate_m_s", "rate of change of l2_m"),
    ("accel_lab_x_g", "a_lab along the flight direction x"),
    ("accel_lab_z_g", "a_lab along z, toward the Earth"),
];

/// Every column of `cases`, `summary`, `series` and `sensitivity`, in table order.
pub fn column_docs() -> Vec<ColumnDoc> {
    let doc = |table| {
        move |&(name, meaning): &(&'static str, &'static str)| ColumnDoc {
            table,
            name,
            meaning,
        }
    };
    CASES
        .iter()
        .map(doc("cases"))
        .chain(SUMMARY.iter().map(doc("summary")))
        .chain(SERIES.iter().map(doc("series")))
        .chain(SENSITIVITY.iter().map(doc("sensitivity")))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::case::Flags;
    use crate::campaign::store::schema::{case_schema, series_schema};
    use crate::campaign::store::sensitivity::sensitivity_frame;
    use crate::physics::metrics::Metrics;

    fn documented(table: &str) -> Vec<&'static str> {
        column_docs()
            .into_iter()
            .filter(|d| d.table == table)
            .map(|d| d.name)
            .collect()
    }

    /// The summary's columns are checked against a written summary in tests/tables.rs.
    #[test]
    fn every_column_of_cases_and_series_is_documented_in_order() {
        let schema = case_schema(&[INPUTS_PLACEHOLDER.to_string()], true).unwrap();
        let names: Vec<&str> = schema.iter_names().map(|n| n.as_str()).collect();
        assert_eq!(documented("cases"), names);
        let metrics: Vec<&str> = documented("cases")
            .into_iter()
            .filter(|n| Metrics::NAMES.contains(n))
            .collect();
        assert_eq!(metrics, Metrics::NAMES);
        assert!(Flags::NAMES.iter().all(|f| documented("cases").contains(f)));
        let series = series_schema().unwrap();
        let names: Vec<&str> = series.iter_names().map(|n| n.as_str()).collect();
        assert_eq!(documented("series"), names);
        let sensitivity = sensitivity_frame(&[], &[]).unwrap();
        let names: Vec<&str> = sensitivity
            .get_column_names()
            .into_iter()
            .map(|n| n.as_str())
            .collect();
        assert_eq!(documented("sensitivity"), names);
    }
}
