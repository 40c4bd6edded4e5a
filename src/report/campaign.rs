//! The campaign report, `DIR/report.html`: the campaign at a glance, failure probabilities,
//! metric histograms, what drives the failures and the time histories, read from a campaign
//! directory (`campaign.toml`, `manifest.json`, the `cases`, `summary` and `series` tables) and
//! a rerun of the nominal case. The tables are printed from the same SQL that `tethermc query`
//! runs, formatted with [`number`], so the page and a query agree digit for digit.

use super::html::{Page, Row};
use super::number;
use super::plot::{Axis, Figure, PlotError, Scale, Shape, BLUE, DARK, PALETTE, RED};
use super::stats::{
    distance_from_median, histogram, ks_distance, mean, spearman, standardised_difference,
};
use crate::campaign::dist::Distribution;
use crate::campaign::layout::{write_atomic, CAMPAIGN_FILE};
use crate::campaign::runner::simulate_case;
use crate::campaign::sampling::nominal_inputs;
use crate::campaign::spec::{Campaign, CampaignError, SkLengths, MASS_ERROR_NAMES};
use crate::campaign::{hold, open_tables, RunRecord, TableError, Tables};
use crate::physics::metrics::Metrics;
use crate::physics::params::{Params, Range};
use crate::physics::recorder::{MemoryRecorder, Sample};
use crate::physics::sim::Unwatched;
use crate::trace::history_fields;
use polars::prelude::*;
use std::path::{Path, PathBuf};

pub use crate::campaign::layout::REPORT_FILE;

/// Sampling of the nominal rerun's history.
pub const NOMINAL_INTERVAL_S: f64 = 10.0;
pub const HISTOGRAM_BINS: usize = 30;
/// How many worst cases the time histories show at most.
pub const WORST_CASES: usize = 3;

/// The flag rows of the summary, as the report prints them.
pub const FLAG_SQL: &str = "SELECT name, failures, count, probability, wilson_low, wilson_high \
                            FROM summary WHERE kind = 'flag'";
/// The status rows of the summary.
pub const STATUS_SQL: &str = "SELECT name, count, probability FROM summary WHERE kind = 'status'";
const CASES_SQL: &str = "SELECT * FROM cases WHERE status = 'ok' ORDER BY case_id";

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    /// Not transparent, so that the exit code sees a bad-input `TableError` in the chain.
    #[error("reading the campaign tables")]
    Table(#[from] TableError),
    #[error("processing the campaign tables")]
    Polars(#[from] PolarsError),
    #[error("{}: {message}", path.display())]
    Manifest { path: PathBuf, message: String },
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("writing {}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Writes `dir/report.html` and returns its path.
pub fn write_report(dir: &Path) -> Result<PathBuf, ReportError> {
    // Held until the page is written: a run that finishes meanwhile waits, then removes a
    // page made of its unfinished tables, so a partial page never outlives its inputs.
    let _held = hold(dir)?;
    let html = render(dir)?;
    let path = dir.join(REPORT_FILE);
    // Through a temporary and a rename: two reports at once do not interleave, and a link
    // standing in the page's place is replaced, not followed to the file it names.
    let io = |source| ReportError::Io {
        path: path.clone(),
        source,
    };
    write_atomic(&path, |tmp| std::fs::write(tmp, &html).map_err(io), io)?;
    Ok(path)
}

/// The report of the campaign in `dir`, as one HTML document.
pub fn render(dir: &Path) -> Result<String, ReportError> {
    // The tables first: a directory that is not there is the user's mistake (exit code 2).
    let tables = open_tables(dir)?;
    let campaign = Campaign::load(&dir.join(CAMPAIGN_FILE))?;
    let manifest = read_manifest(dir)?;
    let cases = Cases::read(&tables)?;
    let nominal = NominalRun::simulate(&campaign);
    let mut page = Page::new(&format!("Campaign report: {}", campaign.name));
    glance(&mut page, &campaign, &manifest, &tables)?;
    failures(&mut page, &campaign, &tables)?;
    histograms(&mut page, &campaign, &cases, &nominal)?;
    drivers(&mut page, &cases, &nominal)?;
    histories(&mut page, &campaign, &tables, &cases, &nominal)?;
    Ok(page.finish())
}

/// The directory's manifest, or before a merge the one made from its finished shards.
fn read_manifest(dir: &Path) -> Result<RunRecord, ReportError> {
    RunRecord::of(dir).ok_or_else(|| ReportError::Manifest {
        path: dir.join("manifest.json"),
        message: "missing or unreadable (and no finished shards)".into(),
    })
}

/// A column as f64, nulls as NaN (booleans as 0 and 1).
fn floats(df: &DataFrame, name: &str) -> PolarsResult<Vec<f64>> {
    let c = df.column(name)?.cast(&DataType::Float64)?;
    Ok(c.f64()?.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

/// The rows of a query result as table rows: floats through [`number`], nulls as "—"; each
/// row's id is `prefix` and its first cell.
fn frame_rows(df: &DataFrame, prefix: &str) -> PolarsResult<Vec<Row>> {
    (0..df.height())
        .map(|i| {
            let cells = df
                .columns()
                .iter()
                .map(|c| {
                    Ok(match c.get(i)? {
                        AnyValue::Null => "—".to_string(),
                        AnyValue::Float64(x) => number(x),
                        AnyValue::String(s) => s.to_string(),
                        other => other.to_string(),
                    })
                })
                .collect::<PolarsResult<Vec<String>>>()?;
            let id = format!("{prefix}{}", cells[0]);
            Ok(Row::new(cells).with_id(id))
        })
        .collect()
}

/// Draws `fig` into the page, described (title and axes) in its alt text.
fn show(page: &mut Page, fig: &Figure, caption: &str) -> Result<(), ReportError> {
    page.figure(&fig.png()?, &fig.description(), caption);
    Ok(())
}

/// A query result as a table, followed by the query.
fn query_table(page: &mut Page, tables: &Tables, id: &str, sql: &str) -> Result<(), ReportError> {
    let df = tables.query(sql)?;
    let header: Vec<&str> = df.columns().iter().map(|c| c.name().as_str()).collect();
    page.table(id, &header, &frame_rows(&df, &format!("{id}-"))?);
    page.query(sql);
    Ok(())
}

/// The cases that ran (status ok), column by column.
struct Cases {
    ids: Vec<u64>,
    /// The inputs that vary from case to case, with the ratios of the tether pairs.
    inputs: Vec<(String, Vec<f64>)>,
    /// The inputs that are the same in every case (a bias fixed at 0): nothing to analyse.
    constant: Vec<String>,
    metrics: Vec<Vec<f64>>,
    failed: Vec<bool>,
}

impl Cases {
    fn read(tables: &Tables) -> Result<Self, ReportError> {
        let df = tables.query(CASES_SQL)?;
        let ids = df.column("case_id")?.cast(&DataType::UInt64)?;
        let ids = ids.u64()?.iter().map(|v| v.unwrap_or(0)).collect();
        let mut inputs: Vec<(String, Vec<f64>)> = tables
            .inputs
            .iter()
            .map(|n| Ok((n.clone(), floats(&df, n)?)))
            .collect::<PolarsResult<_>>()?;
        for (a, b, name) in tether_ratios(&tables.inputs) {
            let ratio = inputs[a].1.iter().zip(&inputs[b].1).map(|(x, y)| x / y);
            let ratio = ratio.collect();
            inputs.push((name, ratio));
        }
        let (inputs, constant): (Vec<_>, Vec<_>) = inputs.into_iter().partition(|(_, x)| {
            let mut finite = x.iter().filter(|v| v.is_finite());
            let first = finite.next();
            finite.any(|v| Some(v) != first)
        });
        let constant = constant.into_iter().map(|(name, _)| name).collect();
        let metrics = Metrics::NAMES
            .iter()
            .map(|n| floats(&df, n))
            .collect::<PolarsResult<_>>()?;
        let failed = floats(&df, "failed")?.iter().map(|&f| f == 1.0).collect();
        Ok(Cases {
            ids,
            inputs,
            constant,
            metrics,
            failed,
        })
    }

    fn metric(&self, name: &str) -> &[f64] {
        let j = Metrics::NAMES.iter().position(|n| *n == name);
        &self.metrics[j.unwrap_or_else(|| panic!("{name} is not a metric"))]
    }

    fn len(&self) -> usize {
        self.ids.len()
    }

    fn failures(&self) -> usize {
        self.failed.iter().filter(|&&f| f).count()
    }
}

/// The nominal case rerun: its inputs, metrics and history (`None` when it errors).
struct NominalRun {
    /// The nominal value of every input (by name), the tether ratios among them.
    inputs: Vec<(String, f64)>,
    run: Result<(Metrics, Vec<Sample>), String>,
}

impl NominalRun {
    fn simulate(c: &Campaign) -> Self {
        let ci = nominal_inputs(c);
        let names = c.input_names();
        let mut inputs: Vec<(String, f64)> = names.iter().cloned().zip(ci.values.clone()).collect();
        for (a, b, name) in tether_ratios(&names) {
            inputs.push((name, inputs[a].1 / inputs[b].1));
        }
        let mut rec = MemoryRecorder::every(NOMINAL_INTERVAL_S);
        let run = simulate_case(c, ci, &mut rec, &Unwatched)
            .map(|(r, _)| (r.metrics, rec.samples))
            .map_err(|(_, message)| message);
        NominalRun { inputs, run }
    }

    /// The nominal value of the input `name` (NaN for one the campaign does not have).
    fn input(&self, name: &str) -> f64 {
        self.inputs
            .iter()
            .find(|(n, _)| n == name)
            .map_or(f64::NAN, |(_, v)| *v)
    }

    fn metric(&self, name: &str) -> Option<f64> {
        let (m, _) = self.run.as_ref().ok()?;
        m.columns().find(|(n, _)| *n == name)?.1
    }

    /// The nominal history of a `series` column: (t_s, value).
    fn history(&self, column: &str) -> Vec<(f64, f64)> {
        let Ok((_, samples)) = &self.run else {
            return Vec::new();
        };
        samples
            .iter()
            .filter_map(|s| {
                let fields = history_fields(s);
                let v = fields.iter().find(|(n, _)| *n == column)?.1;
                Some((s.t_s, v))
            })
            .collect()
    }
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

/// The same property of both tethers, as parameter names: where both are dispersed, their
/// ratio is an input of the driver analysis too. What one tether has that the other has not
/// moves m2 along the line (EA1 5 % above EA2 alone sets it oscillating and, in
/// station-keeping, holds it off the C.M.), which neither value shows alone.
const TETHER_PAIRS: [(&str, &str); 4] = [
    ("ea1_n", "ea2_n"),
    ("reel_speed_factor1", "reel_speed_factor2"),
    ("damper_k1_n_per_m", "damper_k2_n_per_m"),
    ("damper_b1_n_s_per_m", "damper_b2_n_s_per_m"),
];

/// The ratios of [`TETHER_PAIRS`] among the inputs `names`: (index of tether 1's, index of
/// tether 2's, the ratio's name `a/b`).
fn tether_ratios(names: &[String]) -> Vec<(usize, usize, String)> {
    let at = |name: &str| names.iter().position(|n| n == name);
    TETHER_PAIRS
        .iter()
        .filter_map(|(a, b)| Some((at(a)?, at(b)?, format!("{a}/{b}"))))
        .collect()
}

/// An input's axis label: its name with the unit of the parameter it disperses (a ratio of
/// two has none).
fn input_label(name: &str) -> String {
    match Params::table().iter().find(|s| s.name == name) {
        Some(spec) if spec.unit != "-" => format!("{name} ({})", spec.unit),
        _ => name.to_string(),
    }
}

fn glance(
    page: &mut Page,
    c: &Campaign,
    manifest: &RunRecord,
    tables: &Tables,
) -> Result<(), ReportError> {
    page.section("glance", "The campaign at a glance");
    let figures = &manifest.figures;
    let field = |value: Option<f64>| value.map_or("—".to_string(), number);
    let sensor = c.sensor.as_ref().map_or("perfect".to_string(), |s| {
        let noise: Vec<String> = s
            .noise_sds()
            .iter()
            .map(|(name, sd)| format!("{name} = {}", number(*sd)))
            .collect();
        format!(
            "sampled at {} Hz and held; white noise, 1 sd per sample (each tether's length \
             apart): {}; biases drawn once per case (see Dispersions)",
            number(s.rate_hz),
            noise.join(", ")
        )
    });
    let lengths = match c.sk_lengths {
        SkLengths::Design => "design (l_sk as given)",
        SkLengths::Trimmed { .. } => {
            "trimmed to the estimated masses, l_sk2 = l_sk1 m1_est / m3_est (the estimate errors \
             under Dispersions)"
        }
    };
    let rows = [
        ("campaign", c.name.clone()),
        ("scenario", c.scenario.name().to_string()),
        ("cases", c.cases.to_string()),
        ("seed", c.seed.to_string()),
        ("sampling", c.sampling.name().to_string()),
        ("duration of each case (s)", number(c.duration_s)),
        (
            "integrator",
            format!(
                "rtol {}, {}; a case stops (timeout) after {} RHS evaluations{}",
                number(c.rtol),
                if c.max_step_s.is_finite() {
                    format!("steps of at most {} s", number(c.max_step_s))
                } else {
                    "no step limit".to_string()
                },
                c.max_rhs_evals,
                if c.max_case_wall_s.is_finite() {
                    format!(" or {} s of wall time", number(c.max_case_wall_s))
                } else {
                    String::new()
                }
            ),
        ),
        ("sensors", sensor),
        ("station-keeping lengths", lengths.to_string()),
        ("wall time (s)", field(figures.wall_s)),
        ("threads", field(figures.threads.map(|t| t as f64))),
        (
            "tethermc version",
            figures.tethermc_version.clone().unwrap_or("—".to_string()),
        ),
    ];
    let rows: Vec<Row> = rows
        .into_iter()
        .map(|(k, v)| Row::new(vec![k.to_string(), v]))
        .collect();
    page.table("campaign", &["", "value"], &rows);
    if let Some((done, count)) = manifest.partial_shards() {
        let begun = manifest.cases_in_unfinished_shards();
        let others = if begun > 0 {
            format!(" and the {begun} the others have finished so far")
        } else {
            String::new()
        };
        page.paragraph(&format!(
            "Partial: a sharded run with {done} of {count} shards finished; every table and \
             figure below holds only their cases{others}, not the {} of the campaign.",
            c.cases
        ));
    } else if let Some((done, total)) = manifest.partial_run() {
        page.paragraph(&format!(
            "Partial: an unfinished run with {done} of its {total} cases done; every table and \
             figure below holds only those (the worst cases' traces come when it finishes)."
        ));
    }

    page.heading("Fixed away from the design ([set])");
    let set = c.set_values();
    if set.is_empty() {
        page.paragraph("Nothing: every parameter that is not dispersed has its design value.");
    } else {
        let rows: Vec<Row> = set
            .iter()
            .map(|(spec, value, design)| {
                let shown = |v: f64| match spec.range {
                    Range::Flag => (if v != 0.0 { "true" } else { "false" }).to_string(),
                    _ => number(v),
                };
                let value = match c.varies(spec) {
                    Some(how) => format!("{}, {how}", shown(*value)),
                    None => shown(*value),
                };
                Row::new(vec![
                    input_label(spec.name),
                    value,
                    shown(*design),
                    spec.doc.to_string(),
                ])
                .with_id(format!("set-{}", spec.name))
            })
            .collect();
        page.table(
            "set",
            &[
                "parameter",
                "value in every case",
                "design value",
                "meaning",
            ],
            &rows,
        );
    }

    page.heading("Dispersions");
    let nominal = nominal_inputs(c);
    let row = |name: &str, dist: &Distribution, applied: &str, nominal: f64| {
        let fields: Vec<String> = dist
            .fields()
            .iter()
            .map(|(k, v)| format!("{k} = {}", number(*v)))
            .collect();
        Row::new(vec![
            input_label(name),
            dist.kind().to_string(),
            fields.join(", "),
            applied.to_string(),
            number(nominal),
        ])
        .with_id(format!("dispersion-{name}"))
    };
    let mut rows: Vec<Row> = c
        .dispersions
        .iter()
        .zip(&nominal.values)
        .map(|(d, nominal)| {
            let applied = if d.relative {
                "factor on nominal"
            } else {
                "absolute"
            };
            row(&d.name, &d.dist, applied, *nominal)
        })
        .collect();
    // The other sampled inputs: the sensors' biases and the mass estimate errors.
    if let Some(s) = &c.sensor {
        for (name, dist) in s.biases() {
            rows.push(row(name, dist, "added to the measurement", 0.0));
        }
    }
    if let SkLengths::Trimmed { mass_error } = &c.sk_lengths {
        for name in MASS_ERROR_NAMES {
            rows.push(row(
                name,
                mass_error,
                "relative error: m_est = m (1 + e)",
                0.0,
            ));
        }
    }
    page.table(
        "dispersions",
        &[
            "input",
            "distribution",
            "parameters",
            "applied as",
            "nominal",
        ],
        &rows,
    );

    page.heading("Cases per status");
    query_table(page, tables, "status", STATUS_SQL)
}

fn failures(page: &mut Page, c: &Campaign, tables: &Tables) -> Result<(), ReportError> {
    page.section("failures", "Failure probability per flag");
    let k = &c.criteria;
    let longer = if k.slack_max_duration_s > 0.0 {
        format!(" for longer than {} s", number(k.slack_max_duration_s))
    } else {
        String::new()
    };
    page.paragraph(&format!(
        "A case raises flag_slack when a tether goes slack after {} s{longer}; \
         flag_overtension when a tension exceeds {} N; flag_libration when |theta| exceeds {} \
         deg after the transition (station-keeping: over the whole run); flag_microg when the \
         residual acceleration (RMS over the end window) exceeds {} g; flag_unsettled when it \
         never settles. failed: any flag raised. Intervals are 95 % Wilson score intervals over \
         the cases that ran.",
        number(k.slack_grace_s),
        number(k.overtension_n),
        number(k.libration_deg),
        number(k.microg_g)
    ));
    let df = tables.query(FLAG_SQL)?;
    let names: Vec<String> = df
        .column("name")?
        .str()?
        .iter()
        .map(|s| {
            s.unwrap_or_default()
                .trim_start_matches("flag_")
                .to_string()
        })
        .collect();
    let p = floats(&df, "probability")?;
    let (lo, hi) = (floats(&df, "wilson_low")?, floats(&df, "wilson_high")?);
    let x = |i: usize| i as f64;
    let bars = (0..p.len())
        .map(|i| (x(i) - 0.35, x(i) + 0.35, p[i]))
        .collect();
    let whiskers = (0..p.len()).map(|i| (x(i), lo[i], hi[i])).collect();
    let fig = Figure::new(
        "Failure probability per flag, with its 95 % Wilson interval",
        Axis::categorical("flag", names),
        Axis::linear("probability of failure"),
    )
    .layer(Shape::Bars(bars), BLUE, "probability")
    .layer(Shape::ErrorBars(whiskers), DARK, "95 % interval");
    show(
        page,
        &fig,
        "Fraction of the cases that raise each flag; whiskers: 95 % Wilson interval.",
    )?;
    query_table(page, tables, "flags", FLAG_SQL)
}

/// A histogram of the report: which metrics (summed), how to label and scale them.
struct HistogramSpec {
    metrics: &'static [&'static str],
    title: &'static str,
    label: &'static str,
    scale: Scale,
    /// What a missing value means, for the caption.
    missing: &'static str,
}

const HISTOGRAMS: [HistogramSpec; 5] = [
    HistogramSpec {
        metrics: &["settling_time_s"],
        title: "Settling time",
        label: "settling time (s)",
        scale: Scale::Linear,
        missing: "never settled",
    },
    HistogramSpec {
        metrics: &["residual_accel_rms_g"],
        title: "Residual acceleration at the g-laboratory (RMS over the end window)",
        label: "residual acceleration |a_lab|, RMS (g)",
        scale: Scale::Log,
        missing: "no value",
    },
    HistogramSpec {
        metrics: &["tension_min_1_n"],
        title: "Minimum tension in tether 1",
        label: "minimum tension T1 (N)",
        scale: Scale::Linear,
        missing: "no value",
    },
    HistogramSpec {
        metrics: &["tension_min_2_n"],
        title: "Minimum tension in tether 2",
        label: "minimum tension T2 (N)",
        scale: Scale::Linear,
        missing: "no value",
    },
    HistogramSpec {
        metrics: &["slack_time_1_s", "slack_time_2_s"],
        title: "Slack time, tethers 1 and 2 together",
        label: "total slack time (s)",
        scale: Scale::Linear,
        missing: "no value",
    },
];

/// Histogram bars of `values` on `scale`: equal bins in plot coordinates.
fn histogram_bars(values: &[f64], scale: Scale) -> Vec<(f64, f64, f64)> {
    let u: Vec<f64> = values
        .iter()
        .map(|&v| scale.forward(v))
        .filter(|u| u.is_finite())
        .collect();
    let (mut lo, mut hi) = u
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if u.is_empty() {
        return Vec::new();
    }
    // All equal: one bar of unit width, from 0 when they are all 0 (no slack anywhere), so
    // that the axis shows no negative durations.
    let bins = if lo == hi {
        (lo, hi) = if lo == 0.0 {
            (0.0, 1.0)
        } else {
            (lo - 0.5, hi + 0.5)
        };
        1
    } else {
        HISTOGRAM_BINS
    };
    let width = (hi - lo) / bins as f64;
    histogram(&u, lo, hi, bins)
        .into_iter()
        .enumerate()
        .map(|(k, n)| {
            let edge = |k: usize| scale.inverse(lo + k as f64 * width);
            (edge(k), edge(k + 1), n as f64)
        })
        .collect()
}

fn histograms(
    page: &mut Page,
    c: &Campaign,
    cases: &Cases,
    nominal: &NominalRun,
) -> Result<(), ReportError> {
    page.section("histograms", "Distributions of the key metrics");
    if let Err(e) = &nominal.run {
        page.paragraph(&format!(
            "The nominal case failed to run, so it is not marked: {e}"
        ));
    }
    for spec in &HISTOGRAMS {
        let values: Vec<f64> = (0..cases.len())
            .map(|i| spec.metrics.iter().map(|m| cases.metric(m)[i]).sum())
            .collect();
        let nominal_value: Option<f64> = spec
            .metrics
            .iter()
            .map(|m| nominal.metric(m))
            .sum::<Option<f64>>();
        let mut fig = Figure::new(
            &format!("{}: {} cases", spec.title, cases.len()),
            Axis::new(spec.label, spec.scale),
            Axis::linear("cases"),
        )
        .layer(Shape::Bars(histogram_bars(&values, spec.scale)), BLUE, "");
        if let Some(v) = nominal_value {
            fig = fig.layer(
                Shape::VLine(v),
                DARK,
                &format!("nominal case: {}", number(v)),
            );
        }
        if spec.scale == Scale::Log {
            let req = c.criteria.microg_g;
            fig = fig.layer(
                Shape::VLine(req),
                RED,
                &format!("requirement {} g", number(req)),
            );
        }
        let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        let missing = values.len() - finite.len();
        let mut caption = format!("{}: histogram over the cases that ran", spec.title);
        if let [first, rest @ ..] = finite.as_slice() {
            if rest.iter().all(|v| v == first) {
                caption += &format!("; every one at {}", number(*first));
            }
        }
        if missing > 0 {
            caption += &format!("; {missing} cases {} (not shown)", spec.missing);
        }
        if nominal_value.is_none() {
            caption += "; the nominal case has no value";
        }
        if spec.scale == Scale::Log {
            let at = if c.rtol == 1e-9 {
                "the campaign ran at the default rtol 1e-9, at which".to_string()
            } else {
                format!(
                    "the campaign ran at rtol {}; at the default 1e-9",
                    number(c.rtol)
                )
            };
            caption += &format!(
                "; {at} the figures agree with rtol 1e-12 to about 0.1 % (README, \"How small \
                 a micro-g the figures resolve\")"
            );
        }
        show(page, &fig, &caption)?;
    }
    Ok(())
}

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

fn drivers(page: &mut Page, cases: &Cases, nominal: &NominalRun) -> Result<(), ReportError> {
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
    let header: Vec<&str> = std::iter::once("metric")
        .chain(cases.inputs.iter().map(|(n, _)| n.as_str()))
        .collect();
    // rho[input][metric], of the input's value and then of its distance from its median.
    let correlations = |transform: fn(&[f64]) -> Vec<f64>| -> Vec<Vec<Option<f64>>> {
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

    page.heading("Failed against passed cases, ranked");
    let ranked = rank_drivers(cases, &rho, &rho_two_sided);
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

    if let [a, b, ..] = ranked.as_slice() {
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

/// A quantity of the time histories: its `series` column, label and scale.
const HISTORIES: [(&str, &str, &str, Scale); 5] = [
    (
        "theta_deg",
        "Libration angle",
        "libration angle θ (deg)",
        Scale::Linear,
    ),
    (
        "eps_m",
        "Lateral displacement of m2",
        "lateral displacement ε (m)",
        Scale::Linear,
    ),
    (
        "l1_m",
        "Tether 1 length",
        "tether 1 length l1 (m)",
        Scale::Linear,
    ),
    (
        "T1_N",
        "Tension in tether 1",
        "tension in tether 1 T1 (N)",
        Scale::Linear,
    ),
    (
        "a_lab_g",
        "Residual acceleration at the g-laboratory",
        "residual acceleration |a_lab| (g)",
        Scale::Log,
    ),
];

/// The worst cases, each with why: highest residual micro-g, longest (or no) settling, lowest
/// minimum tension in tether 1.
fn worst_cases(cases: &Cases) -> Vec<(u64, String)> {
    let pick = |metric: &str, key: fn(f64) -> f64| {
        let v = cases.metric(metric);
        (0..cases.len())
            .max_by(|&a, &b| key(v[a]).total_cmp(&key(v[b])).then(b.cmp(&a)))
            .map(|i| cases.ids[i])
    };
    let candidates = [
        (
            pick("residual_accel_rms_g", |v| v),
            "highest residual micro-g",
        ),
        (
            pick("settling_time_s", |v| {
                if v.is_nan() {
                    f64::INFINITY
                } else {
                    v
                }
            }),
            "longest settling",
        ),
        (
            pick("tension_min_1_n", |v| -v),
            "lowest tension in tether 1",
        ),
    ];
    // A case worst by several criteria is drawn once, with every reason.
    let mut out: Vec<(u64, Vec<&'static str>)> = Vec::new();
    for (id, why) in candidates {
        let Some(id) = id else { continue };
        match out.iter_mut().find(|(o, _)| *o == id) {
            Some((_, reasons)) => reasons.push(why),
            None => out.push((id, vec![why])),
        }
    }
    out.truncate(WORST_CASES);
    out.into_iter()
        .map(|(id, reasons)| (id, reasons.join(" and ")))
        .collect()
}

fn histories(
    page: &mut Page,
    c: &Campaign,
    tables: &Tables,
    cases: &Cases,
    nominal: &NominalRun,
) -> Result<(), ReportError> {
    page.section("histories", "Time histories");
    let Some(series) = &tables.series else {
        page.paragraph("No series.parquet in this campaign (traces.series_interval_s = 0).");
        return Ok(());
    };
    let quantile = |q: f64, name: &str, suffix: &str| {
        col(name)
            .quantile(lit(q), QuantileMethod::Linear)
            .alias(format!("{name}{suffix}"))
    };
    let aggs: Vec<Expr> = HISTORIES
        .iter()
        .flat_map(|(name, ..)| [quantile(0.05, name, "_p05"), quantile(0.95, name, "_p95")])
        .collect();
    let envelope = series
        .clone()
        .group_by([col("t_s")])
        .agg(aggs)
        .sort(["t_s"], Default::default())
        .collect()?;
    let t = floats(&envelope, "t_s")?;
    let worst = worst_cases(cases);
    let mut worst_series = Vec::new();
    for (id, _) in &worst {
        let df = series
            .clone()
            .filter(col("case_id").eq(lit(*id)))
            .sort(["t_s"], Default::default())
            .collect()?;
        worst_series.push(df);
    }
    let who: Vec<String> = worst
        .iter()
        .map(|(id, why)| format!("case {id} ({why})"))
        .collect();
    let listed = if who.is_empty() {
        "none".to_string()
    } else {
        who.join(", ")
    };
    let drawn = match &nominal.run {
        Ok(_) => format!(
            "The nominal case (rerun, sampled every {} s) and the worst cases: {listed}",
            number(NOMINAL_INTERVAL_S)
        ),
        Err(e) => format!(
            "The worst cases: {listed} (the nominal case is not drawn: it failed to run, {e})"
        ),
    };
    page.paragraph(&format!(
        "{drawn}; over the band between the 5th and 95th percentiles of all cases at each \
         instant (series.parquet, every {} s). The worst cases and the band come from those \
         samples: motion faster than them (m2 ringing along the line, a period near 50 s at \
         the station-keeping lengths) shows aliased, as jagged lines; a case's MCAP trace holds \
         it at the trace rate (traces/, when the campaign traced the case; `tethermc replay DIR \
         --case N` writes one for any case).",
        number(c.traces.series_interval_s)
    ));
    for (name, title, label, scale) in HISTORIES {
        let (lo, hi) = (
            floats(&envelope, &format!("{name}_p05"))?,
            floats(&envelope, &format!("{name}_p95"))?,
        );
        let band = (0..t.len()).map(|i| (t[i], lo[i], hi[i])).collect();
        let mut fig = Figure::new(
            &format!("{title}: nominal, worst cases and the p5-p95 envelope"),
            Axis::linear("time (s)"),
            Axis::new(label, scale),
        )
        .layer(Shape::Band(band), BLUE, "p5-p95 of all cases");
        for (k, (df, who)) in worst_series.iter().zip(&who).enumerate() {
            let points = floats(df, "t_s")?
                .into_iter()
                .zip(floats(df, name)?)
                .collect();
            fig = fig.layer(Shape::Line(points), PALETTE[k % PALETTE.len()], who);
        }
        fig = fig.layer(Shape::Line(nominal.history(name)), DARK, "nominal");
        if scale == Scale::Log {
            let req = c.criteria.microg_g;
            fig = fig.layer(
                Shape::HLine(req),
                RED,
                &format!("requirement {} g", number(req)),
            );
        }
        show(page, &fig, &format!("{title} against time."))?;
    }
    Ok(())
}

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

    #[test]
    fn a_case_worst_by_two_criteria_is_drawn_once_with_both_reasons() {
        let mut metrics = vec![vec![0.0; 3]; Metrics::NAMES.len()];
        let mut put = |name: &str, v: [f64; 3]| {
            let j = Metrics::NAMES.iter().position(|n| *n == name).unwrap();
            metrics[j] = v.to_vec();
        };
        put("residual_accel_rms_g", [3e-8, 1e-8, 2e-8]);
        put("settling_time_s", [100.0, f64::NAN, 200.0]);
        put("tension_min_1_n", [5.0, 1.0, 4.0]);
        let cases = Cases {
            ids: vec![10, 11, 12],
            inputs: Vec::new(),
            constant: Vec::new(),
            metrics,
            failed: vec![false; 3],
        };
        assert_eq!(
            worst_cases(&cases),
            [
                (10, "highest residual micro-g".to_string()),
                (
                    11,
                    "longest settling and lowest tension in tether 1".to_string()
                )
            ]
        );
    }

    #[test]
    fn equal_values_make_one_unit_bar_that_starts_at_zero_for_zeros() {
        assert_eq!(histogram_bars(&[0.0; 3], Scale::Linear), [(0.0, 1.0, 3.0)]);
        assert_eq!(
            histogram_bars(&[2.0, 2.0], Scale::Linear),
            [(1.5, 2.5, 2.0)]
        );
        let bars = histogram_bars(&[0.0, 1.0, 2.0, 4.0], Scale::Linear);
        assert_eq!(bars.len(), HISTOGRAM_BINS);
        assert_eq!((bars[0].0, bars[HISTOGRAM_BINS - 1].1), (0.0, 4.0));
        assert_eq!(bars.iter().map(|b| b.2).sum::<f64>(), 4.0);
    }
}
