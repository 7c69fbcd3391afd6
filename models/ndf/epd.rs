//! The exponential power distribution (EPD) of Holzschuch & Pacanowski 2017, "A Two-Scale
//! Microfacet Reflectance Model Combining Reflection and Diffraction", ACM TOG 36(4)
//! (SIGGRAPH), eqs. 34–38 and 49–50.
//!
//! D(m) = N_β exp(−(tan²θ/β²)^p) / cos⁴θ, N_β = p / (π Γ(1/p) β²) (0 for p ≤ eps).
//! G1(v) = 1/(1 + Λ(p, β tanθ_v)), bilinearly interpolated in a table computed by bbm
//! ([`g1table`]). Sampling (not visible normals): φ = 2πu₀,
//! tan²θ = β² (Q⁻¹(1/p, u₁))^(1/p) with Q⁻¹ the inverse regularised upper incomplete gamma
//! function ([`crate::math::special::gamma_q_inv`]); pdf = D(m) m.z.
//!
//! Parameters: `beta` β (roughness, 0.003, [0, 0.5]) and `p` (kurtosis, 0.2, [0, 5]).

pub mod g1table;

use super::{density_or_zero, Distribution, Ndf};
use crate::math::real::Mask;
use crate::math::special::gamma_q_inv;
use crate::math::special_of::SpecialOf;
use crate::math::{DVec3, Real, EPS, V3};
use std::f64::consts::PI;

/// The distribution over the number type `T` (f64 by default).
#[derive(Debug, Clone, Copy)]
pub struct Epd<T = f64> {
    pub beta: T,
    pub p: T,
    /// ln N_β (−∞ when D ≡ 0).
    ln_norm: T,
    /// The two table rows around p and the interpolation weight between them.
    rows: (&'static g1table::Row, &'static g1table::Row),
    wp: T,
}

impl<T: SpecialOf> Epd<T> {
    /// Build the distribution; computes (once per process) the G1 table rows it needs.
    pub fn new(beta: T, p: T) -> Self {
        let valid = p.gt(EPS) & beta.gt(0.0) & beta.is_finite() & p.is_finite();
        let ln_norm = p.ln() - PI.ln() - (T::from(1.0) / p).ln_gamma_of() - beta.ln() * 2.0;
        let ln_norm = T::select(valid, ln_norm, T::from(f64::NEG_INFINITY));
        // Row index 5/p − 1: floor/ceil clamped to the table, weight the fractional part
        // (the rows are picked by the value: a table lookup; the weight carries p's
        // derivative, so G1 is differentiated as the bilinear interpolation it is).
        let ip = T::select(p.gt(0.0), T::from(5.0) / p - 1.0, T::from(f64::INFINITY));
        let ip = T::select(ip.is_finite(), ip, T::from((g1table::ROWS - 1) as f64));
        let f = ip.value().floor();
        let wp = ip - f;
        let i0 = (f.max(0.0) as usize).min(g1table::ROWS - 1);
        let i1 = (ip.value().ceil().max(0.0) as usize).min(g1table::ROWS - 1);
        Epd {
            beta,
            p,
            ln_norm,
            rows: (g1table::row(i0), g1table::row(i1)),
            wp,
        }
    }
}

/// tan θ of a direction: √max(1 − z², 0)/z (as [`crate::math::spherical::tan_theta`]).
#[inline(always)]
fn tan_theta<T: Real>(v: V3<T>) -> T {
    (T::from(1.0) - v.z * v.z).max(T::from(0.0)).sqrt() / v.z
}

impl<T: SpecialOf> Distribution<T> for Epd<T> {
    fn d_of(&self, m: V3<T>) -> T {
        let zero = m.z.le(0.0) | self.ln_norm.eq(f64::NEG_INFINITY);
        if zero.all() {
            return T::from(0.0);
        }
        let c2 = m.z * m.z;
        let t2 = (T::from(1.0) - c2).max(T::from(0.0)) / c2;
        // At the normal (t2 = 0) the power is 0 for every p > 0; written as such, its
        // derivative is 0 rather than the 0·ln 0 of the general power rule.
        let power = (t2 / (self.beta * self.beta)).powf(self.p);
        let e = T::select(t2.gt(0.0), power, T::from(0.0));
        let d = (self.ln_norm - e - c2.ln() * 2.0).exp();
        T::select(zero | !d.is_finite(), T::from(0.0), d)
    }

    fn g1_of(&self, v: V3<T>, m: V3<T>) -> T {
        let zero = v.z.le(0.0) | v.dot(m).le(0.0);
        if zero.all() {
            return T::from(0.0);
        }
        let t = tan_theta(v) * self.beta;
        let g = g1table::interpolate(self.rows, self.wp, t);
        // f64::clamp(g, 0, 1), as selects.
        let g = T::select(
            g.lt(0.0),
            T::from(0.0),
            T::select(g.gt(1.0), T::from(1.0), g),
        );
        T::select(zero, T::from(0.0), g)
    }

    fn pdf_of(&self, _wo: V3<T>, m: V3<T>) -> T {
        // D(m) m.z: the normal is drawn from D itself, not from the visible normals.
        let p = density_or_zero(self.d_of(m) * m.z);
        T::select(m.z.le(0.0), T::from(0.0), p)
    }
}

impl Ndf for Epd<f64> {
    fn sample(&self, _wo: DVec3, u: [f64; 2]) -> DVec3 {
        // No sample when D ≡ 0 (p ≤ eps, β = 0): every pdf is 0 there.
        if !(0.0..=1.0).contains(&u[0])
            || !(0.0..=1.0).contains(&u[1])
            || self.ln_norm == f64::NEG_INFINITY
        {
            return DVec3::ZERO;
        }
        let (sp, cp) = (2.0 * PI * u[0]).sin_cos();
        let inv_p = 1.0 / self.p;
        let g = gamma_q_inv(inv_p, u[1]);
        // ln tan²θ = 2 ln β + ln(g)/p, kept finite.
        let lt2 = 2.0 * self.beta.ln() + g.ln() * inv_p;
        let (ct, st) = if lt2 < -700.0 || lt2.is_nan() {
            (1.0, 0.0)
        } else if lt2 > 700.0 {
            (0.0, 1.0)
        } else {
            let t2 = lt2.exp();
            let ct = 1.0 / (1.0 + t2).sqrt();
            (ct, (t2 / (1.0 + t2)).sqrt())
        };
        DVec3::new(cp * st, sp * st, ct)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::spherical;

    #[test]
    fn projected_area_integrates_to_one() {
        // ∫ D m.z dω = 1 (midpoint rule in θ, with θ substituted so the peak is resolved).
        for &(beta, p) in &[(0.3, 0.8), (0.1, 2.0), (0.3, 1.5), (0.05, 0.5)] {
            let d = Epd::new(beta, p);
            let n = 200_000;
            let mut s = 0.0;
            for i in 0..n {
                // θ = atan(x), x = tan θ ∈ (0, ∞) through x = y/(1 − y)
                let y = (i as f64 + 0.5) / n as f64;
                let x = y / (1.0 - y);
                let dx = 1.0 / (1.0 - y).powi(2);
                let t = x.atan();
                let dt = dx / (1.0 + x * x);
                let m = spherical::from_angles(0.0, t);
                s += d.d(m) * m.z * t.sin() * dt;
            }
            s *= 2.0 * PI / n as f64;
            assert!((s - 1.0).abs() < 1e-4, "β = {beta}, p = {p}: {s}");
        }
    }

    #[test]
    fn sampled_tangents_follow_the_gamma_law() {
        // u = (tan θ/β)^(2p) is Gamma(1/p, 1) distributed: its mean is 1/p.
        let d = Epd::new(0.2, 0.7);
        let n = 20_000;
        let mut mean = 0.0;
        for k in 0..n {
            let m = d.sample(DVec3::Z, [0.3, (k as f64 + 0.5) / n as f64]);
            let t = spherical::tan_theta(m) / d.beta;
            mean += t.powf(2.0 * d.p);
        }
        mean /= n as f64;
        assert!((mean - 1.0 / 0.7).abs() < 1e-3, "{mean}");
    }
}
