//! GGX / Trowbridge-Reitz distribution (Walter, Marschner, Li, Torrance 2007, "Microfacet
//! Models for Refraction through Rough Surfaces", EGSR), anisotropic form of Heitz 2014
//! ("Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs", JCGT 3(2)).
//!
//! D(m) = 1 / (π αx αy ((m.x/αx)² + (m.y/αy)² + m.z²)²)
//! Λ(v) = (−1 + √(1 + α(φ)² tan²θ)) / 2 with the projected α(φ)² = cos²φ αx² + sin²φ αy²,
//! G1 = 1 / (1 + Λ). Visible normals are sampled with Heitz 2018, "Sampling the GGX
//! Distribution of Visible Normals", JCGT 7(4); pdf = D G1(wo) |wo·m| / wo.z.

use super::{Distribution, FamilyVisitor, Ndf};
use crate::math::{safe_sqrt, DVec3, Real, EPS, V3};
use std::f64::consts::PI;

/// The GGX distribution with roughness (αx, αy), over the number type `T` (f64 by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ggx<T = f64> {
    pub alpha_x: T,
    pub alpha_y: T,
}

impl<T: Real> Ggx<T> {
    pub fn isotropic(alpha: T) -> Self {
        Ggx {
            alpha_x: alpha,
            alpha_y: alpha,
        }
    }
    pub fn anisotropic(alpha_x: T, alpha_y: T) -> Self {
        Ggx { alpha_x, alpha_y }
    }
    /// Smith's Λ for direction v (0 below the horizon).
    #[inline(always)]
    pub fn lambda_of(&self, v: V3<T>) -> T {
        let a2t2 = ((v.x * self.alpha_x).powi(2) + (v.y * self.alpha_y).powi(2)) / (v.z * v.z);
        let l = ((a2t2 + 1.0).sqrt() + -1.0) * 0.5;
        T::select(v.z.le(0.0), T::from(0.0), l)
    }
    /// [`Distribution::pdf_of`] given G1(wo) for a normal that faces wo.
    #[inline(always)]
    fn pdf_with_g1_of(&self, wo: V3<T>, m: V3<T>, g1_facing: T) -> T {
        let zero = T::from(0.0);
        let g1 = T::select(wo.dot(m).le(0.0), zero, g1_facing);
        let p = self.d_of(m) * g1 * wo.dot(m).abs() / wo.z;
        T::select(p.gt(0.0), p, zero)
    }
}

impl Ggx {
    /// Smith's Λ for direction v.
    pub fn lambda(&self, v: DVec3) -> f64 {
        self.lambda_of(v.into())
    }
}

impl<T: Real> Distribution<T> for Ggx<T> {
    #[inline(always)]
    fn d_of(&self, m: V3<T>) -> T {
        let (ax, ay) = (self.alpha_x, self.alpha_y);
        let t = (m.x / ax).powi(2) + (m.y / ay).powi(2) + m.z * m.z;
        let d = T::from(1.0) / (ax * PI * ay * t * t);
        T::select(m.z.le(0.0), T::from(0.0), d)
    }

    #[inline(always)]
    fn g1_of(&self, v: V3<T>, m: V3<T>) -> T {
        let g1 = T::from(1.0) / (self.lambda_of(v) + 1.0);
        T::select(v.z.le(0.0) | v.dot(m).le(0.0), T::from(0.0), g1)
    }

    #[inline(always)]
    fn pdf_of(&self, wo: V3<T>, m: V3<T>) -> T {
        let p = self.pdf_with_g1_of(wo, m, T::from(1.0) / (self.lambda_of(wo) + 1.0));
        T::select(m.z.le(0.0) | wo.z.le(0.0), T::from(0.0), p)
    }
    fn roughness_of(&self) -> Option<[T; 2]> {
        Some([self.alpha_x, self.alpha_y])
    }
    fn visit_family<V: FamilyVisitor>(&self, visitor: V) -> Option<V::Output> {
        Some(visitor.visit(&Ggx::isotropic(1.0)))
    }
}

/// The view-dependent part of Heitz 2018's sampler (the stretched view and its frame), built
/// once for many samples of one view.
struct ViewFrame {
    v: DVec3,
    t1: DVec3,
    t2: DVec3,
    /// 1/(1 + v.z): the share of the half disk seen in full.
    a: f64,
}

impl ViewFrame {
    #[inline]
    fn sample(&self, ggx: &Ggx, u: [f64; 2]) -> DVec3 {
        let (v, t1, t2, a) = (self.v, self.t1, self.t2, self.a);
        let r = u[0].sqrt();
        let phi = if u[1] < a {
            u[1] / a * PI
        } else {
            PI + (u[1] - a) / (1.0 - a) * PI
        };
        let p1 = r * phi.cos();
        let p2 = r * phi.sin() * if u[1] < a { 1.0 } else { v.z };
        let n = p1 * t1 + p2 * t2 + safe_sqrt(1.0 - p1 * p1 - p2 * p2) * v;
        DVec3::new(n.x * ggx.alpha_x, n.y * ggx.alpha_y, n.z.max(0.0)).normalize()
    }
}

impl Ggx {
    /// Heitz 2018: stretch the view (then sample the projected hemisphere, unstretch).
    #[inline]
    fn view_frame(&self, wo: DVec3) -> ViewFrame {
        let v = DVec3::new(wo.x * self.alpha_x, wo.y * self.alpha_y, wo.z).normalize();
        let t1 = if v.z < 1.0 - EPS {
            DVec3::new(v.y, -v.x, 0.0).normalize()
        } else {
            DVec3::X
        };
        ViewFrame {
            v,
            t1,
            t2: t1.cross(v),
            a: 1.0 / (1.0 + v.z),
        }
    }
}

impl Ndf for Ggx {
    fn sample(&self, wo: DVec3, u: [f64; 2]) -> DVec3 {
        self.view_frame(wo).sample(self, u)
    }

    fn sample_many(&self, wo: DVec3, u: &[[f64; 2]], out: &mut [DVec3]) {
        let frame = self.view_frame(wo);
        for (m, &u) in out.iter_mut().zip(u) {
            *m = frame.sample(self, u);
        }
    }

    fn pdf_many(&self, wo: DVec3, m: &[DVec3], out: &mut [f64]) {
        if wo.z <= 0.0 {
            return out.fill(0.0);
        }
        let g1 = 1.0 / (1.0 + self.lambda(wo));
        for (p, &m) in out.iter_mut().zip(m) {
            *p = if m.z <= 0.0 {
                0.0
            } else {
                self.pdf_with_g1_of(wo.into(), m.into(), g1)
            };
        }
    }

    fn with_roughness(&self, alpha: f64) -> Option<Self> {
        Some(Ggx::isotropic(alpha))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::spherical;

    #[test]
    fn projected_area_integrates_to_one() {
        // ∫ D(m) m.z dω = 1, midpoint rule in (θ, φ).
        for g in [Ggx::isotropic(0.3), Ggx::anisotropic(0.2, 0.5)] {
            let (nt, np) = (2000, 200);
            let mut s = 0.0;
            for i in 0..nt {
                let t = (i as f64 + 0.5) / nt as f64 * PI / 2.0;
                for j in 0..np {
                    let p = (j as f64 + 0.5) / np as f64 * 2.0 * PI;
                    let m = spherical::from_angles(p, t);
                    s += g.d(m) * m.z * t.sin();
                }
            }
            s *= (PI / 2.0 / nt as f64) * (2.0 * PI / np as f64);
            assert!((s - 1.0).abs() < 1e-3, "{s}");
        }
    }

    #[test]
    fn smith_relation_holds_with_the_projected_roughness() {
        use crate::testing as checks;
        for g in [Ggx::isotropic(0.3), Ggx::anisotropic(0.2, 0.6)] {
            let views = [
                DVec3::Z,
                DVec3::new(0.8, 0.0, 0.6),
                DVec3::new(0.0, 0.8, 0.6),
                DVec3::new(0.7, 0.5, 0.3),
            ];
            checks::assert_smith_relation(&g, &views, 2e-3);
        }
    }

    #[test]
    fn visible_normals_follow_the_pdf() {
        use crate::testing as checks;
        let cases = [
            Ggx::isotropic(0.3),
            Ggx::anisotropic(0.2, 0.6),
            Ggx::anisotropic(0.7, 0.15),
        ];
        for (k, g) in cases.iter().enumerate() {
            for (j, wo) in checks::views().into_iter().enumerate() {
                let r = checks::ndf_chi2(g, wo, 200_000, 500 + 10 * k as u64 + j as u64);
                assert!(r.passes(), "{g:?} {wo:?}: {r:?}");
            }
        }
    }
}
