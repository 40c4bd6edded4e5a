//! What a campaign query may be: one read-only statement over the tables registered by name,
//! small enough to plan. [`check`] parses the query as polars' SQL does, before polars sees it.
//!
//! Polars' SQL reaches outside the campaign through its table functions (`read_parquet('/any/
//! file')`, globs, URLs), and "runs" `DROP` or `DELETE` on its in-memory copy. Its planner
//! recurses once per operator of an `AND`/`OR` chain (a 200-term chain overflows the stack)
//! and its optimizer's time grows faster than the square of a filter's terms, so the size of
//! a query is bounded here too.

use sqlparser::ast::{Expr, Statement, TableFactor, Visit, Visitor};
use sqlparser::dialect::GenericDialect;
use sqlparser::parser::{Parser, ParserOptions};
use std::ops::ControlFlow;

/// The longest query text. A 2000-value `IN` list is about 12 kB.
pub const MAX_SQL_BYTES: usize = 64 * 1024;

/// The deepest nesting of expressions; each operator of an `AND`/`OR` chain is one level.
/// Measured (debug build, 8 MiB stack): a 150-term `OR` chain plans, 200 overflow the stack.
pub const MAX_EXPR_DEPTH: usize = 64;

/// The most expression terms (names, operators, functions, casts; literals are free, so `IN`
/// lists are). Measured (debug build, 20 cases): a filter of 100 `AND`ed comparisons (about
/// 300 terms) runs in 0.7 s, 200 in 4 s, 300 in 11 s, 600 in 57-74 s, chained or balanced.
pub const MAX_EXPR_TERMS: usize = 500;

/// Nesting of the parser's own recursion (subqueries, parentheses), as polars parses with.
const PARSER_RECURSION_LIMIT: usize = 50;

/// Why a query is not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// The parser's message, which polars would have given.
    #[error("{message}")]
    Syntax { message: String },
    #[error("the query is {bytes} bytes long, more than the {max} a query may be")]
    TooLong { bytes: usize, max: usize },
    #[error(
        "expressions nested more than {max} deep (each AND or OR of a chain is one level); \
         a list of values is `x IN (1, 2, 3)`"
    )]
    TooDeep { max: usize },
    #[error(
        "more than the {max} expression terms a query may have (names, operators, functions; \
         values not counted)"
    )]
    TooLarge { max: usize },
    #[error("{count} statements: a query is one statement")]
    Statements { count: usize },
    #[error(
        "{keyword} is refused: queries are read-only (SELECT, WITH ... SELECT, SHOW TABLES, \
         EXPLAIN SELECT) and the campaign's tables stay as they are"
    )]
    ReadOnly { keyword: String },
    #[error(
        "{relation} is refused: a query reads only the campaign's tables (cases, summary, \
         series), by name, and subqueries of them; no table functions, files or URLs"
    )]
    Relation { relation: String },
}

/// Parses `sql` and checks it is one read-only statement that reads tables by name, within
/// [`MAX_SQL_BYTES`], [`MAX_EXPR_DEPTH`] and [`MAX_EXPR_TERMS`].
pub fn check(sql: &str) -> Result<(), Refusal> {
    if sql.len() > MAX_SQL_BYTES {
        return Err(Refusal::TooLong {
            bytes: sql.len(),
            max: MAX_SQL_BYTES,
        });
    }
    let statements = Parser::new(&GenericDialect)
        .with_recursion_limit(PARSER_RECURSION_LIMIT)
        .with_options(ParserOptions::new().with_trailing_commas(true))
        .try_with_sql(sql)
        .and_then(|mut parser| parser.parse_statements())
        .map_err(|e| Refusal::Syntax {
            message: e.to_string(),
        })?;
    let [statement] = statements.as_slice() else {
        return Err(Refusal::Statements {
            count: statements.len(),
        });
    };
    let mut walk = Walk::default();
    if let ControlFlow::Break(refusal) = statement.visit(&mut walk) {
        return Err(refusal);
    }
    Ok(())
}

/// The walk of a statement's tree: the statements and relations in it, the depth and number
/// of its expressions.
#[derive(Default)]
struct Walk {
    depth: usize,
    terms: usize,
}

impl Visitor for Walk {
    type Break = Refusal;

    fn pre_visit_statement(&mut self, statement: &Statement) -> ControlFlow<Refusal> {
        match statement {
            // An EXPLAIN's statement is visited on its own.
            Statement::Query(_) | Statement::ShowTables { .. } | Statement::Explain { .. } => {
                ControlFlow::Continue(())
            }
            other => ControlFlow::Break(Refusal::ReadOnly {
                keyword: keyword(other),
            }),
        }
    }

    fn pre_visit_table_factor(&mut self, factor: &TableFactor) -> ControlFlow<Refusal> {
        match factor {
            TableFactor::Table { args: None, .. }
            | TableFactor::Derived { .. }
            | TableFactor::NestedJoin { .. } => ControlFlow::Continue(()),
            TableFactor::Table { name, .. } => ControlFlow::Break(Refusal::Relation {
                relation: format!("table function `{name}(...)`"),
            }),
            other => ControlFlow::Break(Refusal::Relation {
                relation: format!("`{other}`"),
            }),
        }
    }

    fn pre_visit_expr(&mut self, expr: &Expr) -> ControlFlow<Refusal> {
        self.depth += 1;
        if self.depth > MAX_EXPR_DEPTH {
            return ControlFlow::Break(Refusal::TooDeep {
                max: MAX_EXPR_DEPTH,
            });
        }
        if !matches!(expr, Expr::Value(_)) {
            self.terms += 1;
            if self.terms > MAX_EXPR_TERMS {
                return ControlFlow::Break(Refusal::TooLarge {
                    max: MAX_EXPR_TERMS,
                });
            }
        }
        ControlFlow::Continue(())
    }

    fn post_visit_expr(&mut self, _: &Expr) -> ControlFlow<Refusal> {
        self.depth -= 1;
        ControlFlow::Continue(())
    }
}

/// The statement's first word, as SQL writes it (`DROP`, `DELETE`, `CREATE`).
fn keyword(statement: &Statement) -> String {
    let text = statement.to_string();
    text.split_whitespace()
        .next()
        .unwrap_or_default()
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain(op: &str, terms: usize) -> String {
        let terms: Vec<String> = (0..terms).map(|i| format!("case_id = {i}")).collect();
        format!("SELECT count(*) FROM cases WHERE {}", terms.join(op))
    }

    #[test]
    fn chains_are_bounded_by_depth_and_lists_are_not() {
        assert_eq!(check(&chain(" OR ", 40)), Ok(()));
        assert_eq!(
            check(&chain(" OR ", 200)),
            Err(Refusal::TooDeep {
                max: MAX_EXPR_DEPTH
            })
        );
        let values: Vec<String> = (0..5000).map(|i| i.to_string()).collect();
        let list = format!(
            "SELECT * FROM cases WHERE case_id IN ({})",
            values.join(", ")
        );
        assert_eq!(check(&list), Ok(()));
    }

    #[test]
    fn wide_trees_are_bounded_by_their_terms() {
        // 600 comparisons ANDed as a balanced tree: 10 deep, 1799 terms.
        fn balanced(terms: &[String]) -> String {
            match terms {
                [one] => one.clone(),
                _ => {
                    let (a, b) = terms.split_at(terms.len() / 2);
                    format!("({} AND {})", balanced(a), balanced(b))
                }
            }
        }
        let terms: Vec<String> = (0..600).map(|i| format!("case_id <> {i}")).collect();
        let sql = format!("SELECT count(*) FROM cases WHERE {}", balanced(&terms));
        assert_eq!(
            check(&sql),
            Err(Refusal::TooLarge {
                max: MAX_EXPR_TERMS
            })
        );
    }
}
