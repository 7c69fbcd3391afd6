//! WalterDielectric: the rough dielectric of Walter, Marschner, Li & Torrance 2007,
//! "Microfacet Models for Refraction through Rough Surfaces" (EGSR), with the anisotropic GGX
//! distribution (Heitz 2014, JCGT 3(2)) and visible-normal sampling (Heitz 2018, "Sampling the
//! GGX Distribution of Visible Normals", JCGT 7(4)): reflection and refraction at an interface
//! between air (index 1, above, z > 0) and a medium of index η (below).
//!
//! For a pair (wi, wo), let ηi, ηo be the indices on the sides of wi and wo. The microfacet
//! normal is the (generalised) half vector m ∝ ηo·wo + ηi·wi, turned to m.z > 0 (eqs. 13, 16),
//! valid when wi·m and wo·m have the signs of wi.z and wo.z. With D the GGX distribution,
//! G = G1(wi) G1(wo) (separable Smith, eq. 23, G1 of a direction below the surface taken for
//! its mirror image above) and F the dielectric Fresnel term at wo·m:
//!
//! reflection (same side):  f = F D G / (4 |wi.z| |wo.z|)                               (eq. 20)
//! refraction (radiance):   f = |wi·m| |wo·m| ηo² (1 − F) D G / (|wi.z| |wo.z| (ηi wi·m + ηo wo·m)²)  (eq. 21)
//!
//! Light travels from −wi to wo (bbm's convention: radiance flows from the light wi to the
//! viewer wo). Refracted radiance is scaled by (ηo/ηi)², so f(i, o)/ηo² = f(o, i)/ηi²
//! (generalised reciprocity); for [`TransportMode::Importance`] the model returns the adjoint
//! f*(i, o) = f(o, i), which is (ηi/ηo)² times the radiance value (Veach 1997, §5.2). Light
//! from inside (wo or wi below) sees the relative index 1/η and total internal reflection.
//!
//! Sampling: a lobe is chosen before the microfacet normal (bbm's `sample` has two uniform
//! numbers; Mitsuba 3 chooses by F(wo·m) with a third): reflection with probability
//! Pr = clamp(F(|wo.z|), 0.1, 0.9), the Fresnel reflectance of the macro-surface, the rest
//! refraction, u₀ rescaled. m is drawn from the visible normals of wo (mirrored above when wo
//! is below), D_wo(m) = G1(wo) |wo·m| D(m) / |wo.z|, then wo is reflected or refracted about m
//! (a refraction that meets total internal reflection fails). The density over the whole
//! sphere is Pr D_wo(m)/(4 |wo·m|) for reflection and (1 − Pr) D_wo(m) ηi² |wi·m|/(ηi wi·m +
//! ηo wo·m)² for refraction (eq. 17), the same for both units.
//!
//! `reflectance(wo)` ≈ F(|wo.z|) + (1 − F(|wo.z|)) s, the smooth interface's reflected and
//! transmitted parts of ∫ f |wi.z| dωi, with s = (ηo/ηi)² for radiance and 1 for importance.
//!
//! Parameters: `roughness` (αx, αy) (0.1, [eps, 1]), `eta` (index of refraction of the medium
//! below, 1.5, [1.01, 5]; any positive η ≠ 1 is accepted, η < 1 describes a less dense medium
//! below). Differences from Mitsuba 3's `roughdielectric` are listed in docs/deviations.md.

use crate::generic::{BsdfOf, ParamsOf};
use crate::math::normalize_safely;
use crate::models::common_params::ROUGHNESS_XY;
use crate::models::fresnel::dielectric::Dielectric;
use crate::models::ndf::ggx::Ggx;
use crate::models::ndf::{Distribution, Ndf};
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[
    ROUGHNESS_XY.describe("GGX (αx, αy)"),
    ParamSpec::scalar(
        "eta",
        1.5,
        1.01,
        5.0,
        ParamFlags::SPECULAR_PARAM.union(ParamFlags::FRESNEL),
    )
    .describe("index of refraction below the surface (above: 1)"),
];

/// The smallest probability of either lobe in sampling (so that both are always sampled).
const MIN_LOBE_PROBABILITY: f64 = 0.1;

/// Closest index to 1 accepted: at η = 1 the refracted lobe is a Dirac delta.
const MIN_INDEX_CONTRAST: f64 = 1e-4;

/// The rough dielectric over the number type `T` (f64 by default).
#[derive(Debug, Clone)]
pub struct WalterDielectric<T = f64> {
    values: Vec<ParamValue>,
    ndf: Ggx<T>,
    fresnel: Dielectric<T>,
}

/// How a pair of directions scatters: its microfacet normal and kind.
#[derive(Debug, Clone, Copy)]
struct Scattering<T: Real> {
    /// The pair is one this surface connects (the other fields are meaningless elsewhere).
    valid: T::Mask,
    /// Microfacet normal, m.z > 0.
    m: V3<T>,
    reflect: T::Mask,
    /// ηi/ηo: the index on wi's side over the index on wo's side (1 for reflection).
    eta_io: T,
    /// |ηo wo + ηi wi|²/ηo² = (wo·m + (ηi/ηo) wi·m)² (refraction only).
    h2: T,
}

/// `v` mirrored into the upper hemisphere (Smith's G1 and the visible normals of a
/// direction below the surface are those of its mirror image).
#[inline]
fn upper<T: Real>(v: V3<T>) -> V3<T> {
    let below = v.z.lt(0.0);
    V3::new(
        T::select(below, -v.x, v.x),
        T::select(below, -v.y, v.y),
        T::select(below, -v.z, v.z),
    )
}

/// Every component finite.
#[inline]
fn finite<T: Real>(v: V3<T>) -> T::Mask {
    v.x.is_finite() & v.y.is_finite() & v.z.is_finite()
}

/// [`normalize_safely`] over `T`: v scaled by its largest component first (so that |v|²
/// cannot overflow or underflow), and whether that was possible.
#[inline]
fn normalize_safely_of<T: Real>(v: V3<T>) -> (V3<T>, T::Mask) {
    let m = v.x.abs().max(v.y.abs().max(v.z.abs()));
    let ok = finite(v) & m.gt(0.0);
    (V3::new(v.x / m, v.y / m, v.z / m).normalize(), ok)
}

impl<T: Real> WalterDielectric<T> {
    /// A dielectric of GGX roughness (αx, αy) and index `eta` below the surface.
    fn with(alpha: [T; 2], eta: T) -> Result<Self, ModelError> {
        let (a, e) = (alpha.map(T::value), eta.value());
        if !(e.is_finite() && e > 0.0) || (e - 1.0).abs() < MIN_INDEX_CONTRAST {
            return Err(ModelError(format!(
                "eta = {e} must be a positive index of refraction other than 1 \
                 (at 1 the refracted lobe is a Dirac delta)"
            )));
        }
        if !a.iter().all(|a| a.is_finite() && *a > 0.0) {
            return Err(ModelError(format!(
                "roughness = {a:?} must be positive and finite"
            )));
        }
        Ok(WalterDielectric {
            values: vec![ParamValue::Vec2(a), ParamValue::Scalar(e)],
            ndf: Ggx::anisotropic(alpha[0], alpha[1]),
            fresnel: Dielectric { eta },
        })
    }

    /// The model of the parameters `p`.
    fn of(p: &dyn ParamsOf<T>) -> Result<Self, ModelError> {
        Self::with(p.vec2_of("roughness"), p.scalar_of("eta"))
    }

    /// ηi/ηo for a refraction towards wi from wo's side.
    #[inline]
    fn eta_across(&self, wo: V3<T>) -> T {
        let eta = self.fresnel.eta;
        T::select(wo.z.gt(0.0), eta, T::from(1.0) / eta)
    }

    /// The scattering of (wi, wo), where the pair is one this surface connects.
    fn scattering(&self, wi: V3<T>, wo: V3<T>) -> Scattering<T> {
        let valid = !(wi.z.eq(0.0) | wo.z.eq(0.0)) & finite(wi) & finite(wo);
        let (i_up, o_up) = (wi.z.gt(0.0), wo.z.gt(0.0));
        let reflect = (i_up & o_up) | !(i_up | o_up);
        let eta_io = T::select(reflect, T::from(1.0), self.eta_across(wo));
        let h = wo + wi * eta_io;
        let (m, normalized) = normalize_safely_of(h);
        let m = upper(m);
        // The normal must see each direction from the side its macro-normal does.
        let faces = !(m.z.le(0.0) | (wo.dot(m) * wo.z).le(0.0) | (wi.dot(m) * wi.z).le(0.0));
        Scattering {
            valid: valid & normalized & faces,
            m,
            reflect,
            eta_io,
            h2: T::select(reflect, T::from(0.0), h.dot(h)),
        }
    }

    /// Smith's separable masking-shadowing of the pair for the normal m.
    #[inline]
    fn masking(&self, wi: V3<T>, wo: V3<T>, m: V3<T>) -> T {
        self.ndf.g1_of(upper(wi), m) * self.ndf.g1_of(upper(wo), m)
    }

    /// f(wi, wo) in the given unit (specular component): importance is the adjoint, the
    /// radiance value with the directions swapped.
    fn value(&self, wi: V3<T>, wo: V3<T>, unit: TransportMode) -> T {
        match unit {
            TransportMode::Radiance => self.radiance(wi, wo),
            TransportMode::Importance => self.radiance(wo, wi),
        }
    }

    /// The radiance BSDF f(wi, wo).
    fn radiance(&self, wi: V3<T>, wo: V3<T>) -> T {
        let zero = T::from(0.0);
        let s = self.scattering(wi, wo);
        if !s.valid.any() {
            return zero;
        }
        let d = self.ndf.d_of(s.m);
        let g = self.masking(wi, wo, s.m);
        let valid = s.valid & !(d.eq(0.0) | g.eq(0.0));
        if !valid.any() {
            return zero;
        }
        let (ci, co) = (wi.z.abs(), wo.z.abs());
        // Each lobe is computed only where a pair needs it.
        let reflected = if s.reflect.any() {
            let f = self.fresnel.scalar(wo.dot(s.m));
            div_by_product(f * d * g / 4.0, ci, co)
        } else {
            zero
        };
        let refracted = if (!s.reflect).any() {
            let (mi, mo) = (wi.dot(s.m).abs(), wo.dot(s.m).abs());
            let t = Dielectric::transmittance(mo, mi, s.eta_io);
            div_by_product(t * d * g * (mi * mo) / s.h2, ci, co)
        } else {
            zero
        };
        let v = saturate(T::select(s.reflect, reflected, refracted));
        T::select(valid, v, zero)
    }

    /// The probability of sampling reflection for `wo`.
    #[inline]
    fn reflect_probability(&self, wo: V3<T>) -> T {
        let f = self.fresnel.scalar(wo.z);
        clamp_of(f, MIN_LOBE_PROBABILITY, 1.0 - MIN_LOBE_PROBABILITY)
    }

    /// The density of [`WalterDielectric::draw`] at wi.
    fn density(&self, wi: V3<T>, wo: V3<T>) -> T {
        let zero = T::from(0.0);
        let s = self.scattering(wi, wo);
        if !s.valid.any() {
            return zero;
        }
        let pm = self.ndf.pdf_of(upper(wo), s.m);
        let valid = s.valid & !pm.eq(0.0);
        if !valid.any() {
            return zero;
        }
        let pr = self.reflect_probability(wo);
        let reflected = pr * pm / (wo.dot(s.m).abs() * 4.0);
        let refracted = (T::from(1.0) - pr) * pm * s.eta_io * s.eta_io * wi.dot(s.m).abs() / s.h2;
        let p = T::select(s.reflect, reflected, refracted);
        let ok = valid & p.is_finite() & p.gt(0.0);
        T::select(ok, saturate(p), zero)
    }
}

impl WalterDielectric {
    /// A dielectric of GGX roughness (αx, αy) and index `eta` below the surface.
    pub fn new(alpha: [f64; 2], eta: f64) -> Result<Self, ModelError> {
        Self::with(alpha, eta)
    }

    fn build(p: &Params, _: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
        Ok(Box::new(Self::of(p)?))
    }

    /// Draw wi for wo: choose the lobe with u₀, a visible normal with the rest.
    fn draw(&self, wo: DVec3, u: [f64; 2]) -> Option<BsdfSample> {
        if !valid_u(u) || wo.z == 0.0 || !wo.is_finite() {
            return None;
        }
        let pr = self.reflect_probability(wo.into());
        let (reflects, u0) = if u[0] < pr {
            (true, u[0] / pr)
        } else {
            (false, ((u[0] - pr) / (1.0 - pr)).min(1.0))
        };
        let up: DVec3 = upper(V3::from(wo)).into();
        let m = self.ndf.sample(up, [u0, u[1]]);
        if m == DVec3::ZERO || !m.is_finite() {
            return None;
        }
        let c = wo.dot(m);
        let wi = if reflects {
            reflect(wo, m)
        } else {
            let r = self.fresnel.refraction(c);
            if r.cos_t == 0.0 {
                return None; // total internal reflection: no refracted direction
            }
            m * (c / r.eta_t + r.cos_t) - wo / r.eta_t
        };
        let wi = normalize_safely(wi)?;
        // The direction must leave on the side of its lobe.
        if (wi.z * wo.z > 0.0) != reflects {
            return None;
        }
        Some(BsdfSample {
            direction: wi,
            pdf: self.density(wi.into(), wo.into()),
            component: Component::SPECULAR,
        })
    }
}

impl<T: Real> BsdfOf<T> for WalterDielectric<T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, unit: TransportMode) -> Rgb<T> {
        if !c.has_specular() {
            return Rgb::zero();
        }
        Rgb::splat(self.value(wi, wo, unit))
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> T {
        if !c.has_specular() {
            return T::from(0.0);
        }
        self.density(wi, wo)
    }
    fn reflectance_of(&self, wo: V3<T>, c: Component, unit: TransportMode) -> Rgb<T> {
        let valid = !wo.z.eq(0.0) & finite(wo);
        if !c.has_specular() || !valid.any() {
            return Rgb::zero();
        }
        let f = self.fresnel.scalar(wo.z);
        let across = self.eta_across(wo);
        let t = match unit {
            TransportMode::Radiance => (T::from(1.0) - f) / (across * across),
            TransportMode::Importance => T::from(1.0) - f,
        };
        Rgb::select(valid, Rgb::splat(f + t), Rgb::zero())
    }
}

impl Bsdf for WalterDielectric {
    fn name(&self) -> &'static str {
        "WalterDielectric"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.values.clone()
    }
    fn interior_ior(&self) -> f64 {
        self.fresnel.eta
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        crate::generic::eval_f64(self, wi, wo, c, unit)
    }
    fn sample(&self, wo: DVec3, u: [f64; 2], c: Component, _: TransportMode) -> Option<BsdfSample> {
        if !c.has_specular() {
            return None;
        }
        self.draw(wo, u)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> f64 {
        crate::generic::pdf_f64(self, wi, wo, c, unit)
    }
    fn reflectance(&self, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        self.reflectance_of(wo.into(), c, unit).into()
    }
}

inventory::submit! {
    ModelRegistration {
        name: "WalterDielectric",
        description: "rough dielectric (GGX): reflection and refraction, visible-normal sampling",
        citation: "Walter, Marschner, Li, Torrance 2007, Microfacet Models for Refraction through Rough Surfaces, EGSR",
        params: PARAMS,
        build: WalterDielectric::build,
        anisotropic: true,
        transmission: true,
        differentiable: Some(|p, _| Ok(Box::new(WalterDielectric::of(p)?))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::fresnel::cook::Cook;
    use crate::testing as checks;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn dielectric(alpha: [f64; 2], eta: f64) -> WalterDielectric {
        WalterDielectric::new(alpha, eta).unwrap()
    }

    /// Walter et al.'s eqs. 13, 16 and 20-23, 33-34 as printed (isotropic GGX, light from i
    /// to the viewer o, radiance), with the indices of each side.
    fn walter_reference(i: DVec3, o: DVec3, alpha: f64, eta: f64) -> f64 {
        let side = |w: DVec3| if w.z > 0.0 { 1.0 } else { eta };
        let (ni, no) = (side(i), side(o));
        let reflect = i.z * o.z > 0.0;
        let h = if reflect {
            (i + o).normalize() * i.z.signum()
        } else {
            -(ni * i + no * o).normalize()
        };
        let h = h * h.z.signum();
        let tan2 = |v: DVec3| (1.0 - v.z * v.z) / (v.z * v.z);
        let d = alpha * alpha / (PI * h.z.powi(4) * (alpha * alpha + tan2(h)).powi(2));
        let g1 = |v: DVec3| {
            if v.dot(h) / v.z <= 0.0 {
                0.0
            } else {
                2.0 / (1.0 + (1.0 + alpha * alpha * tan2(v)).sqrt())
            }
        };
        let g = g1(i) * g1(o);
        // Fresnel for light arriving along −i: the index of the far side over ηi.
        let far = if i.z > 0.0 { eta } else { 1.0 };
        let f = Cook { eta: far / ni }.scalar(i.dot(h).abs());
        if reflect {
            f * d * g / (4.0 * i.z.abs() * o.z.abs())
        } else {
            let (ih, oh) = (i.dot(h), o.dot(h));
            ih.abs() * oh.abs() / (i.z.abs() * o.z.abs()) * no * no * (1.0 - f) * g * d
                / (ni * ih + no * oh).powi(2)
        }
    }

    fn random_pairs(n: usize, seed: u64) -> Vec<(DVec3, DVec3)> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let a = crate::math::warp::uniform_sphere([rng.gen(), rng.gen()]);
                let b = crate::math::warp::uniform_sphere([rng.gen(), rng.gen()]);
                (a, b)
            })
            .collect()
    }

    #[test]
    fn eval_is_walters_formula_on_both_sides() {
        let mut nonzero = [0usize; 4];
        for (alpha, eta) in [(0.3, 1.5), (0.6, 1.33), (0.15, 2.4), (0.4, 0.7)] {
            let b = dielectric([alpha, alpha], eta);
            for (wi, wo) in random_pairs(4000, 3) {
                let e = walter_reference(wi, wo, alpha, eta);
                let v = b.eval(wi, wo, Component::ALL, TransportMode::Radiance)[0];
                assert!(
                    checks::rel_close(v, e, 1e-9) || (v - e).abs() < 1e-14,
                    "α {alpha} η {eta} wi {wi} wo {wo}: {v} vs {e}"
                );
                if v > 0.0 {
                    nonzero[(wi.z > 0.0) as usize * 2 + (wo.z > 0.0) as usize] += 1;
                }
            }
        }
        // every configuration (in/out × in/out) was exercised
        assert!(nonzero.iter().all(|&n| n > 100), "{nonzero:?}");
    }

    #[test]
    fn generalised_reciprocity_and_the_adjoint_hold() {
        for (alpha, eta) in [([0.3, 0.3], 1.5), ([0.2, 0.5], 1.8), ([0.5, 0.5], 0.75)] {
            let b = dielectric(alpha, eta);
            let side = |w: DVec3| if w.z > 0.0 { 1.0 } else { eta };
            let mut across = 0;
            for (wi, wo) in random_pairs(3000, 5) {
                let f = |x, y, u| b_eval(&b, x, y, u);
                let io = f(wi, wo, TransportMode::Radiance);
                let oi = f(wo, wi, TransportMode::Radiance);
                let (ni, no) = (side(wi), side(wo));
                // (near the critical angle the Fresnel term amplifies round-off)
                assert!(
                    checks::rel_close(io / (no * no), oi / (ni * ni), 1e-8),
                    "{wi} {wo}: {io} {oi}"
                );
                // Veach's adjoint: importance is the radiance BSDF with the roles swapped.
                assert_eq!(f(wi, wo, TransportMode::Importance).to_bits(), oi.to_bits());
                if io > 0.0 && ni != no {
                    across += 1;
                    // and refraction is not plainly reciprocal
                    assert!(!checks::rel_close(io, oi, 1e-3));
                }
            }
            assert!(across > 200, "{across}");
        }
    }

    fn b_eval(b: &WalterDielectric, wi: DVec3, wo: DVec3, u: TransportMode) -> f64 {
        b.eval(wi, wo, Component::ALL, u)[0]
    }

    /// Importance-sampled (reflected, transmitted) parts of ∫ f(wi, wo) |wi.z| dωi.
    fn energy(b: &WalterDielectric, wo: DVec3, unit: TransportMode, n: usize) -> (f64, f64) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let (mut r, mut t) = (0.0, 0.0);
        for _ in 0..n {
            let Some(s) = b.sample(wo, [rng.gen(), rng.gen()], Component::ALL, unit) else {
                continue;
            };
            let w = b_eval(b, s.direction, wo, unit) * s.direction.z.abs() / s.pdf;
            if s.direction.z * wo.z > 0.0 {
                r += w;
            } else {
                t += w;
            }
        }
        (r / n as f64, t / n as f64)
    }

    #[test]
    fn a_smooth_interface_reflects_fresnel_and_transmits_the_rest() {
        // Energy leaving for light arriving from wo (importance): R + T = 1 up to the
        // single-scattering loss, which is small for a smooth surface.
        let b = dielectric([0.02, 0.02], 1.5);
        let fresnel = Dielectric { eta: 1.5 };
        for z in [1.0f64, 0.8, 0.5, 0.2, -1.0, -0.95, -0.9] {
            let wo = checks::out_direction(z.abs(), 0.4) * DVec3::new(1.0, 1.0, z.signum());
            let (r, t) = energy(&b, wo, TransportMode::Importance, 100_000);
            let f = fresnel.scalar(wo.z);
            assert!((r - f).abs() < 0.01 + 0.02 * f, "z {z}: R {r} vs F {f}");
            assert!((r + t - 1.0).abs() < 0.015, "z {z}: R {r} + T {t}");
            // Radiance carries the (ηo/ηi)² of the solid-angle compression.
            let (r2, t2) = energy(&b, wo, TransportMode::Radiance, 100_000);
            let s = if wo.z > 0.0 { 1.0 / 2.25 } else { 2.25 };
            assert!((r2 - r).abs() < 1e-12 && (t2 - s * t).abs() < 1e-9 * t.max(1.0));
        }
        // Beyond the critical angle from inside, (nearly) everything is reflected: only the
        // long tail of GGX reaches normals inside the critical cone.
        let wo = DVec3::new(0.8, 0.0, -0.6);
        let (r, t) = energy(&b, wo, TransportMode::Importance, 100_000);
        assert!(t < 0.005 && (r - 1.0).abs() < 0.01, "R {r} T {t}");
    }

    #[test]
    fn rough_interfaces_lose_energy_to_single_scattering_but_never_gain() {
        for alpha in [0.1, 0.4, 1.0] {
            let b = dielectric([alpha, alpha], 1.5);
            let mut losses = vec![];
            for z in [1.0f64, 0.5, 0.1, -0.3, -1.0] {
                let wo = checks::out_direction(z.abs(), 0.4) * DVec3::new(1.0, 1.0, z.signum());
                let (r, t) = energy(&b, wo, TransportMode::Importance, 100_000);
                assert!(r + t < 1.005, "α {alpha} z {z}: {r} + {t}");
                losses.push(1.0 - r - t);
            }
            // GGX at α = 1 loses a sizeable part of the energy (≈ 10-40 %).
            if alpha == 1.0 {
                assert!(losses.iter().any(|&l| l > 0.1), "{losses:?}");
            }
        }
    }

    fn both_sides(views: Vec<DVec3>) -> Vec<DVec3> {
        let below: Vec<DVec3> = views
            .iter()
            .map(|v| *v * DVec3::new(1.0, 1.0, -1.0))
            .collect();
        views.into_iter().chain(below).collect()
    }

    #[test]
    fn samples_follow_the_pdf_over_the_whole_sphere() {
        for (k, (alpha, eta)) in [([0.3, 0.3], 1.5), ([0.15, 0.5], 1.33), ([0.6, 0.6], 2.0)]
            .into_iter()
            .enumerate()
        {
            let b = dielectric(alpha, eta);
            for (j, wo) in both_sides(checks::views()).into_iter().enumerate() {
                let r = checks::bsdf_chi2(&b, wo, 200_000, 100 * k as u64 + j as u64);
                assert!(r.passes(), "α {alpha:?} η {eta} wo {wo}: {r:?}");
            }
        }
    }

    #[test]
    fn chi2_catches_a_wrong_refraction_jacobian() {
        // Planted defect: the refraction density without the ηi² of eq. 17.
        #[derive(Debug)]
        struct NoEta2(WalterDielectric);
        impl Bsdf for NoEta2 {
            fn name(&self) -> &'static str {
                "NoEta2"
            }
            fn param_values(&self) -> Vec<ParamValue> {
                vec![]
            }
            fn eval(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> Spectrum {
                self.0.eval(wi, wo, c, u)
            }
            fn sample(
                &self,
                wo: DVec3,
                u: [f64; 2],
                c: Component,
                t: TransportMode,
            ) -> Option<BsdfSample> {
                self.0.sample(wo, u, c, t)
            }
            fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> f64 {
                let p = self.0.pdf(wi, wo, c, u);
                if wi.z * wo.z < 0.0 {
                    p / self.0.eta_across(wo.into()).powi(2)
                } else {
                    p
                }
            }
            fn reflectance(&self, wo: DVec3, c: Component, u: TransportMode) -> Spectrum {
                self.0.reflectance(wo, c, u)
            }
        }
        let b = NoEta2(dielectric([0.3, 0.3], 1.5));
        let r = checks::bsdf_chi2(&b, DVec3::new(0.3, 0.1, 0.9).normalize(), 200_000, 3);
        assert!(!r.passes(), "{r:?}");
    }

    #[test]
    fn the_pdf_integrates_to_one_less_the_failed_samples() {
        let b = dielectric([0.2, 0.2], 1.5);
        for wo in both_sides(vec![DVec3::Z, checks::out_direction(0.5, 0.3)]) {
            let s = checks::sphere_pdf_integral(&b, wo, Component::ALL, 1440, 720);
            // From outside only reflections below the horizon fail; from inside also the
            // refractions that meet total internal reflection.
            let lo = if wo.z > 0.0 { 0.97 } else { 0.75 };
            assert!(s <= 1.005 && s > lo, "{wo}: ∫pdf = {s}");
        }
    }

    #[test]
    fn sample_pdf_consistent_and_finite() {
        for s in [
            "WalterDielectric()",
            "WalterDielectric(roughness = [0.05, 0.7], eta = 1.9)",
            "WalterDielectric(roughness = 0.5, eta = 0.6)",
        ] {
            let b = checks::model(s);
            checks::assert_sample_pdf_consistent(b.as_ref(), 2000, 1);
            let below: Vec<DVec3> = checks::views()
                .iter()
                .map(|v| *v * DVec3::new(1.0, 1.0, -1.0))
                .collect();
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
            for wo in below {
                for _ in 0..2000 {
                    checks::assert_sample_matches_pdf(
                        b.as_ref(),
                        wo,
                        [rng.gen(), rng.gen()],
                        Component::ALL,
                    );
                }
            }
        }
        checks::assert_model_finite("WalterDielectric", 60);
        checks::check_finite_registered("WalterDielectric");
    }

    #[test]
    fn sampling_refracts_by_snells_law() {
        // A nearly smooth surface refracts wo by Snell's law and reflects it in the mirror.
        let b = dielectric([1e-4, 1e-4], 1.5);
        let wo = DVec3::new(0.6, 0.0, 0.8);
        let refl = b
            .sample(wo, [0.0, 0.3], Component::ALL, TransportMode::Radiance)
            .unwrap();
        assert!((refl.direction - reflect_z(wo)).length() < 1e-3);
        let refr = b
            .sample(wo, [0.99, 0.3], Component::ALL, TransportMode::Radiance)
            .unwrap();
        let d = refr.direction;
        assert!(d.z < 0.0);
        let sin_t = (d.x * d.x + d.y * d.y).sqrt();
        assert!((0.6 - 1.5 * sin_t).abs() < 1e-3, "{d}");
        assert!(d.x < 0.0, "refracted to the far side of the normal: {d}");
    }

    #[test]
    fn degenerate_indices_are_refused() {
        for eta in [1.0, 0.0, -1.5, f64::NAN, f64::INFINITY] {
            assert!(WalterDielectric::new([0.1, 0.1], eta).is_err(), "{eta}");
        }
        assert!(WalterDielectric::new([0.0, 0.1], 1.5).is_err());
        assert!(crate::parse_bsdf("WalterDielectric(eta = 1)").is_err());
    }
}
