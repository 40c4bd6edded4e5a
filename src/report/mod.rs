//! Reports: the campaign report (`tethermc report DIR`, one self-contained `report.html`) and
//! the reproduction of the paper's Figs. 4 and 5 (`tethermc paper`). [`stats`] holds the
//! statistics, [`plot`] draws PNG figures with plotters, [`html`] writes the page, [`campaign`]
//! gathers a campaign's tables into the report and [`paper`] reruns the nominal scenarios.
//! Reads campaign directories and the physics; nothing depends on it.

pub mod campaign;
pub mod environment;
pub mod html;
pub mod paper;
pub mod plot;
pub mod reference;
pub mod stats;
pub mod variable_g;

/// How every report prints a number: four significant digits, fixed notation from 1e-3 to
/// 1e6 and scientific outside, trailing zeros dropped ("0.01333", "305.7", "1.25e-9", "0").
pub fn number(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return x.to_string();
    }
    let magnitude = x.abs().log10().floor();
    if (-3.0..6.0).contains(&magnitude) {
        let decimals = (3.0 - magnitude).max(0.0) as usize;
        let s = format!("{x:.decimals$}");
        // Rounding may carry into a new digit (9.9996 -> "10.000"): trim all the same.
        trim_zeros(&s).to_string()
    } else {
        let s = format!("{x:.3e}");
        let (mantissa, exponent) = s.split_once('e').expect("{:e} has an exponent");
        format!("{}e{exponent}", trim_zeros(mantissa))
    }
}

fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn numbers_have_four_significant_digits() {
        let cases = [
            (0.0, "0"),
            (0.013333333, "0.01333"),
            (305.654, "305.7"),
            (14000.0, "14000"),
            (0.5, "0.5"),
            (-2.5, "-2.5"),
            (1.25e-9, "1.25e-9"),
            (3.0e-11, "3e-11"),
            (0.0009999, "9.999e-4"),
            (1234567.0, "1.235e6"),
            (9.99996, "10"),
            (f64::NAN, "NaN"),
        ];
        for (x, s) in cases {
            assert_eq!(number(x), s, "{x}");
        }
    }
}
