//! Fresnel reflectance of a conductor with complex index n + ik, in air (Shirley's thesis,
//! eqs. 2.4–2.7; the exact unpolarised formula), per RGB channel.
//!
//! With c = cos θ, s² = 1 − c², t = n² − k² − s², A = √(t² + 4n²k²), a = √(½(A + t)):
//! Rs = (A − 2ac + c²)/(A + 2ac + c²), Rp = Rs (c²A − 2ac s² + s⁴)/(c²A + 2ac s² + s⁴),
//! F = ½(Rs + Rp).

use super::FresnelOf;
use crate::math::dual::Dual;
use crate::math::rgb::Rgb;
use crate::math::Real;
use crate::spectrum::Spectrum;

/// The complex index per channel, over the number type `T` (f64 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Complex<T = f64> {
    /// Real part n per channel.
    pub n: Rgb<T>,
    /// Imaginary part k per channel.
    pub k: Rgb<T>,
}

impl<T: Real> Complex<T> {
    /// The same index in every channel.
    pub fn scalar(n: T, k: T) -> Self {
        Complex {
            n: Rgb::splat(n),
            k: Rgb::splat(k),
        }
    }

    /// Reflectance of one channel.
    #[inline(always)]
    pub fn channel(n: T, k: T, c: T) -> T {
        let c2 = c * c;
        let s2 = T::from(1.0) - c2;
        let t = n * n - k * k - s2;
        let a2b2 = (t * t + n * 4.0 * n * k * k).safe_sqrt();
        let a = ((a2b2 + t) * 0.5).safe_sqrt();
        let rs = (a2b2 - a * 2.0 * c + c2) / (a2b2 + a * 2.0 * c + c2);
        let rp = rs * (c2 * a2b2 - (a * 2.0 * c - s2) * s2) / (c2 * a2b2 + (a * 2.0 * c + s2) * s2);
        (rs + rp) * 0.5
    }

    /// Every channel's reflectance.
    #[inline(always)]
    fn channels(&self, c: T) -> Rgb<T> {
        Rgb(std::array::from_fn(|i| {
            Self::channel(self.n.0[i], self.k.0[i], c)
        }))
    }
}

impl FresnelOf<f64> for Complex<f64> {
    #[inline(always)]
    fn fresnel(&self, c: f64) -> Rgb<f64> {
        // One index for every channel (the He models' default): one channel's work, the
        // same bits.
        let [n, k] = [self.n.0, self.k.0];
        if n.iter().all(|&x| x == n[0]) && k.iter().all(|&x| x == k[0]) {
            return Rgb::splat(Self::channel(n[0], k[0], c));
        }
        self.channels(c)
    }
}

/// Over dual numbers every channel is computed: channels of equal value may carry different
/// derivatives (each number of an RGB index is an input of its own).
impl<const N: usize> FresnelOf<Dual<N>> for Complex<Dual<N>> {
    #[inline(always)]
    fn fresnel(&self, c: Dual<N>) -> Rgb<Dual<N>> {
        self.channels(c)
    }
}

impl From<(Spectrum, Spectrum)> for Complex<f64> {
    fn from((n, k): (Spectrum, Spectrum)) -> Self {
        Complex {
            n: n.into(),
            k: k.into(),
        }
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
