//! The micro-g budget of the campaign's nominal case: what each perturbation of the
//! environment it has on adds to the lab's residual, every other one staying on
//! ([`crate::report::environment::among_all`]). Campaigns in the paper's world have no
//! section.

use super::error::ReportError;
use crate::campaign::runner::simulate_case;
use crate::campaign::sampling::nominal_inputs;
use crate::campaign::spec::Campaign;
use crate::physics::params::Params;
use crate::physics::recorder::MemoryRecorder;
use crate::physics::sim::Unwatched;
use crate::report::environment::{among_all, Window, PERTURBATIONS};
use crate::report::html::{Page, Row};
use crate::report::number;

/// The lab's acceleration is sampled this often for the budget: Nyquist at 1 Hz.
const BUDGET_SAMPLE_S: f64 = 0.5;

/// The budget section, when the nominal case has any perturbation of the environment on.
pub(super) fn budget(page: &mut Page, c: &Campaign) -> Result<(), ReportError> {
    let base = nominal_inputs(c).params;
    if !PERTURBATIONS.iter().any(|x| (x.is_on)(&base)) {
        return Ok(());
    }
    page.section("budget", "Micro-g budget of the nominal case");
    let from_s = c.duration_s - base.accel_window_s;
    let run = |p: &Params| -> Result<Window, String> {
        let mut ci = nominal_inputs(c);
        ci.params = p.clone();
        let mut rec = MemoryRecorder::every(BUDGET_SAMPLE_S);
        simulate_case(c, ci, &mut rec, &Unwatched).map_err(|(_, message)| message)?;
        Ok(Window::of(&rec.samples, BUDGET_SAMPLE_S, from_s))
    };
    let (all, lines) = match among_all(&base, run) {
        Ok(budget) => budget,
        Err(message) => {
            page.paragraph(&format!(
                "The nominal case, or one of its reruns, failed: {message}."
            ));
            return Ok(());
        }
    };
    page.paragraph(&format!(
        "The nominal case's lab acceleration |a_lab| over the last {} s, sampled every {} s: \
         {} g rms. Each line is the RMS of the difference of a_lab between the nominal case and \
         its rerun with that perturbation switched off, every other one on (same draws, same \
         grid); the lines add in quadrature only where they are uncorrelated. \
         reports/environment/ gives the same budget for the paper's station-keeping case.",
        number(base.accel_window_s),
        number(BUDGET_SAMPLE_S),
        number(all.rms_g())
    ));
    let rows: Vec<Row> = lines
        .iter()
        .map(|(x, g)| {
            Row::new(vec![x.name.to_string(), format!("{} g", number(*g))])
                .with_id(format!("budget-{}", x.name.replace(' ', "-")))
        })
        .collect();
    page.table("budget", &["perturbation", "contribution"], &rows);
    Ok(())
}
