//! The unscrambled Sobol' points of `tethermc::uq::sobol` against scipy's: the first 1,024
//! points of `scipy.stats.qmc.Sobol(1000, scramble=False)` in dimensions 0-19 and a few high
//! ones, bit for bit (`tests/data/sobol-reference.txt`, written by
//! `scripts/sobol-reference.py`).

use tethermc::uq::sobol::{Sobol, MAX_DIMENSIONS};

const REFERENCE: &str = include_str!("data/sobol-reference.txt");

#[test]
fn val_first_1024_points_equal_scipy_bit_for_bit() {
    let mut lines = REFERENCE.lines().filter(|l| !l.starts_with('#'));
    let dims: Vec<usize> = lines
        .next()
        .unwrap()
        .strip_prefix("dimensions ")
        .unwrap()
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect();
    assert!(dims.contains(&(MAX_DIMENSIONS - 1)) && dims.len() == 25);
    let sobol = Sobol::new(MAX_DIMENSIONS).unwrap();
    let mut rows = 0;
    for (index, line) in lines.enumerate() {
        let expected: Vec<u32> = line
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        let point = sobol.point(index as u32);
        for (&d, &bits) in dims.iter().zip(&expected) {
            assert_eq!(
                sobol.coordinate_bits(index as u32, d),
                bits,
                "point {index}, dimension {d}"
            );
            assert_eq!(point[d], f64::from(bits) / 2f64.powi(32));
        }
        rows += 1;
    }
    assert_eq!(rows, 1024);
}
