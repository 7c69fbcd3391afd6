//! sin and cos of a + δ for a fixed a (whose sine and cosine are known) and a small δ, without
//! a call to sin_cos: the jittered angles of a plot's pixel (a = the pixel's corner).
//!
//! sin δ and cos δ by their Taylor polynomials to δ¹¹ and δ¹⁰: for |δ| ≤ [`SMALL_ANGLE`] the
//! remainders are below δ¹³/13! < 1.7e-23 and δ¹²/12! < 2.1e-21, far below an ulp; the sum
//! formulas sin(a + δ) = sin a cos δ + cos a sin δ, cos(a + δ) = cos a cos δ − sin a sin δ
//! add a few roundings: an absolute error below [`SMALL_ANGLE_MAX_ERROR`] (tested).

/// Largest |δ| for which [`AngleBase::sin_cos_plus`] holds its bound.
pub const SMALL_ANGLE: f64 = 0.1;

/// Largest absolute error of [`AngleBase::sin_cos_plus`] for |δ| ≤ [`SMALL_ANGLE`].
pub const SMALL_ANGLE_MAX_ERROR: f64 = 4.0 * f64::EPSILON;

/// (sin δ, cos δ) for |δ| ≤ [`SMALL_ANGLE`]: Horner's rule in δ² with the reciprocal
/// factorials as constants (multiplications, where nested divisions by 6, 20, 42, ... cost
/// ten divisions per call, a third of an eval plot's time).
#[inline]
pub fn sin_cos_small(d: f64) -> (f64, f64) {
    const S: [f64; 5] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
    ];
    const C: [f64; 5] = [
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
    ];
    let d2 = d * d;
    let poly = |k: &[f64; 5]| k.iter().rev().fold(0.0, |p, &c| (p + c) * d2);
    (d + d * poly(&S), 1.0 + poly(&C))
}

/// A fixed angle a, by its sine and cosine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleBase {
    pub sin: f64,
    pub cos: f64,
}

impl AngleBase {
    pub fn new(a: f64) -> AngleBase {
        let (sin, cos) = a.sin_cos();
        AngleBase { sin, cos }
    }

    /// (sin(a + δ), cos(a + δ)) for |δ| ≤ [`SMALL_ANGLE`].
    #[inline]
    pub fn sin_cos_plus(&self, d: f64) -> (f64, f64) {
        let (s, c) = sin_cos_small(d);
        (self.sin * c + self.cos * s, self.cos * c - self.sin * s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_plus_is_within_its_bound() {
        // a + δ exact in f64 (a on a grid of 2⁻⁶, δ of 2⁻²⁰), so std's sin_cos of the sum is
        // within 1 ulp (below ε absolute) of the truth.
        let mut worst = 0.0f64;
        for i in -450..=450 {
            let a = i as f64 / 64.0;
            let base = AngleBase::new(a);
            for j in (-104_857..=104_857).step_by(97) {
                let d = j as f64 / (1u64 << 20) as f64;
                let (s, c) = base.sin_cos_plus(d);
                let (ws, wc) = (a + d).sin_cos();
                worst = worst.max((s - ws).abs()).max((c - wc).abs());
            }
        }
        assert!(
            worst <= SMALL_ANGLE_MAX_ERROR - f64::EPSILON,
            "worst {worst:e}"
        );
    }

    #[test]
    fn small_angles_match_std() {
        for d in [0.0, 1e-300, 1e-9, 0.01, -0.05, 0.1] {
            let (s, c) = sin_cos_small(d);
            let (ws, wc) = f64::sin_cos(d);
            assert!(
                (s - ws).abs() <= f64::EPSILON * ws.abs().max(1e-300)
                    && (c - wc).abs() <= f64::EPSILON,
                "{d}"
            );
        }
    }
}
