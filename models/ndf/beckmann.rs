//! Beckmann distribution (Beckmann & Spizzichino 1963, "The Scattering of Electromagnetic
//! Waves from Rough Surfaces"), in the form of Walter, Marschner, Li & Torrance 2007
//! ("Microfacet Models for Refraction through Rough Surfaces", EGSR), anisotropic as in
//! Heitz 2014 ("Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs",
//! JCGT 3(2)).
//!
//! D(m) = exp(−((m.x/αx)² + (m.y/αy)²)/cos²θ) / (π αx αy cos⁴θ); Cook & Torrance's 1982 form
//! ([`Beckmann::unnormalized`]) drops the 1/π.
//!
//! Masking for eval, as BBM: Walter's rational fit of the Smith G1 with
//! a = v.z / √(v.x²αx² + v.y²αy²): G1 = (3.535a + 2.181a²)/(1 + 2.276a + 2.577a²) for a < 1.6,
//! else 1.
//!
//! Sampling: exact visible normals (Heitz & d'Eon 2014, "Importance Sampling Microfacet-Based
//! BSDFs using the Distribution of Visible Normals", EGSR; the slope inversion of Jakob 2014,
//! "An Improved Visible Normal Sampling Routine for the Beckmann Distribution"): stretch the
//! view by (αx, αy), draw the slope x̃ from the CDF
//! C(x) = (erfc(−x) + tanθ e^(−x²)/√π) / (erfc(−cotθ) + tanθ e^(−cot²θ)/√π), x ≤ cotθ,
//! by safeguarded Newton iteration, ỹ = erf⁻¹(2u₁ − 1), rotate to the view azimuth and
//! unstretch. The density of these samples is D(m) G1*(wo) max(0, wo·m) / wo.z with the *exact*
//! Smith G1* = 1/(1 + Λ), Λ(a) = (erf(a) − 1)/2 + e^(−a²)/(2a√π), always with the normalised
//! D; that is what [`Ndf::pdf`] returns. (BBM instead normalises its CDF with e^(−cos²θ) and
//! uses the rational G1 and, for Cook's form, the unnormalised D in the pdf: its samples do
//! not follow its pdf. See docs/deviations.md.)

use super::{density_or_zero, Distribution, FamilyVisitor, Ndf};
use crate::math::special::erfc;
use crate::math::{DVec3, Real, V3};
use std::f64::consts::PI;

const INV_SQRT_PI: f64 = 0.564_189_583_547_756_3;

/// The Beckmann distribution over the number type `T` (f64 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beckmann<T = f64> {
    pub alpha_x: T,
    pub alpha_y: T,
    /// Factor of D in eval: 1/π (normalised) or 1 (Cook & Torrance 1982).
    pub d_scale: f64,
}

impl<T: Real> Beckmann<T> {
    /// The normalised isotropic distribution.
    pub fn isotropic(alpha: T) -> Self {
        Self::anisotropic(alpha, alpha)
    }
    /// The normalised anisotropic distribution (αx along x, αy along y).
    pub fn anisotropic(alpha_x: T, alpha_y: T) -> Self {
        Beckmann {
            alpha_x,
            alpha_y,
            d_scale: 1.0 / PI,
        }
    }
    /// Cook & Torrance's isotropic form without the 1/π (eval only; sampling and pdf use the
    /// normalised distribution).
    pub fn unnormalized(alpha: T) -> Self {
        Beckmann {
            alpha_x: alpha,
            alpha_y: alpha,
            d_scale: 1.0,
        }
    }

    /// exp(−((m.x/αx)² + (m.y/αy)²)/cos²θ) / (αx αy cos⁴θ), without any 1/π.
    #[inline(always)]
    fn d_raw_of(&self, m: V3<T>) -> T {
        let c2 = m.z * m.z;
        let e = ((m.x / self.alpha_x).powi(2) + (m.y / self.alpha_y).powi(2)) / c2;
        let d = (-e).exp() / (self.alpha_x * self.alpha_y * c2 * c2);
        T::select(m.z.le(0.0) | !d.is_finite(), T::from(0.0), d)
    }

    /// a = 1/(α(φ) tanθ) = v.z / √(v.x²αx² + v.y²αy²) (∞ at the normal).
    #[inline(always)]
    fn a_of(&self, v: V3<T>) -> T {
        let s = ((v.x * self.alpha_x).powi(2) + (v.y * self.alpha_y).powi(2)).sqrt();
        T::select(s.eq(0.0), T::from(f64::INFINITY), v.z / s)
    }

    /// The exact Smith Λ of the Beckmann distribution for direction v (∞ below the horizon).
    #[inline(always)]
    pub fn lambda_exact_of(&self, v: V3<T>) -> T {
        let a = self.a_of(v);
        // (erf(a) − 1)/2 + e^(−a²)/(2a√π); written with erfc for accuracy at large a.
        let l = ((-a * a).exp() * INV_SQRT_PI / a - a.erfc()) * 0.5;
        let l = T::select(
            !a.is_finite() | a.gt(26.0),
            T::from(0.0),
            l.max(T::from(0.0)),
        );
        T::select(v.z.le(0.0), T::from(f64::INFINITY), l)
    }

    /// The exact Smith G1 = 1/(1 + Λ): the normalisation of the visible-normal sampler.
    #[inline(always)]
    pub fn g1_exact_of(&self, v: V3<T>) -> T {
        let l = self.lambda_exact_of(v);
        let g1 = T::from(1.0) / (l + 1.0);
        T::select(v.z.le(0.0) | !l.is_finite(), T::from(0.0), g1)
    }

    /// The visible-normal density at m (m.z, wo.z > 0) given the view's exact G1.
    #[inline(always)]
    fn pdf_with_g1_of(&self, wo: V3<T>, m: V3<T>, g1: T) -> T {
        let d = self.d_raw_of(m) / PI;
        density_or_zero(d * g1 * wo.dot(m).max(T::from(0.0)) / wo.z)
    }
}

impl Beckmann {
    /// The normalised D (∫ D m.z dω = 1).
    #[inline]
    pub fn d_normalized(&self, m: DVec3) -> f64 {
        self.d_raw_of(m.into()) / PI
    }

    /// The exact Smith Λ of the Beckmann distribution for direction v (v.z > 0).
    pub fn lambda_exact(&self, v: DVec3) -> f64 {
        self.lambda_exact_of(v.into())
    }

    /// The exact Smith G1 = 1/(1 + Λ): the normalisation of the visible-normal sampler.
    pub fn g1_exact(&self, v: DVec3) -> f64 {
        self.g1_exact_of(v.into())
    }
}

impl<T: Real> Distribution<T> for Beckmann<T> {
    #[inline(always)]
    fn d_of(&self, m: V3<T>) -> T {
        self.d_raw_of(m) * self.d_scale
    }

    #[inline(always)]
    fn g1_of(&self, v: V3<T>, m: V3<T>) -> T {
        let back = v.z.le(0.0) | v.dot(m).le(0.0);
        T::select(back, T::from(0.0), rational_g1(self.a_of(v)))
    }

    #[inline(always)]
    fn pdf_of(&self, wo: V3<T>, m: V3<T>) -> T {
        let p = self.pdf_with_g1_of(wo, m, self.g1_exact_of(wo));
        T::select(m.z.le(0.0) | wo.z.le(0.0), T::from(0.0), p)
    }

    /// Only the normalised distribution (Cook & Torrance's unnormalised form is not a
    /// distribution of normals).
    fn roughness_of(&self) -> Option<[T; 2]> {
        (self.d_scale == 1.0 / PI).then_some([self.alpha_x, self.alpha_y])
    }

    fn visit_family<V: FamilyVisitor>(&self, visitor: V) -> Option<V::Output> {
        (self.d_scale == 1.0 / PI).then(|| visitor.visit(&Beckmann::isotropic(1.0)))
    }
}

/// The rational fit of Walter et al. 2007 (eq. 27) for the Beckmann Smith G1, in terms of a.
#[inline(always)]
pub fn rational_g1<T: Real>(a: T) -> T {
    let fit = (a * 3.535 + a * 2.181 * a) / (a * 2.276 + 1.0 + a * 2.577 * a);
    T::select(a.lt(1.6), fit, T::from(1.0))
}

/// erfc⁻¹(z) for z ∈ (0, 1] (returns x ≥ 0 with erfc(x) = z). Newton iteration on
/// ln erfc(x) − ln z, which is concave and decreasing (so after the first step the iterates
/// decrease monotonically to the root), from Winitzki's approximation (~1e-3 relative),
/// written with ln(1 − y²) = ln z + ln(2 − z) so that it stays accurate for tiny z.
pub fn erfcinv(z: f64) -> f64 {
    if z >= 1.0 {
        return 0.0;
    }
    let z = z.max(1e-300);
    let lz = z.ln();
    let mut x = winitzki(lz + (2.0 - z).ln());
    for _ in 0..60 {
        let e = erfc(x);
        if e <= 0.0 {
            break;
        }
        let g = e.ln() - lz;
        // g' = −(2/√π) e^(−x²) / erfc(x)
        let dg = -2.0 * INV_SQRT_PI * (-x * x).exp() / e;
        if dg == 0.0 {
            break;
        }
        let step = g / dg;
        x -= step;
        if step.abs() <= 1e-15 * (1.0 + x.abs()) {
            break;
        }
    }
    x.max(0.0)
}

/// erf⁻¹(2u − 1) for u ∈ [0, 1], accurate in both tails (a standard normal quantile / √2).
pub fn erfinv_2u_minus_1(u: f64) -> f64 {
    if u < 0.5 {
        -erfcinv(2.0 * u)
    } else {
        erfcinv(2.0 * (1.0 - u))
    }
}

/// The largest |slope| (in units of α) the sampler produces: the mass beyond is < 1e-300.
const SLOPE_LIMIT: f64 = 26.0;

/// Draw the slope x̃ of the visible-slope distribution of the unit-roughness Beckmann
/// distribution for a view with tanθ = `t` (azimuth 0), from u ∈ [0, 1]:
/// density ∝ max(0, 1 − x t) e^(−x²). Exact inversion of its CDF (to ~1e-12 in x). A `u`
/// within the mass beyond the slope limit (< 1e-295, so u = 0 in practice) gives −∞, the
/// limit: a microfacet normal at the horizon.
pub fn sample_visible_slope_x(t: f64, u: f64) -> f64 {
    let cot = if t > 0.0 { 1.0 / t } else { f64::INFINITY };
    let hi0 = cot.min(SLOPE_LIMIT);
    // Unnormalised CDF: erfc(−x) + t e^(−x²)/√π (twice the CDF of the paper).
    let cdf = |x: f64| erfc(-x) + t * (-x * x).exp() * INV_SQRT_PI;
    let total = if cot > SLOPE_LIMIT { 2.0 } else { cdf(cot) };
    let target = u.clamp(0.0, 1.0) * total;
    if target <= cdf(-SLOPE_LIMIT) {
        return f64::NEG_INFINITY;
    }
    let (mut lo, mut hi) = (-SLOPE_LIMIT, hi0);
    // In the lower tail the CDF falls like e^(−x²), where Newton on the CDF itself creeps
    // by 1/(2|x|) a step (a hundred steps end near x = −11.6 whatever u is): there Newton
    // runs on ln CDF, which is nearly quadratic, from x = −√(−ln target).
    let log_space = target < 1e-6 * total;
    let mut x = if log_space {
        -(-target.ln()).max(0.0).sqrt()
    } else {
        // Jakob 2014's fit of the inverse in the erf domain, mapped back with a cheap
        // erf⁻¹ (Winitzki's approximation); Newton polishes it.
        let theta = t.atan();
        let fit = 1.0 + theta * (-0.876 + theta * (0.4265 - 0.0594 * theta));
        let c_erf = 1.0 - erfc(hi0);
        let b = c_erf - (1.0 + c_erf) * (1.0 - u).max(0.0).powf(fit);
        erfinv_approx(b)
    };
    if !(x > lo && x < hi) {
        x = 0.5 * (lo + hi);
    }
    for _ in 0..100 {
        let c = cdf(x);
        let f = if log_space {
            c.ln() - target.ln()
        } else {
            c - target
        };
        if f == 0.0 {
            return x;
        }
        if f > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        let density = 2.0 * INV_SQRT_PI * (-x * x).exp() * (1.0 - x * t);
        let df = if log_space { density / c } else { density };
        let mut next = if df > 0.0 { x - f / df } else { f64::NAN };
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - x).abs() <= 1e-13 * (1.0 + x.abs()) || hi - lo <= 1e-14 * (1.0 + x.abs()) {
            return next;
        }
        x = next;
    }
    x
}

/// Winitzki's closed-form approximation of erf⁻¹ (relative error ~1e-3): an initial guess.
fn erfinv_approx(y: f64) -> f64 {
    let y = y.clamp(-1.0 + 1e-16, 1.0 - 1e-16);
    let r = winitzki((1.0 - y * y).ln());
    if y < 0.0 {
        -r
    } else {
        r
    }
}

/// Winitzki's |erf⁻¹(y)| in terms of l = ln(1 − y²).
#[inline]
fn winitzki(l: f64) -> f64 {
    let a = 0.147;
    let t = 2.0 / (PI * a) + 0.5 * l;
    ((t * t - l / a).sqrt() - t).max(0.0).sqrt()
}

impl Ndf for Beckmann {
    fn sample(&self, wo: DVec3, u: [f64; 2]) -> DVec3 {
        if !(0.0..=1.0).contains(&u[0]) || !(0.0..=1.0).contains(&u[1]) || wo.z <= 0.0 {
            return DVec3::ZERO;
        }
        // Stretch the view to unit roughness.
        let v = DVec3::new(wo.x * self.alpha_x, wo.y * self.alpha_y, wo.z).normalize();
        let sxy = (v.x * v.x + v.y * v.y).sqrt();
        let (t, cp, sp) = if sxy > 0.0 {
            (sxy / v.z, v.x / sxy, v.y / sxy)
        } else {
            (0.0, 1.0, 0.0)
        };
        // Beyond the slope limit (u at 0 or 1 in practice) the limit is a normal at the
        // horizon, where the density vanishes: no sample.
        let x = sample_visible_slope_x(t, u[0]);
        let y = erfinv_2u_minus_1(u[1]);
        if !(x.is_finite() && y.abs() < SLOPE_LIMIT) {
            return DVec3::ZERO;
        }
        // Rotate to the view azimuth, unstretch.
        let sx = (cp * x - sp * y) * self.alpha_x;
        let sy = (sp * x + cp * y) * self.alpha_y;
        let m = DVec3::new(-sx, -sy, 1.0).normalize();
        if m.is_finite() {
            m
        } else {
            DVec3::ZERO
        }
    }

    /// The exact G1 of the view (an erfc and an exp) once for all the normals.
    fn pdf_many(&self, wo: DVec3, m: &[DVec3], out: &mut [f64]) {
        if wo.z <= 0.0 {
            return out.fill(0.0);
        }
        let g1 = self.g1_exact(wo);
        for (p, &m) in out.iter_mut().zip(m) {
            *p = if m.z <= 0.0 {
                0.0
            } else {
                self.pdf_with_g1_of(wo.into(), m.into(), g1)
            };
        }
    }

    fn with_roughness(&self, alpha: f64) -> Option<Self> {
        (self.d_scale == 1.0 / PI).then(|| Beckmann::isotropic(alpha))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::spherical;

    fn integrate_hemisphere(f: impl Fn(DVec3) -> f64, nt: usize, np: usize) -> f64 {
        let mut s = 0.0;
        for i in 0..nt {
            let t = (i as f64 + 0.5) / nt as f64 * PI / 2.0;
            for j in 0..np {
                let p = (j as f64 + 0.5) / np as f64 * 2.0 * PI;
                s += f(spherical::from_angles(p, t)) * t.sin();
            }
        }
        s * (PI / 2.0 / nt as f64) * (2.0 * PI / np as f64)
    }

    #[test]
    fn projected_area_integrates_to_one() {
        for b in [
            Beckmann::isotropic(0.3),
            Beckmann::isotropic(0.8),
            Beckmann::anisotropic(0.2, 0.5),
        ] {
            let s = integrate_hemisphere(|m| b.d(m) * m.z, 3000, 200);
            assert!((s - 1.0).abs() < 1e-3, "{b:?}: {s}");
        }
        // Cook's form is π times larger.
        let b = Beckmann::unnormalized(0.3);
        let s = integrate_hemisphere(|m| b.d(m) * m.z, 3000, 50);
        assert!((s - PI).abs() < 3e-3, "{s}");
    }

    #[test]
    fn exact_g1_normalises_the_visible_normals() {
        // ∫ D(m) G1(wo) max(0, wo·m)/wo.z dω = 1 defines the Smith G1 (Heitz 2014, eq. 17).
        for b in [Beckmann::isotropic(0.5), Beckmann::anisotropic(0.2, 0.7)] {
            for wo in [
                DVec3::new(0.3, 0.1, 0.9).normalize(),
                DVec3::new(-0.8, 0.5, 0.2).normalize(),
                DVec3::new(0.99, 0.0, 0.05).normalize(),
            ] {
                let s = integrate_hemisphere(|m| b.pdf(wo, m), 3000, 400);
                assert!((s - 1.0).abs() < 2e-3, "{b:?} {wo}: {s}");
            }
        }
    }

    #[test]
    fn rational_g1_is_close_to_the_exact_one() {
        // Walter et al. quote < 0.35% error for the rational approximation.
        let b = Beckmann::isotropic(0.4);
        for k in 1..90 {
            let th = k as f64 / 90.0 * PI / 2.0;
            let v = spherical::from_angles(0.3, th);
            let (r, e) = (b.g1(v, DVec3::Z.lerp(v, 0.01)), b.g1_exact(v));
            assert!((r - e).abs() < 0.0045, "θ = {th}: {r} vs {e}");
        }
    }

    #[test]
    fn erfcinv_inverts_erfc() {
        for &z in &[1.0, 0.9, 0.5, 0.1, 1e-3, 1e-10, 1e-100, 1e-300] {
            let x = erfcinv(z);
            assert!(
                (erfc(x) / z - 1.0).abs() < 1e-12,
                "{z}: erfc({x}) = {}",
                erfc(x)
            );
        }
        // erf⁻¹(0.5) = 0.4769362762044699 (a table value).
        assert!((erfinv_2u_minus_1(0.75) - 0.476_936_276_204_469_9).abs() < 1e-14);
        assert!((erfinv_2u_minus_1(0.25) + 0.476_936_276_204_469_9).abs() < 1e-14);
    }

    #[test]
    fn slope_sampler_inverts_its_cdf() {
        for &t in &[0.0, 1e-6, 0.3, 1.0, 5.0, 100.0] {
            let cot: f64 = if t > 0.0 { 1.0 / t } else { f64::INFINITY };
            let c = |x: f64| erfc(-x) + t * (-x * x).exp() * INV_SQRT_PI;
            let total = if cot > SLOPE_LIMIT { 2.0 } else { c(cot) };
            for &u in &[1e-9, 0.01, 0.3, 0.5, 0.9, 0.999999] {
                let x = sample_visible_slope_x(t, u);
                assert!(x <= cot.min(SLOPE_LIMIT));
                assert!((c(x) / total - u).abs() < 1e-10, "t={t} u={u}: x={x}");
            }
            // The far lower tail, relative to u (Newton on the CDF itself stopped near
            // x = −11.6 for every u below 1e-60).
            for &u in &[1e-12, 1e-60, 1e-100, 1e-200, 1e-290] {
                let x = sample_visible_slope_x(t, u);
                assert!(
                    (c(x) / total / u - 1.0).abs() < 1e-9,
                    "t={t} u={u:e}: x={x}"
                );
            }
            // Beyond the slope limit: the limit, not a slope somewhere.
            assert_eq!(sample_visible_slope_x(t, 0.0), f64::NEG_INFINITY);
            assert_eq!(sample_visible_slope_x(t, 1e-300), f64::NEG_INFINITY);
        }
    }
}
