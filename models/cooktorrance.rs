//! CookTorrance: Cook & Torrance 1982, "A Reflectance Model for Computer Graphics", ACM TOG
//! 1(1), in BBM's form (reflection only, no diffuse term).
//!
//! f = albedo · D_u(h) G_vgroove(i, o, h) F_cook(η, ½(i·h + o·h)) / (π i.z o.z), with the
//! unnormalised Beckmann D_u = exp(−tan²θ_h/m²)/(m² cos⁴θ_h) and the V-groove masking of
//! Torrance & Sparrow 1967 (the original 1982 form, 4× the energy of Walter's).
//! Sampling: exact Beckmann visible normals; pdf = D_B G1(o) / (4 o.z) with the normalised
//! Beckmann D_B and the exact Smith G1, the true density of the samples (BBM feeds D_u into
//! the pdf, which makes it π× too large, and its sampler uses exp(−cos²θ) for exp(−cot²θ):
//! see docs/deviations.md). reflectance ≈ albedo · 4 F_cook(η, o.z)/π.
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `roughness` m (0.1, [eps, 1]), `eta` (index of
//! refraction, 1.3, [1, 5]).

use crate::generic::{BsdfOf, ParamsOf};
use crate::models::common_params::{ETA, ROUGHNESS, SPECULAR_ALBEDO};
use crate::models::fresnel::cook::Cook;
use crate::models::masking::vgroove::VGroove;
use crate::models::microfacet::{Microfacet, COOK};
use crate::models::ndf::beckmann::Beckmann;
use crate::prelude::*;

/// The parameter table shared by CookTorrance and LowCookTorrance.
pub const PARAMS: &[ParamSpec] = &[
    SPECULAR_ALBEDO,
    ROUGHNESS.describe("Beckmann roughness m (RMS slope)"),
    ETA,
];

/// The general microfacet form of the model over the number type `T`.
pub type CookTorranceBase<T = f64> = Microfacet<Beckmann<T>, VGroove, Cook<T>, T>;

/// The Cook-Torrance model under a given registered name, over the number type `T`.
pub fn cook_torrance<T: Real>(name: &'static str, p: &dyn ParamsOf<T>) -> CookTorranceBase<T> {
    Microfacet {
        name,
        values: p.params().values().to_vec(),
        albedo: p.rgb_of("albedo"),
        ndf: Beckmann::unnormalized(p.scalar_of("roughness")),
        masking: VGroove,
        fresnel: Cook {
            eta: p.scalar_of("eta"),
        },
        normalization: COOK,
    }
}

/// Below this cosine of either direction eval takes the general path (the fast formula's
/// products of cosines stay far from underflow above it).
const FAST_MIN_COS: f64 = 1e-6;

/// Above this Beckmann exponent tan²θ_h/m² eval takes the general path (e^−600 ≈ 3e-261
/// keeps the fast formula's product normal; the value is negligible anyway).
const FAST_MAX_EXPONENT: f64 = 600.0;

/// The Cook-Torrance model with a fast eval, over the number type `T` (f64 by default): the
/// general [`Microfacet`] path normalises the half vector and divides about ten times per
/// query; the same value written with the unnormalised s = i + o (D, G and F are ratios in
/// s) needs three divisions, with the constants of the roughness, η and albedo computed once
/// here. Sampling, pdf and reflectance are the base's. Near the horizon and in the far tail
/// of D (and for anything non-finite) eval falls back to the general path. Both paths are
/// written over `T`, so the derivatives are those of the value eval returns.
#[derive(Debug, Clone)]
pub struct CookTorrance<T = f64> {
    pub base: CookTorranceBase<T>,
    /// 1/m².
    inv_m2: T,
    /// ½/(π m²): Fresnel's ½ and D's 1/m² over Cook's π.
    scale: T,
    /// η² − 1.
    eta2_minus_1: T,
}

impl<T: Real> CookTorrance<T> {
    pub fn new(base: CookTorranceBase<T>) -> Self {
        let m2 = base.ndf.alpha_x * base.ndf.alpha_y;
        let eta = base.fresnel.eta;
        CookTorrance {
            inv_m2: T::from(1.0) / m2,
            scale: T::from(0.5) / (m2 * PI),
            eta2_minus_1: eta * eta - 1.0,
            base,
        }
    }

    /// D_u G F / (π i.z o.z) by the fast formula, and where it answers (elsewhere the
    /// general path must). With s = i + o, q = s·s, a = i·s, b = o·s:
    /// tan²θ_h = (s.x² + s.y²)/s.z², 1/cos⁴θ_h = q²/s.z⁴, G = min(1, 2 s.z min(i.z b, o.z a)/(a b)),
    /// F at c = ½(a + b)/√q as one fraction; every factor is symmetric in (i, o), so the
    /// value is reciprocal under round-off like the general path's.
    #[inline(always)]
    fn fast_value_of(&self, wi: V3<T>, wo: V3<T>) -> (T::Mask, T) {
        let zero = T::from(0.0);
        let near = wi.z.ge(FAST_MIN_COS) & wo.z.ge(FAST_MIN_COS);
        if !near.any() {
            return (near, zero);
        }
        let s = wi + wo;
        let (a, b) = (wi.dot(s), wo.dot(s));
        let sz2 = s.z * s.z;
        let e = (s.x * s.x + s.y * s.y) * self.inv_m2 / sz2;
        let ok = near & a.gt(0.0) & b.gt(0.0) & e.le(FAST_MAX_EXPONENT);
        if !ok.any() {
            return (ok, zero);
        }
        let q = s.dot(s);
        // Fresnel: ½ ((g − c)/(g + c))² (1 + (u/v)²), u = c(g + c) − 1, v = c(g − c) + 1.
        let c = (a + b) * 0.5 / q.sqrt();
        let g = (self.eta2_minus_1 + c * c).safe_sqrt();
        let (gm, gp) = (g - c, g + c);
        let (u, v) = (c * gp - 1.0, c * gm + 1.0);
        let shadow = s.z * 2.0 * (wi.z * b).min(wo.z * a);
        let unshadowed = shadow.lt(a * b);
        let one = T::from(1.0);
        let (g_num, g_den) = (
            T::select(unshadowed, shadow, one),
            T::select(unshadowed, a * b, one),
        );
        let num = (-e).exp() * (gm * gm) * (u * u + v * v) * g_num * (q * q);
        let den = (gp * gp) * (v * v) * g_den * (sz2 * sz2) * (wi.z * wo.z);
        let f = self.scale * num / den;
        (ok & f.is_finite() & f.ge(0.0), f)
    }
}

#[cfg(test)]
impl CookTorrance {
    /// [`CookTorrance::fast_value_of`] on f64, `None` where the general path answers.
    fn fast_value(&self, wi: DVec3, wo: DVec3) -> Option<f64> {
        let (ok, f) = self.fast_value_of(wi.into(), wo.into());
        ok.then_some(f)
    }
}

impl<T: Real> BsdfOf<T> for CookTorrance<T> {
    #[inline(always)]
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, mode: TransportMode) -> Rgb<T> {
        if !c.has_specular() {
            return Rgb::zero();
        }
        let (fast, f) = self.fast_value_of(wi, wo);
        let quick = (self.base.albedo * f).map(saturate);
        if fast.all() {
            return quick;
        }
        Rgb::select(fast, quick, self.base.eval_of(wi, wo, c, mode))
    }
    #[inline(always)]
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, mode: TransportMode) -> T {
        self.base.pdf_of(wi, wo, c, mode)
    }
    #[inline(always)]
    fn reflectance_of(&self, wo: V3<T>, c: Component, mode: TransportMode) -> Rgb<T> {
        self.base.reflectance_of(wo, c, mode)
    }
    fn microfacet_lobe_of(&self) -> Option<&dyn MicrofacetLobeOf<T>> {
        self.base.microfacet_lobe_of()
    }
}

impl Bsdf for CookTorrance {
    fn name(&self) -> &'static str {
        self.base.name
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.base.param_values()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> Spectrum {
        crate::generic::eval_f64(self, wi, wo, c, u)
    }
    fn eval_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [Spectrum],
    ) {
        debug_assert!(wi.len() == wo.len() && wo.len() == out.len());
        for ((r, &i), &o) in out.iter_mut().zip(wi).zip(wo) {
            *r = crate::generic::eval_f64(self, i, o, c, u);
        }
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        self.base.sample(wo, u, c, unit)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> f64 {
        crate::generic::pdf_f64(self, wi, wo, c, u)
    }
    fn sample_batch(
        &self,
        wo: &[DVec3],
        u: &[[f64; 2]],
        c: Component,
        unit: TransportMode,
        out: &mut [Option<BsdfSample>],
    ) {
        self.base.sample_batch(wo, u, c, unit, out)
    }
    fn pdf_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [f64],
    ) {
        self.base.pdf_batch(wi, wo, c, u, out)
    }
    fn reflectance(&self, wo: DVec3, c: Component, u: TransportMode) -> Spectrum {
        self.base.reflectance(wo, c, u)
    }
    fn microfacet_lobe(&self) -> Option<&dyn MicrofacetLobeOf<f64>> {
        self.base.microfacet_lobe()
    }
}

/// The model under the registered name `name`, over the number type `T`.
pub fn model<T: Real>(name: &'static str, p: &dyn ParamsOf<T>) -> CookTorrance<T> {
    CookTorrance::new(cook_torrance(name, p))
}

inventory::submit! {
    ModelRegistration {
        name: "CookTorrance",
        description: "Cook-Torrance microfacet reflection (unnormalised Beckmann, V-groove masking)",
        citation: "Cook, Torrance 1982, A Reflectance Model for Computer Graphics, ACM TOG 1(1)",
        params: PARAMS,
        build: |p, _| Ok(Box::new(model("CookTorrance", p))),
        differentiable: Some(|p, _| Ok(Box::new(model("CookTorrance", p)))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::CookTorrance;
    use crate::prelude::*;
    use rand::{Rng, SeedableRng};

    /// The fast eval equals the general Microfacet path to 1e-14 relative (times the Beckmann
    /// exponent, by which exp amplifies a rounding of it), over random directions down to
    /// grazing, for several roughnesses, indices and albedos; and it is reciprocal bit for bit.
    #[test]
    fn fast_eval_equals_the_general_path() {
        use crate::models::fresnel::cook::Cook;
        use crate::models::masking::vgroove::VGroove;
        use crate::models::microfacet::{Microfacet, COOK};
        use crate::models::ndf::beckmann::Beckmann;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let mut fast_used = 0;
        for (m, eta, albedo) in [
            (0.1, 1.3, Spectrum::splat(0.5)),
            (0.2, 1.3, Spectrum::splat(0.5)),
            (0.01, 4.5, Spectrum::new(0.9, 0.3, 0.1)),
            // (At η = 1 F is cancellation noise, ~1e-32, in both paths.)
            (1.0, 1.05, Spectrum::splat(1.0)),
            (0.45, 1.8, Spectrum::new(0.2, 0.7, 0.4)),
        ] {
            let ct = CookTorrance::new(Microfacet {
                name: "CookTorrance",
                values: vec![],
                albedo: albedo.into(),
                ndf: Beckmann::unnormalized(m),
                masking: VGroove,
                fresnel: Cook { eta },
                normalization: COOK,
            });
            for k in 0..20_000 {
                let mut dir = || {
                    let z: f64 = if k % 4 == 0 {
                        rng.gen::<f64>().powi(8)
                    } else {
                        rng.gen()
                    };
                    let phi = rng.gen::<f64>() * 2.0 * PI;
                    spherical::from_angles(phi, z.acos())
                };
                let (wi, wo) = (dir(), dir());
                let want = ct
                    .base
                    .eval(wi, wo, Component::ALL, TransportMode::Radiance);
                let got = ct.eval(wi, wo, Component::ALL, TransportMode::Radiance);
                assert_eq!(
                    got,
                    ct.eval(wo, wi, Component::ALL, TransportMode::Radiance)
                );
                assert_eq!(
                    got,
                    ct.eval(wi, wo, Component::SPECULAR, TransportMode::Radiance)
                );
                assert!(ct
                    .eval(wi, wo, Component::DIFFUSE, TransportMode::Radiance)
                    .is_zero());
                fast_used += usize::from(ct.fast_value(wi, wo).is_some());
                let h = halfway(wi, wo);
                let e = (h.x * h.x + h.y * h.y) / (h.z * h.z) / (m * m);
                for c in 0..3 {
                    let tol = 1e-14 * (1.0 + e) * want[c].abs() + 1e-300;
                    assert!(
                        (got[c] - want[c]).abs() <= tol,
                        "m {m} eta {eta} {wi} {wo}: {} vs {}",
                        got[c],
                        want[c]
                    );
                }
            }
        }
        assert!(fast_used > 50_000, "the fast path answered {fast_used}");
    }

    #[test]
    fn matches_bbm_reference_values() {
        // BBM 0.5.1 (float32), spec section 7: eval and reflectance at its test directions.
        let i = DVec3::new(0.3, -0.05, 0.9).normalize();
        let o = DVec3::new(-0.4, 0.1, 0.8).normalize();
        for (s, e, r) in [
            ("CookTorrance()", 0.183019, 0.0112243),
            ("LowCookTorrance()", 0.183019, 0.0112243),
            (
                "CookTorrance(roughness = 0.3, eta = 2)",
                0.222236,
                0.0715133,
            ),
            ("CookTorranceWalter()", 0.0457547, 0.00881552),
            ("CookTorranceHeitz()", 0.0457547, 0.00881552),
            (
                "CookTorranceHeitz(roughness = [0.1, 0.3])",
                0.0166904,
                0.00881552,
            ),
            ("NganCookTorrance()", 0.336671, 0.0636717),
            (
                "NganCookTorrance(roughness = 0.3, eta = 0.05)",
                0.0316668,
                0.0318412,
            ),
        ] {
            let b = crate::parse_bsdf(s).unwrap();
            let ev = b.eval(i, o, Component::ALL, TransportMode::Radiance)[0];
            assert!((ev - e).abs() <= 1e-4 * e, "{s}: eval {ev} vs {e}");
            let rf = b.reflectance(o, Component::ALL, TransportMode::Radiance)[0];
            assert!((rf - r).abs() <= 1e-4 * r, "{s}: reflectance {rf} vs {r}");
            assert!(b
                .eval(i, o, Component::DIFFUSE, TransportMode::Radiance)
                .is_zero());
        }
    }
}
