//! `tethermc columns`: what every column of `cases`, `summary`, `series` and `sensitivity`
//! means.

use super::table;
use tethermc::campaign::columns::column_docs;

#[derive(Debug, clap::Args)]
pub struct ColumnsArgs {
    /// Only this table
    #[arg(long, value_parser = ["cases", "summary", "series", "sensitivity"])]
    table: Option<String>,
    /// Prints a JSON array of {table, name, meaning}
    #[arg(long)]
    json: bool,
}

pub fn run(args: &ColumnsArgs) -> anyhow::Result<()> {
    let docs: Vec<_> = column_docs()
        .into_iter()
        .filter(|d| args.table.as_deref().is_none_or(|t| t == d.table))
        .collect();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&docs)?);
        return Ok(());
    }
    let mut rows = vec![vec!["table".to_string(), "column".into(), "meaning".into()]];
    rows.extend(docs.iter().map(|d| {
        vec![
            d.table.to_string(),
            d.name.to_string(),
            d.meaning.to_string(),
        ]
    }));
    print!("{}", table::aligned(&rows, &[false, false, false]));
    Ok(())
}
