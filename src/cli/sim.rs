//! `tethermc sim`: one run of a scenario, its metrics on stdout, optionally its history as an
//! MCAP trace and a CSV table.

use super::{table, UsageError};
use anyhow::Context;
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tethermc::campaign::guard::{Output, OutputKind};
use tethermc::campaign::layout::temp_path;
use tethermc::campaign::spec::MAX_TRACE_SAMPLES;
use tethermc::physics::metrics::Metrics;
use tethermc::physics::microg::Bands;
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::Recorder;
use tethermc::physics::sim::{simulate, RunResult, SimError, SimOptions, ToleranceScale};
use tethermc::physics::stepping::Method;
use tethermc::trace::{CsvRecorder, McapRecorder, RunInfo, Tee, TraceError};

#[derive(Debug, clap::Args)]
pub struct SimArgs {
    /// deployment, stationkeeping or crawl (the crawler's variable-g profile)
    scenario: Scenario,
    /// Simulated time [default: the scenario's, 20000 s for deployment and crawl, 14000 s
    /// for stationkeeping]
    #[arg(long, value_name = "S", value_parser = positive_finite)]
    duration_s: Option<f64>,
    /// Sets a parameter (see `tethermc params`); repeatable, or comma-separated
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_assignment, value_delimiter = ',')]
    set: Vec<Assignment>,
    /// Writes the history as an MCAP trace (Foxglove)
    #[arg(long, value_name = "FILE.mcap")]
    trace: Option<PathBuf>,
    /// Writes the sampled history as CSV
    #[arg(long, value_name = "FILE.csv")]
    csv: Option<PathBuf>,
    /// Replaces a --trace or --csv FILE that is not tethermc's trace or history (never a
    /// campaign's file)
    #[arg(long)]
    force: bool,
    /// Sample rate of --trace and --csv
    #[arg(long, value_name = "R", default_value_t = 1.0, value_parser = positive_finite)]
    trace_rate_hz: f64,
    /// Prints the metrics as one JSON object
    #[arg(long)]
    json: bool,
    /// Relative tolerance of the integrator [default: 1e-9]
    #[arg(long, value_name = "X", value_parser = positive_finite)]
    rtol: Option<f64>,
    /// Longest integration step [default: unlimited]
    #[arg(long, value_name = "S", value_parser = positive)]
    max_step_s: Option<f64>,
    /// The length that scales the absolute tolerances (MODEL.md, "Tolerances")
    #[arg(long, value_enum, default_value_t = Scale::Current)]
    tolerance_scale: Scale,
    /// The integration method (auto: DOPRI5 where a noisy sensor's samples bound the steps;
    /// `sim` has no sensor, so DOP853)
    #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
    method: MethodArg,
}

/// [`Method`] on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum MethodArg {
    Auto,
    /// Dormand-Prince 8(5,3), the reference
    Dop853,
    /// Dormand-Prince 5(4)
    Dopri5,
}

/// [`ToleranceScale`] on the command line.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum Scale {
    /// The shortest commanded length as it is now
    Current,
    /// The shortest commanded length at the start (version 0.5.0)
    Start,
}

/// One `--set NAME=VALUE`.
#[derive(Debug, Clone)]
struct Assignment {
    name: String,
    value: Value,
}

/// What `--set` gives a parameter: a number, or true/false for a flag.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Value {
    Number(f64),
    Flag(bool),
}

impl fmt::Display for Assignment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.value {
            Value::Number(v) => write!(f, "{}={v}", self.name),
            Value::Flag(on) => write!(f, "{}={on}", self.name),
        }
    }
}

fn parse_assignment(arg: &str) -> Result<Assignment, String> {
    let (name, value) = arg
        .split_once('=')
        .ok_or_else(|| format!("expected NAME=VALUE, e.g. m1_kg=90000, got '{arg}'"))?;
    let name = name.trim();
    if name.is_empty() {
        return Err(format!("missing parameter name in '{arg}'"));
    }
    // Flags take true/false as in a campaign's `[set]`, or 1/0.
    let value = match value.trim() {
        "true" => Value::Flag(true),
        "false" => Value::Flag(false),
        v => Value::Number(v.parse().map_err(|_| {
            format!("value '{value}' of {name} is not a number (or true/false for a flag)")
        })?),
    };
    Ok(Assignment {
        name: name.to_string(),
        value,
    })
}

fn positive(arg: &str) -> Result<f64, String> {
    match arg.parse::<f64>() {
        Ok(v) if v > 0.0 => Ok(v),
        _ => Err(format!("'{arg}' is not a positive number")),
    }
}

fn positive_finite(arg: &str) -> Result<f64, String> {
    positive(arg).and_then(|v| {
        v.is_finite()
            .then_some(v)
            .ok_or_else(|| format!("'{arg}' is not finite"))
    })
}

/// The scenario's parameters with every `--set` applied, checked as a whole.
fn resolve_params(scenario: Scenario, sets: &[Assignment]) -> Result<Params, UsageError> {
    let mut p = Params::nominal(scenario);
    for (i, a) in sets.iter().enumerate() {
        // Given twice, or with another name for the same parameter: which one is meant?
        if let Some(earlier) = sets[..i].iter().find(|b| same_parameter(&a.name, &b.name)) {
            return Err(UsageError::Option(if earlier.name == a.name {
                format!(
                    "--set {a}: {} is set twice ({earlier} and {a}); give it once",
                    a.name
                )
            } else {
                format!(
                    "--set {a}: {} and {} set the same parameter; give only one",
                    earlier.name, a.name
                )
            }));
        }
        match a.value {
            Value::Number(v) => p.set(&a.name, v),
            Value::Flag(on) => p.set_flag(&a.name, on),
        }
        .map_err(|source| UsageError::Set {
            arg: a.to_string(),
            source,
        })?;
    }
    p.validate()?;
    Ok(p)
}

/// Whether two `--set` names write the same parameter (unknown names are left to `set`).
fn same_parameter(a: &str, b: &str) -> bool {
    let spec = |name: &str| Params::table().iter().find(|s| s.name == name);
    a == b || matches!((spec(a), spec(b)), (Some(x), Some(y)) if x.overlaps(y))
}

fn options(args: &SimArgs) -> SimOptions {
    let mut opts = SimOptions::for_scenario(args.scenario);
    opts.duration_s = args.duration_s.unwrap_or(opts.duration_s);
    opts.rtol = args.rtol.unwrap_or(opts.rtol);
    opts.max_step_s = args.max_step_s.unwrap_or(opts.max_step_s);
    opts.tolerance_scale = match args.tolerance_scale {
        Scale::Current => ToleranceScale::Current,
        Scale::Start => ToleranceScale::Start,
    };
    opts.method = match args.method {
        MethodArg::Auto => Method::Auto,
        MethodArg::Dop853 => Method::Dop853,
        MethodArg::Dopri5 => Method::Dopri5,
    };
    opts
}

pub fn run(args: &SimArgs) -> anyhow::Result<()> {
    let scenario = args.scenario;
    let params = resolve_params(scenario, &args.set)?;
    warn_of_unused_sets(args);
    let opts = options(args);
    note_short_run(&params, &opts);
    let info = RunInfo {
        scenario,
        params: &params,
        options: &opts,
    };
    check_trace_size(args, &opts)?;
    let interval_s = 1.0 / args.trace_rate_hz;
    let (trace, csv) = out_files(args)?;
    let mut mcap = opened(trace, |p| McapRecorder::create(p, interval_s, &info))?;
    let mut csv = opened(csv, |p| CsvRecorder::create(p, interval_s)).inspect_err(|_| {
        if let Some((f, _)) = &mcap {
            let _ = std::fs::remove_file(f.temp());
        }
    })?;

    let started = Instant::now();
    let result = simulate_into(&params, scenario, &opts, &mut mcap, &mut csv);
    let wall_s = started.elapsed().as_secs_f64();

    // The files are closed even when the run failed: a partial history shows where it broke.
    // The simulation error, if any, is the one reported.
    let closed = close(mcap, csv, result.as_ref().ok().map(|r| &r.metrics));
    let result = match result {
        Ok(r) => r,
        // Options and parameters are the user's to fix; the run did not start.
        Err(e @ (SimError::Params(_) | SimError::Options(_))) => return Err(e.into()),
        Err(e) => {
            return Err(anyhow::Error::new(e).context(format!("{scenario} simulation failed")))
        }
    };
    closed?;

    if args.json {
        println!("{}", serde_json::to_string_pretty(&result.metrics)?);
    } else {
        print!("{}", header(args, &opts, wall_s));
        println!();
        print!("{}", metrics_table(&result.metrics));
    }
    Ok(())
}

/// A warning for each `--set` the scenario does not use.
fn warn_of_unused_sets(args: &SimArgs) {
    let scenario = args.scenario;
    for a in &args.set {
        if !scenario.uses(&a.name) {
            eprintln!(
                "warning: --set {a}: the {} scenario does not use {}",
                scenario.name(),
                a.name
            );
        }
    }
}

/// A note when the run is shorter than the window of the residual acceleration figures.
fn note_short_run(params: &Params, opts: &SimOptions) {
    if opts.duration_s < params.accel_window_s {
        eprintln!(
            "note: the run ({} s) is shorter than accel_window_s ({} s): the residual \
             acceleration figures cover the whole run",
            opts.duration_s, params.accel_window_s
        );
    }
}

/// Refuses a trace or CSV history of more than [`MAX_TRACE_SAMPLES`] samples.
fn check_trace_size(args: &SimArgs, opts: &SimOptions) -> anyhow::Result<()> {
    let samples = opts.duration_s * args.trace_rate_hz;
    if (args.trace.is_some() || args.csv.is_some()) && samples > MAX_TRACE_SAMPLES {
        return Err(UsageError::Option(format!(
            "--trace-rate-hz {:?} over {:?} s is {samples:.3e} samples; at most \
             {MAX_TRACE_SAMPLES:.0} (--trace-rate-hz <= {} for this run)",
            args.trace_rate_hz,
            opts.duration_s,
            MAX_TRACE_SAMPLES / opts.duration_s
        ))
        .into());
    }
    Ok(())
}

/// The `--trace` and `--csv` files, refused when they are one file.
fn out_files(args: &SimArgs) -> anyhow::Result<(Option<OutFile<'_>>, Option<OutFile<'_>>)> {
    let trace = out_file(
        args.trace.as_deref(),
        "--trace",
        OutputKind::Trace,
        args.force,
    )?;
    let csv = out_file(
        args.csv.as_deref(),
        "--csv",
        OutputKind::CsvHistory,
        args.force,
    )?;
    if let (Some(t), Some(c)) = (&trace, &csv) {
        if t.target == c.target {
            return Err(UsageError::Option(format!(
                "--trace {} and --csv {} name one file; give each its own",
                t.given.display(),
                c.given.display()
            ))
            .into());
        }
    }
    Ok((trace, csv))
}

/// The run, recorded into the trace and the CSV history that are open.
fn simulate_into(
    params: &Params,
    scenario: Scenario,
    opts: &SimOptions,
    mcap: &mut Option<(OutFile, McapRecorder)>,
    csv: &mut Option<(OutFile, CsvRecorder)>,
) -> Result<RunResult, SimError> {
    let mut sinks: Vec<&mut dyn Recorder> = Vec::new();
    if let Some((_, r)) = mcap {
        sinks.push(r);
    }
    if let Some((_, r)) = csv {
        sinks.push(r);
    }
    simulate(params, scenario, opts, &mut Tee::new(sinks))
}

/// An output file of the run: the path as given, for messages, and the file it names
/// ([`Output::check`]), written under a temporary name and renamed into place when closed.
struct OutFile<'a> {
    given: &'a Path,
    target: PathBuf,
}

impl OutFile<'_> {
    fn temp(&self) -> PathBuf {
        temp_path(&self.target)
    }

    /// Puts the finished temporary in place, or removes it when `finished` failed.
    fn close(&self, finished: Result<(), TraceError>) -> anyhow::Result<()> {
        let failed = || format!("cannot write {}", self.given.display());
        let renamed = finished
            .map_err(anyhow::Error::from)
            .and_then(|()| std::fs::rename(self.temp(), &self.target).map_err(Into::into));
        if renamed.is_err() {
            let _ = std::fs::remove_file(self.temp());
        }
        renamed.with_context(failed)
    }
}

/// The output file `path` of `option`, checked before anything is written.
fn out_file<'a>(
    path: Option<&'a Path>,
    option: &str,
    kind: OutputKind,
    force: bool,
) -> anyhow::Result<Option<OutFile<'a>>> {
    path.map(|given| {
        let output = Output {
            path: given,
            kind,
            force,
            owned: None,
            source: None,
        };
        let target = output
            .check()
            .map_err(|e| super::refused_output(option, e))?;
        Ok(OutFile { given, target })
    })
    .transpose()
}

/// Opens the recorder of an optional output file on its temporary.
fn opened<'a, R>(
    file: Option<OutFile<'a>>,
    open: impl FnOnce(&Path) -> Result<R, TraceError>,
) -> anyhow::Result<Option<(OutFile<'a>, R)>> {
    file.map(|f| {
        let cannot = || format!("cannot create {}", f.given.display());
        // A missing directory is made, as `replay --trace` and `run --out` make theirs.
        if let Some(parent) = f.target.parent() {
            std::fs::create_dir_all(parent).with_context(cannot)?;
        }
        let r = open(&f.temp()).with_context(cannot)?;
        Ok((f, r))
    })
    .transpose()
}

/// Finishes the trace files and puts them in place.
fn close(
    mcap: Option<(OutFile, McapRecorder)>,
    csv: Option<(OutFile, CsvRecorder)>,
    metrics: Option<&Metrics>,
) -> anyhow::Result<()> {
    // Both, even when the first fails.
    let traced = mcap.map_or(Ok(()), |(f, r)| f.close(r.finish(metrics).map(drop)));
    let history = csv.map_or(Ok(()), |(f, r)| f.close(r.finish().map(drop)));
    traced.and(history)
}

fn header(args: &SimArgs, opts: &SimOptions, wall_s: f64) -> String {
    let mut rows = vec![
        vec!["scenario".to_string(), args.scenario.to_string()],
        vec!["duration".into(), format!("{} s", opts.duration_s)],
        vec!["wall time".into(), format!("{:.1} ms", wall_s * 1e3)],
    ];
    for (what, path) in [("trace", &args.trace), ("csv", &args.csv)] {
        if let Some(p) = path {
            rows.push(vec![what.into(), p.display().to_string()]);
        }
    }
    table::aligned(&rows, &[])
}

/// The unit a metric's name ends in, "" for counts.
fn unit_of(metric: &str) -> &'static str {
    const SUFFIXES: [(&str, &str); 5] = [
        ("_s", "s"),
        ("_n", "N"),
        ("_deg", "deg"),
        ("_g", "g0"),
        ("_m", "m"),
    ];
    SUFFIXES
        .iter()
        .find(|(suffix, _)| metric.ends_with(suffix))
        .map_or("", |(_, unit)| unit)
}

/// Counts as integers, small magnitudes in scientific notation, nulls (events that did not
/// happen) as "never".
fn format_metric(value: Option<f64>) -> String {
    match value {
        None => "never".into(),
        Some(v) if v.is_nan() => "-".into(),
        Some(v) if v == v.trunc() && v.abs() < 1e15 => format!("{v}"),
        Some(v) if v.abs() < 1e-3 => format!("{v:.4e}"),
        Some(v) => format!("{v:.4}"),
    }
}

fn metrics_table(m: &Metrics) -> String {
    let mut rows = vec![vec!["metric".to_string(), "value".into(), "unit".into()]];
    rows.extend(m.columns().map(|(name, value)| {
        // "never" has no unit; a frequency band no bin of the window lies in is no event.
        let unit = if value.is_some() { unit_of(name) } else { "" };
        let band = Bands::EMPTY.columns().iter().any(|(n, _)| *n == name);
        let text = match value {
            None if band => "no bin".into(),
            _ => format_metric(value),
        };
        vec![name.to_string(), text, unit.to_string()]
    }));
    table::aligned(&rows, &[false, true, false])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn assignments_parse_or_say_why_not() {
        let a = parse_assignment(" m1_kg = 9e4").unwrap();
        assert_eq!((a.name.as_str(), a.value), ("m1_kg", Value::Number(9e4)));
        assert!(parse_assignment("m1_kg")
            .unwrap_err()
            .contains("NAME=VALUE"));
        assert!(parse_assignment("=3").unwrap_err().contains("name"));
        assert!(parse_assignment("m1_kg=heavy")
            .unwrap_err()
            .contains("not a number"));
        for (text, value) in [
            ("true", Value::Flag(true)),
            ("false", Value::Flag(false)),
            ("1", Value::Number(1.0)),
        ] {
            let a = parse_assignment(&format!("unmatched_start={text}")).unwrap();
            assert_eq!(a.value, value, "{text}");
        }
        // A flag's true/false, not a number's.
        let p = resolve_params(
            Scenario::Stationkeeping,
            &[parse_assignment("unmatched_start=true").unwrap()],
        );
        assert!(p.unwrap().unmatched_start);
        let err = resolve_params(
            Scenario::Stationkeeping,
            &[parse_assignment("m1_kg=true").unwrap()],
        );
        let err = err.unwrap_err();
        let cause = std::error::Error::source(&err).map(|s| s.to_string());
        assert!(
            cause.is_some_and(|c| c.contains("m1_kg takes a number")),
            "{err}"
        );
        assert!(parse_assignment("unmatched_start=yes")
            .unwrap_err()
            .contains("true/false"));
    }

    #[test]
    fn metrics_read_with_units() {
        assert_eq!(unit_of("tension_min_1_n"), "N");
        assert_eq!(unit_of("slack_time_2_s"), "s");
        assert_eq!(unit_of("residual_accel_rms_g"), "g0");
        assert_eq!(unit_of("rhs_evals"), "");
        assert_eq!(format_metric(None), "never");
        // "never" has no unit beside it.
        let scenario = Scenario::Stationkeeping;
        let mut opts = SimOptions::for_scenario(scenario);
        opts.duration_s = 1500.0;
        let p = Params::nominal(scenario);
        let run = tethermc::physics::sim::simulate(
            &p,
            scenario,
            &opts,
            &mut tethermc::physics::recorder::NullRecorder,
        )
        .unwrap();
        let table = metrics_table(&run.metrics);
        let never = table
            .lines()
            .find(|l| l.starts_with("first_slack_s"))
            .unwrap();
        assert!(never.trim_end().ends_with("never"), "{never}");
        assert_eq!(format_metric(Some(12.0)), "12");
        assert_eq!(format_metric(Some(2.5e-7)), "2.5000e-7");
        assert_eq!(format_metric(Some(94.123456)), "94.1235");
    }
}
