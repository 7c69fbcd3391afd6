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

use super::{finite_or_zero, projected_normal_pdf, Distribution, Ndf};
use crate::math::special::{gamma_q_inv, ln_gamma};
use crate::math::V3;
use crate::math::{DVec3, EPS};
use std::f64::consts::PI;

#[derive(Debug, Clone, Copy)]
pub struct Epd {
    pub beta: f64,
    pub p: f64,
    /// ln N_β (−∞ when D ≡ 0).
    ln_norm: f64,
    /// The two table rows around p and the interpolation weight between them.
    rows: (&'static g1table::Row, &'static g1table::Row),
    wp: f64,
}

impl Epd {
    /// Build the distribution; computes (once per process) the G1 table rows it needs.
    pub fn new(beta: f64, p: f64) -> Self {
        let ln_norm = if p > EPS && beta > 0.0 && beta.is_finite() && p.is_finite() {
            p.ln() - PI.ln() - ln_gamma(1.0 / p) - 2.0 * beta.ln()
        } else {
            f64::NEG_INFINITY
        };
        // Row index 5/p − 1: floor/ceil clamped to the table, weight the fractional part.
        let ip = if p > 0.0 {
            5.0 / p - 1.0
        } else {
            f64::INFINITY
        };
        let ip = if ip.is_finite() {
            ip
        } else {
            (g1table::ROWS - 1) as f64
        };
        let f = ip.floor();
        let wp = ip - f;
        let i0 = (f.max(0.0) as usize).min(g1table::ROWS - 1);
        let i1 = (ip.ceil().max(0.0) as usize).min(g1table::ROWS - 1);
        Epd {
            beta,
            p,
            ln_norm,
            rows: (g1table::row(i0), g1table::row(i1)),
            wp,
        }
    }
}

impl Distribution<f64> for Epd {
    fn d_of(&self, m: V3<f64>) -> f64 {
        let m = DVec3::from(m);
        if m.z <= 0.0 || self.ln_norm == f64::NEG_INFINITY {
            return 0.0;
        }
        let c2 = m.z * m.z;
        let t2 = (1.0 - c2).max(0.0) / c2;
        let e = (t2 / (self.beta * self.beta)).powf(self.p);
        let d = (self.ln_norm - e - 2.0 * c2.ln()).exp();
        finite_or_zero(d)
    }

    fn g1_of(&self, v: V3<f64>, m: V3<f64>) -> f64 {
        let v = DVec3::from(v);
        let m = DVec3::from(m);
        if v.z <= 0.0 || v.dot(m) <= 0.0 {
            return 0.0;
        }
        let t = crate::math::spherical::tan_theta(v) * self.beta;
        g1table::interpolate(self.rows, self.wp, t).clamp(0.0, 1.0)
    }

    fn pdf_of(&self, _wo: V3<f64>, m: V3<f64>) -> f64 {
        let m = DVec3::from(m);
        projected_normal_pdf(self, m)
    }
}

impl Ndf for Epd {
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
