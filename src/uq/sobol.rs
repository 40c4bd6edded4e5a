//! Sobol' points: Joe-Kuo direction numbers, random access by index, seeded Owen scrambling.
//!
//! The direction numbers are the first 1,000 dimensions of Joe & Kuo's `new-joe-kuo-6.21201`
//! (S. Joe and F. Y. Kuo, "Constructing Sobol sequences with better two-dimensional
//! projections", SIAM J. Sci. Comput. 30, 2635-2654, 2008;
//! <https://web.maths.unsw.edu.au/~fkuo/sobol/>), kept verbatim in
//! `data/new-joe-kuo-6.1000.txt` as shipped by the `sobol` crate 1.0.2 (BSD-3-Clause), whose
//! `new-joe-kuo-6.1000` is line for line the first 1,000 lines of the 21,201-dimension file.
//! Dimension 0 is van der Corput's (every m_k = 1), as in that file's convention.
//!
//! Point i is the XOR of the direction numbers of the set bits of its Gray code i ^ (i >> 1),
//! the order of Joe & Kuo's generator and of `scipy.stats.qmc.Sobol`: any point from its index
//! alone, at most 2^32 points. [`ScrambledSobol`] applies a nested uniform (Owen) scramble per
//! dimension with the hash of Laine & Karras as improved by Vegdahl (Burley, "Practical
//! Hash-based Owen Scrambling", JCGT 9(4), 2020), seeded, then appends 20 random bits below the
//! 32 scrambled ones: 52 bits, values in (0, 1), never 0 or 1.

use std::sync::OnceLock;

/// Dimensions the kept direction numbers cover.
pub const MAX_DIMENSIONS: usize = 1000;

/// Bits of every unscrambled coordinate: at most 2^32 points.
pub const BITS: u32 = 32;

/// Random bits [`ScrambledSobol`] appends below the 32 scrambled ones (52 in all).
pub const TAIL_BITS: u32 = 20;

/// The Joe-Kuo file: `d s a m_i...` per line after a header, dimensions 2..=1000 (1-based).
const JOE_KUO: &str = include_str!("data/new-joe-kuo-6.1000.txt");

/// The direction numbers V_k (k = 0..32, as 32-bit fractions) of one dimension.
type Directions = [u32; BITS as usize];

/// More dimensions asked for than the direction numbers cover.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("Sobol' points have at most {max} dimensions here, asked for {dimensions}")]
pub struct TooManyDimensions {
    pub dimensions: usize,
    pub max: usize,
}

/// The direction numbers of all [`MAX_DIMENSIONS`] dimensions, parsed once.
fn all_directions() -> &'static [Directions] {
    static TABLE: OnceLock<Vec<Directions>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut table = vec![van_der_corput()];
        for line in JOE_KUO.lines().skip(1).filter(|l| !l.trim().is_empty()) {
            let numbers: Vec<u32> = line
                .split_whitespace()
                .map(|t| t.parse().expect("the Joe-Kuo file holds whole numbers"))
                .collect();
            let (s, a, m) = (numbers[1] as usize, numbers[2], &numbers[3..]);
            assert_eq!(
                m.len(),
                s,
                "dimension {}: s = {s} initial numbers",
                numbers[0]
            );
            table.push(directions(s, a, m));
        }
        table
    })
}

/// Dimension 0: V_k = 2^-(k+1).
fn van_der_corput() -> Directions {
    std::array::from_fn(|k| 1u32 << (BITS - 1 - k as u32))
}

/// The direction numbers of a primitive polynomial of degree `s` with inner coefficients `a`
/// and initial numbers `m` (Joe & Kuo's recurrence, in shifted form).
fn directions(s: usize, a: u32, m: &[u32]) -> Directions {
    let mut v = [0u32; BITS as usize];
    for k in 0..BITS as usize {
        v[k] = if k < s {
            m[k] << (BITS - 1 - k as u32)
        } else {
            let mut x = v[k - s] ^ (v[k - s] >> s);
            for l in 1..s {
                if (a >> (s - 1 - l)) & 1 == 1 {
                    x ^= v[k - l];
                }
            }
            x
        };
    }
    v
}

/// The unscrambled Sobol' sequence in `dimensions` dimensions.
#[derive(Debug, Clone)]
pub struct Sobol {
    directions: &'static [Directions],
}

impl Sobol {
    /// The first `dimensions` dimensions of the Joe-Kuo sequence.
    pub fn new(dimensions: usize) -> Result<Sobol, TooManyDimensions> {
        if dimensions > MAX_DIMENSIONS {
            return Err(TooManyDimensions {
                dimensions,
                max: MAX_DIMENSIONS,
            });
        }
        Ok(Sobol {
            directions: &all_directions()[..dimensions],
        })
    }

    pub fn dimensions(&self) -> usize {
        self.directions.len()
    }

    /// Coordinate `dimension` of point `index` as a 32-bit fraction (value / 2^32).
    pub fn coordinate_bits(&self, index: u32, dimension: usize) -> u32 {
        let gray = index ^ (index >> 1);
        let v = &self.directions[dimension];
        (0..BITS)
            .filter(|k| (gray >> k) & 1 == 1)
            .fold(0, |x, k| x ^ v[k as usize])
    }

    /// Point `index` in [0, 1)^d, exactly (each coordinate a multiple of 2^-32).
    pub fn point(&self, index: u32) -> Vec<f64> {
        (0..self.dimensions())
            .map(|d| f64::from(self.coordinate_bits(index, d)) / 2f64.powi(BITS as i32))
            .collect()
    }
}

/// The Sobol' sequence with a seeded nested uniform (Owen) scramble of every dimension.
#[derive(Debug, Clone)]
pub struct ScrambledSobol {
    sobol: Sobol,
    /// One scramble seed per dimension, from the sequence's seed.
    seeds: Vec<u32>,
}

impl ScrambledSobol {
    /// `dimensions` dimensions scrambled from `seed`: the same seed, the same points.
    pub fn new(dimensions: usize, seed: u64) -> Result<ScrambledSobol, TooManyDimensions> {
        let sobol = Sobol::new(dimensions)?;
        let seeds = (0..dimensions as u64)
            .map(|d| (splitmix64(seed ^ splitmix64(d)) >> 32) as u32)
            .collect();
        Ok(ScrambledSobol { sobol, seeds })
    }

    pub fn dimensions(&self) -> usize {
        self.sobol.dimensions()
    }

    /// Point `index` in (0, 1)^d: 32 scrambled bits and 20 random ones, plus half a unit of
    /// the last, so never 0 or 1.
    pub fn point(&self, index: u32) -> Vec<f64> {
        let unit = 2f64.powi(-((BITS + TAIL_BITS) as i32));
        (0..self.dimensions())
            .map(|d| {
                let seed = self.seeds[d];
                let x = owen_scramble(self.sobol.coordinate_bits(index, d), seed);
                let tail = splitmix64(u64::from(x) << 32 | u64::from(seed)) >> (64 - TAIL_BITS);
                ((u64::from(x) << TAIL_BITS | tail) as f64 + 0.5) * unit
            })
            .collect()
    }
}

/// A nested uniform scramble of the 32-bit fraction `x`: each bit flipped or not by a hash of
/// the bits above it and the seed (Burley 2020, with Vegdahl's hash).
fn owen_scramble(x: u32, seed: u32) -> u32 {
    let mut r = x.reverse_bits();
    r ^= r.wrapping_mul(0x3d20_adea);
    r = r.wrapping_add(seed);
    r = r.wrapping_mul((seed >> 16) | 1);
    r ^= r.wrapping_mul(0x0552_6c56);
    r ^= r.wrapping_mul(0x53a2_2864);
    r.reverse_bits()
}

/// SplitMix64's finaliser: a well-mixed 64-bit hash.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each of the 2^m points has its own interval [k/2^m, (k+1)/2^m) in every dimension.
    fn one_per_interval(points: &[Vec<f64>], m: u32) -> bool {
        let n = 1usize << m;
        (0..points[0].len()).all(|d| {
            let mut seen = vec![false; n];
            points.iter().all(|p| {
                let k = (p[d] * n as f64) as usize;
                !std::mem::replace(&mut seen[k], true)
            })
        })
    }

    #[test]
    fn first_points_are_the_textbook_ones() {
        let s = Sobol::new(3).unwrap();
        let expected = [
            [0.0, 0.0, 0.0],
            [0.5, 0.5, 0.5],
            [0.75, 0.25, 0.25],
            [0.25, 0.75, 0.75],
        ];
        for (i, e) in expected.iter().enumerate() {
            assert_eq!(s.point(i as u32), e.to_vec(), "point {i}");
        }
        assert_eq!(all_directions().len(), MAX_DIMENSIONS);
    }

    #[test]
    fn too_many_dimensions_is_an_error() {
        let e = Sobol::new(MAX_DIMENSIONS + 1).unwrap_err();
        assert_eq!(e.dimensions, MAX_DIMENSIONS + 1);
        assert!(Sobol::new(MAX_DIMENSIONS).is_ok());
    }

    #[test]
    fn scrambled_points_keep_one_point_per_elementary_interval() {
        for seed in 0..20 {
            let s = ScrambledSobol::new(40, seed).unwrap();
            for m in [4, 10] {
                let points: Vec<Vec<f64>> = (0..1u32 << m).map(|i| s.point(i)).collect();
                assert!(one_per_interval(&points, m), "seed {seed}, 2^{m} points");
            }
        }
    }

    /// Dimensions 0 and 1 of Sobol' points are a (0, m, 2)-net, and an Owen scramble keeps it
    /// one: every box [k 2^-a, (k + 1) 2^-a) x [l 2^-(m-a), (l + 1) 2^-(m-a)) holds one point.
    #[test]
    fn scrambled_dimensions_0_and_1_stay_a_0_m_2_net() {
        let m = 8;
        for seed in [0, 1, 99] {
            let s = ScrambledSobol::new(2, seed).unwrap();
            let points: Vec<Vec<f64>> = (0..1u32 << m).map(|i| s.point(i)).collect();
            for a in 0..=m {
                let mut seen = vec![false; 1 << m];
                for p in &points {
                    let k = (p[0] * f64::from(1u32 << a)) as usize;
                    let l = (p[1] * f64::from(1u32 << (m - a))) as usize;
                    assert!(
                        !std::mem::replace(&mut seen[k << (m - a) | l], true),
                        "{seed} {a}"
                    );
                }
            }
        }
    }

    #[test]
    fn scrambled_points_are_inside_the_open_cube_with_mean_one_half() {
        let s = ScrambledSobol::new(10, 7).unwrap();
        let n = 1u32 << 12;
        let mut sums = [0.0; 10];
        for i in 0..n {
            for (sum, x) in sums.iter_mut().zip(s.point(i)) {
                assert!(x > 0.0 && x < 1.0, "point {i}: {x}");
                *sum += x;
            }
        }
        // A (0, m, 1)-net's mean is within 1/(2n) of 1/2 in each dimension.
        for (d, sum) in sums.iter().enumerate() {
            let mean = sum / f64::from(n);
            assert!((mean - 0.5).abs() < 0.5 / f64::from(n), "dim {d}: {mean}");
        }
    }

    #[test]
    fn the_extreme_fractions_stay_inside_the_open_interval() {
        let unit = 2f64.powi(-((BITS + TAIL_BITS) as i32));
        let top = (((1u64 << (BITS + TAIL_BITS)) - 1) as f64 + 0.5) * unit;
        assert!(top < 1.0 && 0.5 * unit > 0.0);
    }

    #[test]
    fn seeds_scramble_differently_and_reproducibly() {
        let a = ScrambledSobol::new(5, 1).unwrap();
        let b = ScrambledSobol::new(5, 2).unwrap();
        let again = ScrambledSobol::new(5, 1).unwrap();
        for i in [0, 1, 17, 1000] {
            assert_eq!(a.point(i), again.point(i));
            assert!(a.point(i).iter().zip(b.point(i)).all(|(x, y)| *x != y));
        }
        assert_ne!(a.point(0), Sobol::new(5).unwrap().point(0));
    }

    #[test]
    fn the_scramble_is_a_bijection_that_keeps_leading_bits_nested() {
        // Points agreeing in their top k bits still agree in them after the scramble.
        let seed = 0x1234_5678;
        for x in [0u32, 1, 0x8000_0000, 0xdead_beef, u32::MAX] {
            for k in [1, 5, 16] {
                let y = x ^ (1 << (31 - k));
                let mask = !0u32 << (32 - k);
                assert_eq!(owen_scramble(x, seed) & mask, owen_scramble(y, seed) & mask);
                assert_ne!(owen_scramble(x, seed), owen_scramble(y, seed));
            }
        }
    }
}
