//! `tethermc params`: every parameter `sim --set` accepts, with unit, range, defaults and
//! meaning; the environment's (what a campaign's `[environment]` takes) are marked.

use super::table;
use serde_json::json;
use tethermc::physics::params::{ParamSpec, Params, Scenario, ENVIRONMENT};

#[derive(Debug, clap::Args)]
pub struct ParamsArgs {
    /// Shows the defaults of this scenario only (deployment, stationkeeping or crawl)
    #[arg(long)]
    scenario: Option<Scenario>,
    /// Prints a JSON array of {name, unit, range, meaning, environment, defaults: {scenario: value}}
    #[arg(long)]
    json: bool,
}

pub fn run(args: &ParamsArgs) -> anyhow::Result<()> {
    let scenarios = match args.scenario {
        Some(s) => vec![s],
        None => vec![
            Scenario::Deployment,
            Scenario::Stationkeeping,
            Scenario::Crawl,
        ],
    };
    let defaults: Vec<(Scenario, Params)> = scenarios
        .into_iter()
        .map(|s| (s, Params::nominal(s)))
        .collect();
    let default_of =
        |spec: &'static ParamSpec| defaults.iter().map(move |(s, p)| (*s, (spec.get)(p)));

    if args.json {
        let list: Vec<_> = Params::table()
            .iter()
            .map(|spec| {
                let by_scenario: serde_json::Map<_, _> = default_of(spec)
                    .map(|(s, v)| (s.name().to_string(), json!(v)))
                    .collect();
                json!({
                    "name": spec.name,
                    "unit": spec.unit,
                    "range": spec.range.describe(),
                    "meaning": spec.doc,
                    "environment": ENVIRONMENT.contains(&spec.name),
                    "defaults": by_scenario,
                })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&list)?);
        return Ok(());
    }

    let mut head = vec!["name".to_string(), "unit".into(), "range".into()];
    head.extend(defaults.iter().map(|(s, _)| s.name().to_string()));
    head.push("meaning".into());
    let mut rows = vec![head];
    for spec in Params::table() {
        let mut row = vec![
            spec.name.to_string(),
            spec.unit.to_string(),
            spec.range.describe(),
        ];
        row.extend(default_of(spec).map(|(_, v)| v.to_string()));
        let section = if ENVIRONMENT.contains(&spec.name) {
            "[environment] "
        } else {
            ""
        };
        row.push(format!("{section}{}", spec.doc));
        rows.push(row);
    }
    let mut right = vec![false; 3];
    right.extend(defaults.iter().map(|_| true));
    print!("{}", table::aligned(&rows, &right));
    Ok(())
}
