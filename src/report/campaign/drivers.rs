//! The report's driver analysis: Spearman correlations of each metric with each input (and
//! with its distance from its median), failed against passed cases ranked by KS distance, and
//! the two strongest inputs against each other.

use super::cases::{Cases, NominalRun};
use super::error::ReportError;
use super::page::{input_label, show};
use crate::physics::metrics::Metrics;
use crate::report::html::{Page, Row};
use crate::report::number;
use crate::report::plot::{Axis, Figure, Shape, BLUE, DARK, RED};
use crate::report::stats::{
    distance_from_median, ks_distance, mean, spearman, standardised_difference,
};

/// Correlations indexed `[input][metric]`, `None` where one is undefined.
type Rho = Vec<Vec<Option<f64>>>;

/// How an input separates the failed cases from the passed ones.
struct Driver {
    input: usize,
    ks: Option<f64>,
    /// The KS distance of the input's distance from its median: large for an input whose
    /// failures lie at both ends (a mismatch of either sign), where `ks` is not.
    ks_two_sided: Option<f64>,
    d: Option<f64>,
    mean_passed: f64,
    mean_failed: f64,
}

/// Writes the section: the correlation tables, the ranking of failed against passed cases
/// and the figure of the two strongest inputs.
pub(super) fn drivers(
    page: &mut Page,
    cases: &Cases,
    nominal: &NominalRun,
) -> Result<(), ReportError> {
    page.section("drivers", "What drives failures");
    if !cases.constant.is_empty() {
        page.paragraph(&format!(
            "Not analysed, being the same in every case: {}.",
            cases.constant.join(", ")
        ));
    }
    if cases.inputs.is_empty() {
        page.paragraph("No input varies from case to case.");
        return Ok(());
    }
    let (rho, rho_two_sided) = correlation_tables(page, cases);
    let ranked = rank_drivers(cases, &rho, &rho_two_sided);
    ranking_table(page, cases, &ranked);
    strongest_pair(page, cases, &ranked, nominal)
}

/// The two tables of Spearman correlations, of each input's value and of its distance from
/// its median; returns them as `rho[input][metric]`.
fn correlation_tables(page: &mut Page, cases: &Cases) -> (Rho, Rho) {
    let header: Vec<&str> = std::iter::once("metric")
        .chain(cases.inputs.iter().map(|(n, _)| n.as_str()))
        .collect();
    // rho[input][metric], of the input's value and then of its distance from its median.
    let correlations = |transform: fn(&[f64]) -> Vec<f64>| -> Rho {
        cases
            .inputs
            .iter()
            .map(|(_, x)| {
                let x = transform(x);
                cases.metrics.iter().map(|m| spearman(&x, m)).collect()
            })
            .collect()
    };
    let rho = correlations(|x| x.to_vec());
    let rho_two_sided = correlations(distance_from_median);
    page.heading("Spearman rank correlation of each metric with each input");
    rho_table(page, "spearman", "rho", &header, &rho);
    page.paragraph("Over the cases that ran; \"—\" where a metric is constant or missing.");
    page.heading(
        "Spearman rank correlation of each metric with each input's distance from its median",
    );
    rho_table(page, "spearman-two-sided", "rho2", &header, &rho_two_sided);
    page.paragraph(
        "An input that matters in either direction (an error of either sign, such as the mass \
         estimate errors of trimmed station-keeping) shows a correlation near zero in the \
         first table and a strong one here.",
    );
    (rho, rho_two_sided)
}

/// The inputs ranked by how they separate the failed cases from the passed ones, with what
/// the ranking can and cannot say.
fn ranking_table(page: &mut Page, cases: &Cases, ranked: &[Driver]) {
    page.heading("Failed against passed cases, ranked");
    page.paragraph(&format!(
        "{} of {} cases failed. KS distance: the largest gap between the input's distribution \
         functions over the failed and the passed cases (0: same distribution, 1: disjoint), \
         of the input's value and of its distance from its median (large where failures lie \
         at both ends); ranked by the larger, then by the input's largest |rho| above. \
         Standardised difference: (mean failed - mean passed) / pooled standard deviation. \
         Where a property of both tethers is dispersed (EA, reel speed, damper), the ratio of \
         tether 1's to tether 2's is ranked too: a mismatch moves m2 along the line, which \
         neither value shows alone.",
        cases.failures(),
        cases.len()
    ));
    if let Some(caution) = caution(cases.failures(), cases.len()) {
        page.paragraph(&caution);
    }
    // A ratio of two inputs is not finite where tether 2's value is 0 (a reel speed factor
    // may be): those cases are left out of its statistics, and said so.
    for (name, x) in &cases.inputs {
        let left_out = x.iter().filter(|v| !v.is_finite()).count();
        if left_out > 0 {
            page.paragraph(&format!(
                "{name} is not finite in {left_out} of the cases (a zero in the denominator): \
                 they are left out of its correlations and distances."
            ));
        }
    }
    let opt = |v: Option<f64>| v.map_or("—".to_string(), number);
    let rows: Vec<Row> = ranked
        .iter()
        .enumerate()
        .map(|(rank, d)| {
            let name = &cases.inputs[d.input].0;
            Row::new(vec![
                (rank + 1).to_string(),
                name.clone(),
                opt(d.ks),
                opt(d.ks_two_sided),
                opt(d.d),
                opt(Some(d.mean_passed).filter(|v| v.is_finite())),
                opt(Some(d.mean_failed).filter(|v| v.is_finite())),
            ])
            .with_id(format!("driver-{name}"))
        })
        .collect();
    page.table(
        "drivers",
        &[
            "rank",
            "input",
            "KS distance",
            "KS distance, from the median",
            "standardised difference",
            "mean, passed",
            "mean, failed",
        ],
        &rows,
    );
}

/// The two strongest inputs of the ranking against each other, failed cases in red.
fn strongest_pair(
    page: &mut Page,
    cases: &Cases,
    ranked: &[Driver],
    nominal: &NominalRun,
) -> Result<(), ReportError> {
    if let [a, b, ..] = ranked {
        let (xa, xb) = (&cases.inputs[a.input], &cases.inputs[b.input]);
        let group = |failed: bool| -> Vec<(f64, f64)> {
            (0..cases.len())
                .filter(|&i| cases.failed[i] == failed)
                .map(|i| (xa.1[i], xb.1[i]))
                .collect()
        };
        let nominal_point = vec![(nominal.input(&xa.0), nominal.input(&xb.0))];
        let fig = Figure::new(
            &format!("The two strongest inputs: {} against {}", xb.0, xa.0),
            Axis::linear(&input_label(&xa.0)),
            Axis::linear(&input_label(&xb.0)),
        )
        .layer(Shape::Points(group(false)), BLUE, "passed")
        .layer(Shape::Points(group(true)), RED, "failed")
        .layer(Shape::Points(nominal_point), DARK, "nominal");
        show(
            page,
            &fig,
            &format!(
                "{} and {}, the top two of the ranking above; failed cases in red.",
                xa.0, xb.0
            ),
        )?;
    }
    Ok(())
}

/// A table of `rho[input][metric]`, a row per metric (id `{row_id}-{metric}`), cells shaded by
/// |rho|.
fn rho_table(page: &mut Page, id: &str, row_id: &str, header: &[&str], rho: &[Vec<Option<f64>>]) {
    let rows: Vec<Row> = Metrics::NAMES
        .iter()
        .enumerate()
        .map(|(j, metric)| {
            let r: Vec<Option<f64>> = rho.iter().map(|by_metric| by_metric[j]).collect();
            let mut row = Row::new(
                std::iter::once(metric.to_string())
                    .chain(r.iter().map(|v| v.map_or("—".into(), number)))
                    .collect(),
            )
            .with_id(format!("{row_id}-{metric}"));
            row.shade = std::iter::once(0.0)
                .chain(r.iter().map(|v| v.map_or(0.0, f64::abs)))
                .collect();
            row
        })
        .collect();
    page.table(id, header, &rows);
}

/// The inputs in the order of how strongly they separate the failed from the passed cases:
/// the larger of the two KS distances, then the largest |rho| of `rho` and `rho_two_sided`
/// (indexed [input][metric]), which alone orders them when no case failed or every case did.
fn rank_drivers(
    cases: &Cases,
    rho: &[Vec<Option<f64>>],
    rho_two_sided: &[Vec<Option<f64>>],
) -> Vec<Driver> {
    let split = |x: &[f64], failed: bool| -> Vec<f64> {
        x.iter()
            .zip(&cases.failed)
            .filter(|(v, &f)| f == failed && v.is_finite())
            .map(|(v, _)| *v)
            .collect()
    };
    let mut ranked: Vec<Driver> = cases
        .inputs
        .iter()
        .enumerate()
        .map(|(input, (_, x))| {
            let (f, p) = (split(x, true), split(x, false));
            let distance = distance_from_median(x);
            let (df, dp) = (split(&distance, true), split(&distance, false));
            Driver {
                input,
                ks: ks_distance(&f, &p),
                ks_two_sided: ks_distance(&df, &dp),
                d: standardised_difference(&f, &p),
                mean_passed: mean(&p),
                mean_failed: mean(&f),
            }
        })
        .collect();
    let strength = |d: &Driver| {
        let max_rho = rho[d.input]
            .iter()
            .chain(&rho_two_sided[d.input])
            .flatten()
            .fold(0.0, |a: f64, r| a.max(r.abs()));
        let ks = [d.ks, d.ks_two_sided]
            .into_iter()
            .flatten()
            .fold(-1.0, f64::max);
        (ks, max_rho)
    };
    ranked.sort_by(|a, b| {
        let (sa, sb) = (strength(a), strength(b));
        sb.0.total_cmp(&sa.0).then(sb.1.total_cmp(&sa.1))
    });
    ranked
}

/// What the failed-against-passed ranking cannot say with `failures` of `cases` failed: a
/// caution when one group has fewer than [`FEW_CASES`], `None` when both are large enough.
fn caution(failures: usize, cases: usize) -> Option<String> {
    let passed = cases - failures;
    let fewer = failures.min(passed);
    let group = if fewer == failures {
        "failed"
    } else {
        "passed"
    };
    match fewer {
        _ if fewer >= FEW_CASES => None,
        0 => Some(format!(
            "{}: there is nothing to compare, and the inputs are ordered by their largest \
             |rho| alone.",
            if failures == 0 {
                "No case failed"
            } else {
                "Every case failed"
            }
        )),
        n => {
            let (cases, they) = if n == 1 {
                ("case", "that case sits")
            } else {
                ("cases", "those cases sit")
            };
            Some(format!(
                "Caution: only {n} {cases} {group}. The ranking then says where {they} among \
                 the others, not what drives the failures; loosen or tighten the criteria (or \
                 run more cases) for a comparison."
            ))
        }
    }
}

/// Below this many failed (or passed) cases the failed-against-passed ranking carries a
/// caution: it then places a handful of cases, it does not compare two distributions.
const FEW_CASES: usize = 10;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_group_is_cautioned_and_an_empty_one_said_so() {
        assert_eq!(caution(10, 30), None);
        assert_eq!(caution(20, 30), None);
        assert!(caution(9, 30)
            .unwrap()
            .starts_with("Caution: only 9 cases failed"));
        assert!(caution(29, 30)
            .unwrap()
            .starts_with("Caution: only 1 case passed"));
        assert!(caution(0, 30).unwrap().starts_with("No case failed"));
        assert!(caution(30, 30).unwrap().starts_with("Every case failed"));
    }

    #[test]
    fn failures_at_both_ends_rank_by_the_distance_from_the_median() {
        // Input 0 fails the cases at both of its ends, input 1 the cases at its top: input 0's
        // KS of the value is 0.5 (half the failures lie below every pass, half above), of the
        // distance from the median 1.
        let n = 40;
        let x0: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let failed: Vec<bool> = (0..n).map(|i| !(10..30).contains(&i)).collect();
        let x1: Vec<f64> = (0..n)
            .map(|i| if failed[i] { 1.0 } else { 0.0 } + 0.01 * ((i * 7) % n) as f64)
            .collect();
        let cases = Cases {
            ids: (0..n as u64).collect(),
            inputs: vec![("both_ends".into(), x0), ("top".into(), x1)],
            constant: Vec::new(),
            metrics: vec![vec![0.0; n]; Metrics::NAMES.len()],
            failed,
        };
        let no_rho = vec![vec![None; Metrics::NAMES.len()]; 2];
        let ranked = rank_drivers(&cases, &no_rho, &no_rho);
        let both = ranked.iter().find(|d| d.input == 0).unwrap();
        assert_eq!(both.ks, Some(0.5));
        assert_eq!(both.ks_two_sided, Some(1.0));
        // Input 1 separates the groups completely by value too: both rank at KS 1.
        let top = ranked.iter().find(|d| d.input == 1).unwrap();
        assert_eq!(top.ks, Some(1.0));
        // An input that separates nothing ranks below them.
        let mut weak = cases;
        weak.inputs[1].1 = (0..n).map(|i| ((i * 13) % n) as f64).collect();
        let ranked = rank_drivers(&weak, &no_rho, &no_rho);
        assert_eq!(ranked[0].input, 0);
    }
}
