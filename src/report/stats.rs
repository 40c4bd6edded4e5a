//! The statistics of the reports: ranks and Spearman correlation, the two-sample
//! Kolmogorov-Smirnov distance, standardised mean differences and histogram bins. Plain
//! functions over slices; missing values are the caller's to drop.

/// Ranks of `values` (1 = smallest), ties sharing the average of their ranks.
pub fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut ranks = vec![0.0; values.len()];
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && values[order[end]] == values[order[start]] {
            end += 1;
        }
        // Positions start..end hold ranks start + 1 ..= end.
        let average = (start + 1 + end) as f64 / 2.0;
        for &i in &order[start..end] {
            ranks[i] = average;
        }
        start = end;
    }
    ranks
}

/// Pearson correlation of two equally long samples; `None` for fewer than three pairs or a
/// constant sample.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    assert_eq!(x.len(), y.len(), "pearson needs pairs");
    let n = x.len();
    if n < 3 {
        return None;
    }
    let (mx, my) = (mean(x), mean(y));
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        let (dx, dy) = (a - mx, b - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// Spearman's rank correlation: the Pearson correlation of the ranks (ties averaged), over the
/// pairs where both values are finite.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    let (xs, ys): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .unzip();
    pearson(&ranks(&xs), &ranks(&ys))
}

/// |x_i - median(x)| over the finite values (the others stay NaN): what an effect of either
/// sign correlates with, where the value itself shows a correlation near zero.
pub fn distance_from_median(x: &[f64]) -> Vec<f64> {
    let mut finite: Vec<f64> = x.iter().copied().filter(|v| v.is_finite()).collect();
    finite.sort_by(f64::total_cmp);
    let n = finite.len();
    let median = match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => finite[n / 2],
        _ => 0.5 * (finite[n / 2 - 1] + finite[n / 2]),
    };
    x.iter().map(|v| (v - median).abs()).collect()
}

pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Sample variance (n - 1 in the denominator).
fn variance(x: &[f64]) -> f64 {
    let m = mean(x);
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() as f64 - 1.0)
}

/// Two-sample Kolmogorov-Smirnov distance: the largest gap between the empirical distribution
/// functions of `a` and `b`, in [0, 1]; `None` when either sample is empty.
pub fn ks_distance(a: &[f64], b: &[f64]) -> Option<f64> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let sorted = |x: &[f64]| {
        let mut s = x.to_vec();
        s.sort_by(f64::total_cmp);
        s
    };
    let (a, b) = (sorted(a), sorted(b));
    let (mut i, mut j, mut d) = (0, 0, 0.0_f64);
    while i < a.len() && j < b.len() {
        // Step past every value equal to the smaller of the two heads, in both samples.
        let v = a[i].min(b[j]);
        while i < a.len() && a[i] == v {
            i += 1;
        }
        while j < b.len() && b[j] == v {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    Some(d)
}

/// (mean(a) - mean(b)) / pooled standard deviation (Cohen's d); `None` with fewer than two
/// values in either sample or no spread at all.
pub fn standardised_difference(a: &[f64], b: &[f64]) -> Option<f64> {
    let (na, nb) = (a.len() as f64, b.len() as f64);
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let pooled = ((na - 1.0) * variance(a) + (nb - 1.0) * variance(b)) / (na + nb - 2.0);
    (pooled > 0.0).then(|| (mean(a) - mean(b)) / pooled.sqrt())
}

/// Counts of `values` in `bins` equal bins between `low` and `high` (the last bin closed);
/// values outside are not counted.
pub fn histogram(values: &[f64], low: f64, high: f64, bins: usize) -> Vec<u64> {
    let mut counts = vec![0; bins];
    let width = (high - low) / bins as f64;
    for &v in values {
        if v >= low && v <= high {
            let k = if width > 0.0 {
                (((v - low) / width) as usize).min(bins - 1)
            } else {
                0
            };
            counts[k] += 1;
        }
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_average_ties() {
        assert_eq!(ranks(&[10.0, 30.0, 20.0, 30.0]), [1.0, 3.5, 2.0, 3.5]);
        assert_eq!(ranks(&[]), Vec::<f64>::new());
    }

    /// By hand: x = 1..5, y = (2, 1, 4, 3, 5) has rank differences d = (-1, 1, -1, 1, 0),
    /// sum d^2 = 4, rho = 1 - 6 * 4 / (5 (25 - 1)) = 0.8.
    #[test]
    fn spearman_matches_the_hand_computed_example() {
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [2.0, 1.0, 4.0, 3.0, 5.0];
        assert!((spearman(&x, &y).unwrap() - 0.8).abs() < 1e-12);
        // Monotone, not linear: rank correlation 1; reversed: -1.
        let cubes: Vec<f64> = x.iter().map(|v| v * v * v).collect();
        assert!((spearman(&x, &cubes).unwrap() - 1.0).abs() < 1e-12);
        let reversed: Vec<f64> = x.iter().map(|v| -v).collect();
        assert!((spearman(&x, &reversed).unwrap() + 1.0).abs() < 1e-12);
    }

    /// With ties: x = (1, 2, 2, 3) ranks (1, 2.5, 2.5, 4), y = (1, 2, 3, 4); deviations from
    /// the mean rank 2.5 are (-1.5, 0, 0, 1.5) and (-1.5, -0.5, 0.5, 1.5), so
    /// rho = 4.5 / sqrt(4.5 * 5) = 0.948683.
    #[test]
    fn spearman_with_ties_and_missing_values() {
        let x = [1.0, 2.0, 2.0, 3.0, f64::NAN];
        let y = [1.0, 2.0, 3.0, 4.0, 100.0];
        let rho = spearman(&x, &y).unwrap();
        assert!((rho - 4.5 / (4.5f64 * 5.0).sqrt()).abs() < 1e-12, "{rho}");
        assert_eq!(spearman(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]), None);
        assert_eq!(spearman(&[1.0, 2.0], &[1.0, 2.0]), None);
    }

    /// y = x^2 over a sample symmetric about 0: no rank correlation with x, full
    /// correlation with |x - median| = |x|.
    #[test]
    fn an_effect_of_either_sign_shows_in_the_distance_from_the_median() {
        let x = [-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0, f64::NAN];
        let y: Vec<f64> = x.iter().map(|v| v * v).collect();
        assert!(spearman(&x, &y).unwrap().abs() < 1e-12);
        let d = distance_from_median(&x);
        assert_eq!(d[..7], [3.0, 2.0, 1.0, 0.0, 1.0, 2.0, 3.0]);
        assert!(d[7].is_nan());
        assert!((spearman(&d, &y).unwrap() - 1.0).abs() < 1e-12);
        // An even count: the median halfway between the middle two.
        assert_eq!(
            distance_from_median(&[1.0, 2.0, 4.0, 10.0]),
            [2.0, 1.0, 1.0, 7.0]
        );
    }

    /// a = (1, 2, 3), b = (2.5, 4): after 2 the ECDFs are 2/3 and 0.
    #[test]
    fn ks_distance_by_hand() {
        let d = ks_distance(&[1.0, 2.0, 3.0], &[2.5, 4.0]).unwrap();
        assert!((d - 2.0 / 3.0).abs() < 1e-12, "{d}");
        assert_eq!(ks_distance(&[1.0, 2.0], &[1.0, 2.0]), Some(0.0));
        assert_eq!(ks_distance(&[0.0], &[1.0]), Some(1.0));
        assert_eq!(ks_distance(&[], &[1.0]), None);
    }

    /// a = (1, 2, 3), b = (3, 4, 5): means 2 and 4, both variances 1, d = -2.
    #[test]
    fn standardised_difference_by_hand() {
        let d = standardised_difference(&[1.0, 2.0, 3.0], &[3.0, 4.0, 5.0]).unwrap();
        assert!((d + 2.0).abs() < 1e-12, "{d}");
        assert_eq!(standardised_difference(&[1.0], &[2.0, 3.0]), None);
    }

    #[test]
    fn histogram_puts_the_top_edge_in_the_last_bin() {
        let counts = histogram(&[0.0, 0.5, 1.0, 1.5, 2.0, 7.0], 0.0, 2.0, 4);
        assert_eq!(counts, [1, 1, 1, 2]);
        assert_eq!(histogram(&[3.0, 3.0], 3.0, 3.0, 2), [2, 0]);
    }
}
