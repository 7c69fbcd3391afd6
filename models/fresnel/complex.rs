//! Fresnel reflectance of a conductor with complex index n + ik, in air (Shirley's thesis,
//! eqs. 2.4–2.7; the exact unpolarised formula), per RGB channel.
//!
//! With c = cos θ, s² = 1 − c², t = n² − k² − s², A = √(t² + 4n²k²), a = √(½(A + t)):
//! Rs = (A − 2ac + c²)/(A + 2ac + c²), Rp = Rs (c²A − 2ac s² + s⁴)/(c²A + 2ac s² + s⁴),
//! F = ½(Rs + Rp).

use super::FresnelOf;
use crate::math::rgb::Rgb;
use crate::math::safe_sqrt;
use crate::spectrum::Spectrum;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Complex {
    /// Real part n per channel.
    pub n: Spectrum,
    /// Imaginary part k per channel.
    pub k: Spectrum,
}

impl Complex {
    /// The same index in every channel.
    pub fn scalar(n: f64, k: f64) -> Self {
        Complex {
            n: Spectrum::splat(n),
            k: Spectrum::splat(k),
        }
    }

    /// Reflectance of one channel.
    pub fn channel(n: f64, k: f64, c: f64) -> f64 {
        let c2 = c * c;
        let s2 = 1.0 - c2;
        let t = n * n - k * k - s2;
        let a2b2 = safe_sqrt(t * t + 4.0 * n * n * k * k);
        let a = safe_sqrt(0.5 * (a2b2 + t));
        let rs = (a2b2 - 2.0 * a * c + c2) / (a2b2 + 2.0 * a * c + c2);
        let rp = rs * (c2 * a2b2 - (2.0 * a * c - s2) * s2) / (c2 * a2b2 + (2.0 * a * c + s2) * s2);
        0.5 * (rs + rp)
    }
}

impl FresnelOf<f64> for Complex {
    fn fresnel(&self, c: f64) -> Rgb<f64> {
        Rgb::from(self.eval_f64(c))
    }
}

impl Complex {
    #[inline(always)]
    fn eval_f64(&self, c: f64) -> Spectrum {
        // One index for every channel (the He models' default): one channel's work, the
        // same bits.
        if self.n.0.iter().all(|&n| n == self.n[0]) && self.k.0.iter().all(|&k| k == self.k[0]) {
            return Spectrum::splat(Self::channel(self.n[0], self.k[0], c));
        }
        Spectrum::new(
            Self::channel(self.n[0], self.k[0], c),
            Self::channel(self.n[1], self.k[1], c),
            Self::channel(self.n[2], self.k[2], c),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::fresnel::cook::Cook;
    use crate::models::fresnel::Fresnel;

    #[test]
    fn dielectric_case_matches_cook() {
        for c in [0.05, 0.3, 0.7, 1.0] {
            let a = Complex::channel(1.5, 0.0, c);
            let b = Cook { eta: 1.5 }.scalar(c);
            assert!((a - b).abs() < 1e-12, "{c}: {a} vs {b}");
        }
    }

    #[test]
    fn one_index_for_every_channel_is_each_channels_value() {
        let grey = Complex::scalar(0.2, 3.0);
        let mut tinted = grey;
        tinted.k.0[2] = 3.0 + 1e-9;
        for c in [0.05, 0.3, 0.7, 1.0] {
            let g = grey.eval(c);
            assert_eq!(g, Spectrum::splat(Complex::channel(0.2, 3.0, c)));
            let t = tinted.eval(c);
            assert_eq!((t[0], t[1]), (g[0], g[1]));
            assert_eq!(t[2], Complex::channel(0.2, 3.0 + 1e-9, c));
        }
    }

    #[test]
    fn conductor_normal_incidence() {
        // ((n−1)² + k²)/((n+1)² + k²)
        let (n, k) = (0.2, 3.0);
        let e = ((n - 1.0f64).powi(2) + k * k) / ((n + 1.0f64).powi(2) + k * k);
        assert!((Complex::channel(n, k, 1.0) - e).abs() < 1e-12);
    }
}
