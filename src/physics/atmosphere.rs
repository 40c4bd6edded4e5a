//! Air density at altitude: an exponential atmosphere or the Harris-Priester table
//! (MODEL.md, "Air drag").
//!
//! Both are the models of the field for a first analysis of drag in low orbit. Real density at
//! 500 km varies by factors of 2 to 10 with solar activity, so campaigns disperse a density
//! factor on top of either.

/// Where the density comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Atmosphere {
    /// rho = rho_ref exp(-(h - h_ref)/H).
    Exponential {
        rho_ref_kg_m3: f64,
        h_ref_m: f64,
        scale_height_m: f64,
    },
    /// The Harris-Priester table at mean solar activity (Montenbruck & Gill, *Satellite
    /// Orbits*, Table 3.8), one of its two columns.
    HarrisPriester(HpColumn),
}

/// A column of the Harris-Priester table.
///
/// The table's minimum and maximum are the densities at the antapex and the apex of the
/// diurnal bulge; at 500 km they differ by a factor of 5.2, the span of a day-night cycle and
/// about that of low against high solar activity. A planar model knows no Sun, so a run takes
/// one column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HpColumn {
    Minimum,
    Maximum,
}

/// Heights of the Harris-Priester table, km.
const HP_HEIGHT_KM: [f64; 50] = [
    100.0, 120.0, 130.0, 140.0, 150.0, 160.0, 170.0, 180.0, 190.0, 200.0, 210.0, 220.0, 230.0,
    240.0, 250.0, 260.0, 270.0, 280.0, 290.0, 300.0, 320.0, 340.0, 360.0, 380.0, 400.0, 420.0,
    440.0, 460.0, 480.0, 500.0, 520.0, 540.0, 560.0, 580.0, 600.0, 620.0, 640.0, 660.0, 680.0,
    700.0, 720.0, 740.0, 760.0, 780.0, 800.0, 840.0, 880.0, 920.0, 960.0, 1000.0,
];

/// The table's minimum densities, g/km^3 (1e-12 kg/m^3).
const HP_MIN_G_KM3: [f64; 50] = [
    4.974e5, 2.490e4, 8.377e3, 3.899e3, 2.122e3, 1.263e3, 8.008e2, 5.283e2, 3.617e2, 2.557e2,
    1.839e2, 1.341e2, 9.949e1, 7.488e1, 5.709e1, 4.403e1, 3.430e1, 2.697e1, 2.139e1, 1.708e1,
    1.099e1, 7.214, 4.824, 3.274, 2.249, 1.558, 1.091, 7.701e-1, 5.474e-1, 3.916e-1, 2.819e-1,
    2.042e-1, 1.488e-1, 1.092e-1, 8.070e-2, 6.012e-2, 4.519e-2, 3.430e-2, 2.632e-2, 2.043e-2,
    1.607e-2, 1.281e-2, 1.036e-2, 8.496e-3, 7.069e-3, 4.680e-3, 3.200e-3, 2.210e-3, 1.560e-3,
    1.150e-3,
];

/// The table's maximum densities, g/km^3.
const HP_MAX_G_KM3: [f64; 50] = [
    4.974e5, 2.490e4, 8.710e3, 4.059e3, 2.215e3, 1.344e3, 8.758e2, 6.010e2, 4.297e2, 3.162e2,
    2.396e2, 1.853e2, 1.455e2, 1.157e2, 9.308e1, 7.555e1, 6.182e1, 5.095e1, 4.226e1, 3.526e1,
    2.511e1, 1.819e1, 1.337e1, 9.955, 7.492, 5.684, 4.355, 3.362, 2.612, 2.042, 1.605, 1.267,
    1.005, 7.997e-1, 6.390e-1, 5.123e-1, 4.121e-1, 3.325e-1, 2.691e-1, 2.185e-1, 1.779e-1,
    1.452e-1, 1.190e-1, 9.776e-2, 8.059e-2, 5.741e-2, 4.210e-2, 3.130e-2, 2.360e-2, 1.810e-2,
];

/// g/km^3 in kg/m^3.
const G_KM3_IN_KG_M3: f64 = 1e-12;

impl Atmosphere {
    /// The density at altitude `h_m` above the reference sphere, kg/m^3.
    ///
    /// The table is interpolated exponentially between its heights, as its authors intended;
    /// outside 100-1000 km it is extended with the scale height of its end interval.
    pub fn density_kg_m3(&self, h_m: f64) -> f64 {
        match *self {
            Atmosphere::Exponential {
                rho_ref_kg_m3,
                h_ref_m,
                scale_height_m,
            } => rho_ref_kg_m3 * (-(h_m - h_ref_m) / scale_height_m).exp(),
            Atmosphere::HarrisPriester(column) => {
                let rho = match column {
                    HpColumn::Minimum => &HP_MIN_G_KM3,
                    HpColumn::Maximum => &HP_MAX_G_KM3,
                };
                hp_interpolate(rho, h_m * 1e-3) * G_KM3_IN_KG_M3
            }
        }
    }
}

/// Exponential interpolation of a table column at `h_km`: rho_i (rho_{i+1}/rho_i)^((h-h_i)/dh).
fn hp_interpolate(rho: &[f64; 50], h_km: f64) -> f64 {
    let upper = HP_HEIGHT_KM.partition_point(|&h| h <= h_km);
    let i = upper.clamp(1, HP_HEIGHT_KM.len() - 1) - 1;
    let fraction = (h_km - HP_HEIGHT_KM[i]) / (HP_HEIGHT_KM[i + 1] - HP_HEIGHT_KM[i]);
    rho[i] * (rho[i + 1] / rho[i]).powf(fraction)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_reproduced_at_its_heights() {
        for (i, &h) in HP_HEIGHT_KM.iter().enumerate() {
            for (column, rho) in [
                (HpColumn::Minimum, &HP_MIN_G_KM3),
                (HpColumn::Maximum, &HP_MAX_G_KM3),
            ] {
                let got = Atmosphere::HarrisPriester(column).density_kg_m3(h * 1e3);
                let want = rho[i] * 1e-12;
                assert!(
                    (got / want - 1.0).abs() < 1e-12,
                    "{h} km {column:?}: {got} {want}"
                );
            }
        }
    }

    #[test]
    fn between_heights_the_density_is_exponential() {
        // Halfway between two heights: the geometric mean of their densities.
        let hp = Atmosphere::HarrisPriester(HpColumn::Minimum);
        let mid = hp.density_kg_m3(510e3);
        let geometric = (3.916e-1_f64 * 2.819e-1).sqrt() * 1e-12;
        assert!((mid / geometric - 1.0).abs() < 1e-12);
        // Monotonic, and the maximum column at least the minimum, over the whole range.
        let max = Atmosphere::HarrisPriester(HpColumn::Maximum);
        let mut last = f64::INFINITY;
        for h_km in (90..1100).step_by(5) {
            let h_m = f64::from(h_km) * 1e3;
            let rho = hp.density_kg_m3(h_m);
            assert!(rho < last, "{h_km} km");
            assert!(max.density_kg_m3(h_m) >= rho);
            last = rho;
        }
    }

    #[test]
    fn the_exponential_model_falls_by_e_per_scale_height() {
        let atm = Atmosphere::Exponential {
            rho_ref_kg_m3: 6.967e-13,
            h_ref_m: 500e3,
            scale_height_m: 63_822.0,
        };
        assert_eq!(atm.density_kg_m3(500e3), 6.967e-13);
        let ratio = atm.density_kg_m3(500e3 + 63_822.0) / atm.density_kg_m3(500e3);
        assert!((ratio - (-1.0_f64).exp()).abs() < 1e-15);
    }
}
