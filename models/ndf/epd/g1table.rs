//! The EPD masking table G1(p, s) (Holzschuch & Pacanowski 2017, eqs. 36–38), computed by
//! bbm itself, row by row on first use, and cached for the life of the process.
//!
//! For the isotropic slope distribution P22(r) = N e^(−r^(2p)), N = p/(π Γ(1/p)) (β = 1;
//! the roughness enters through s = β tanθ), Smith's Λ for μ = 1/s by quadrature
//! ([`crate::models::ndf::smith`]), up to where (μ cosh u)^(2p) = 800. G1 = 1/(1 + Λ).
//!
//! The grid is the paper's and BBM's (so that bilinear interpolation gives the same values):
//! row i ∈ [0, 100) holds p = 5/(i + 1); column j ∈ [0, 1000) holds
//! s_j = 1/ln^20(1000/(j + 1)), i.e. j = 1000 e^(−s^(−1/20)) − 1; column 0 is G1 = 1 and
//! column 999 (s = ∞) is G1 = 0.

use crate::math::special::ln_gamma;
use crate::math::Real;
use crate::models::ndf::smith;
use std::f64::consts::PI;
use std::sync::OnceLock;

pub const ROWS: usize = 100;
pub const COLS: usize = 1000;

/// One row of the table: G1 at p = 5/(i + 1) for every column.
pub type Row = [f64; COLS];

static TABLE: [OnceLock<Box<Row>>; ROWS] = [const { OnceLock::new() }; ROWS];

/// p of row i.
pub fn row_p(i: usize) -> f64 {
    5.0 / (i as f64 + 1.0)
}

/// s = β tanθ of column j.
pub fn col_s(j: usize) -> f64 {
    if j + 1 >= COLS {
        return f64::INFINITY;
    }
    1.0 / (COLS as f64 / (j as f64 + 1.0)).ln().powi(20)
}

/// Row i of the table (computed on first use, thread safe).
pub fn row(i: usize) -> &'static Row {
    TABLE[i.min(ROWS - 1)].get_or_init(|| {
        let p = row_p(i.min(ROWS - 1));
        let mut r = Box::new([0.0; COLS]);
        for (j, v) in r.iter_mut().enumerate() {
            *v = if j == 0 {
                1.0
            } else if j + 1 == COLS {
                0.0
            } else {
                1.0 / (1.0 + lambda(p, col_s(j)))
            };
        }
        r
    })
}

/// Smith's Λ of the unit-β EPD distribution with kurtosis p at s = β tanθ.
pub fn lambda(p: f64, s: f64) -> f64 {
    if s.is_nan() || s <= 0.0 {
        return 0.0;
    }
    if !s.is_finite() {
        return f64::INFINITY;
    }
    let mu = 1.0 / s;
    // ρ_max with ρ^(2p) = 800.
    let Some(umax) = smith::u_max(800f64.ln() / (2.0 * p), mu.ln()) else {
        return 0.0;
    };
    let scale = 2.0 * (p.ln() - PI.ln() - ln_gamma(1.0 / p)).exp();
    let two_p = 2.0 * p;
    scale * smith::lambda_integral::<24>(mu, umax, 1e-9, |rho| (-rho.powf(two_p)).exp())
}

/// Bilinear interpolation in the table at (p, s = β tanθ), with the index maps and the
/// clamping of Holzschuch & Pacanowski's (and BBM's) table: i = 5/p − 1,
/// j = 1000 e^(−s^(−1/20)) − 1; floor and ceil per axis, each clamped to the table, the
/// weight the fractional part of the unclamped index.
pub fn interpolate<T: Real>(rows: (&Row, &Row), wp: T, s: T) -> T {
    let jt = (-((s.ln() * -0.05).exp())).exp() * COLS as f64 - 1.0;
    let jt = T::select(s.gt(0.0), jt, T::from(-1.0));
    let jt = T::select(jt.is_finite(), jt, T::from(COLS as f64 - 1.0));
    // The columns are picked by the value (a table lookup); the weight carries s's
    // derivative: the derivative of the bilinear interpolation, constant inside a cell.
    let f = jt.value().floor();
    let w = jt - f;
    let j0 = (f.max(0.0) as usize).min(COLS - 1);
    let j1 = (jt.value().ceil().max(0.0) as usize).min(COLS - 1);
    let a = w * (rows.0[j1] - rows.0[j0]) + rows.0[j0];
    let b = w * (rows.1[j1] - rows.1[j0]) + rows.1[j0];
    a + wp * (b - a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::special::erf;

    /// Beckmann's Smith Λ at a = μ: the EPD with p = 1 is the unit Beckmann distribution.
    fn beckmann_lambda(mu: f64) -> f64 {
        (erf(mu) - 1.0) / 2.0 + (-mu * mu).exp() / (2.0 * mu * PI.sqrt())
    }

    #[test]
    fn p_one_row_is_the_beckmann_smith_term() {
        // Row 4 holds p = 1, where the closed form is known.
        let r = row(4);
        assert_eq!(row_p(4), 1.0);
        let mut worst: f64 = 0.0;
        for (j, &g) in r.iter().enumerate().take(COLS - 1).skip(1) {
            let e = 1.0 / (1.0 + beckmann_lambda(1.0 / col_s(j)));
            worst = worst.max((g - e).abs() / e.max(1e-300));
        }
        assert!(worst < 1e-9, "worst relative error {worst}");
    }

    /// Independent check: Δ(s) = ∫_{1/s}^∞ (r s − 1) P2(r) dr, P2(r) = 2N ∫₀^∞ e^(−(r²+q²)^p) dq
    /// (the form of the paper's eqs. 36–37), by nested composite Simpson rules in the
    /// variables r = μ + t², q = v/(1 − v) … here: r = μ e^y, q = e^z on wide log ranges.
    fn lambda_nested(p: f64, s: f64) -> f64 {
        let mu = 1.0 / s;
        let n = p / (PI * crate::math::special::gamma(1.0 / p));
        let ln_rmax = 800f64.ln() / (2.0 * p);
        let simpson = |f: &dyn Fn(f64) -> f64, a: f64, b: f64, m: usize| {
            let h = (b - a) / m as f64;
            let mut s = f(a) + f(b);
            for k in 1..m {
                s += f(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
            }
            s * h / 3.0
        };
        let p2 = |r: f64| {
            // q = e^z, dq = q dz, z ∈ [−40, ln ρmax]
            let g = |z: f64| {
                let q = z.exp();
                (-(r * r + q * q).powf(p)).exp() * q
            };
            2.0 * n * simpson(&g, -40.0, ln_rmax + 1.0, 4000)
        };
        // r = μ(1 + t²)... use r = μ + e^y, y ∈ [−30, ln ρmax]; dr = e^y dy
        let g = |y: f64| {
            let e = y.exp();
            let r = mu + e;
            (r * s - 1.0) * p2(r) * e
        };
        simpson(&g, -30.0, ln_rmax + 1.0, 1200)
    }

    #[test]
    fn table_agrees_with_an_independent_double_integral() {
        // Nested 2-D quadrature of the paper's formula, at table nodes of several rows.
        let mut worst: f64 = 0.0;
        for &(i, j) in &[
            (0, 400),
            (9, 420),
            (24, 300),
            (24, 450),
            (49, 300),
            (99, 200),
        ] {
            let p = row_p(i);
            let s = col_s(j);
            let g = row(i)[j];
            let e = 1.0 / (1.0 + lambda_nested(p, s));
            let rel = (g - e).abs() / e;
            worst = worst.max(rel);
            assert!(rel < 1e-6, "p = {p}, s = {s}: table {g}, nested {e}");
        }
        crate::console::note(format_args!(
            "EPD G1 table vs nested integration: worst relative difference {worst:e}"
        ));
    }

    #[test]
    fn rows_are_monotone_from_one_to_zero() {
        for i in [0, 24, 99] {
            let r = row(i);
            assert_eq!(r[0], 1.0);
            assert_eq!(r[COLS - 1], 0.0);
            assert!(r.windows(2).all(|w| w[1] <= w[0] + 1e-15), "row {i}");
        }
    }

    #[test]
    fn interpolation_hits_nodes() {
        let (a, b) = (row(24), row(25));
        for j in [1, 300, 500, 998] {
            let s = col_s(j);
            assert!((interpolate((a, b), 0.0, s) - a[j]).abs() < 1e-9 * a[j].max(1e-12));
            assert!((interpolate((a, b), 1.0, s) - b[j]).abs() < 1e-9 * b[j].max(1e-12));
        }
        assert_eq!(interpolate((a, b), 0.3, 0.0), 1.0);
        assert_eq!(interpolate((a, b), 0.3, f64::INFINITY), 0.0);
    }
}
