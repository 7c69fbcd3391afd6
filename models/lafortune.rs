//! Lafortune: one generalised cosine lobe of Lafortune, Foo, Torrance & Greenberg 1997,
//! "Non-Linear Approximation of Reflectance Functions" (SIGGRAPH), eq. 4.
//!
//! f(i, o) = albedo · max(C·(i∘o), 0)ⁿ = albedo · max(Cx i.x o.x + Cy i.y o.y + Cz i.z o.z, 0)ⁿ
//! for i.z > 0 and o.z > 0 (specular component), ∘ the component-wise product.
//!
//! As C·(i∘o) = |C∘o| (a·i) with the lobe axis a = normalize(C∘o), sampling draws the
//! normalised cosⁿ lobe about a (the Phong lobe of [`crate::models::phong`]); pdf =
//! (n + 1)/(2π) · max(a·i, 0)ⁿ for i.z, o.z ≥ 0. reflectance ≈ albedo · |C∘o|ⁿ · 2π/(n + 2)
//! (exact when the lobe is not clipped by the horizon).
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `Cxy` (Cx, Cy) (−0.57735026919 each,
//! [−FLT_MAX, FLT_MAX]), `Cz` (0.57735026919, [FLT_MIN, FLT_MAX]), `sharpness` n (32,
//! [0, FLT_MAX]). BBM's lower bound of `Cxy` is FLT_MIN, above its own default; bbm allows any
//! real (docs/deviations.md, "Lafortune: bounds of Cxy").
//!
//! Powers are computed in log space and capped at e^700, so huge C or n cannot overflow.
//! The model struct is shared with NganLafortune, which adds Ngan's normalisation.

use crate::generic::{BsdfOf, ParamsOf};
use crate::models::common_params::{SHARPNESS, SPECULAR_ALBEDO};
use crate::models::directsample::{below_horizon, sample_specular};
use crate::models::phong::PhongLobe;
use crate::models::ward::exp_capped;
use crate::prelude::*;

/// Smallest positive normal single-precision float (BBM's `numeric_limits<float>::min()`).
pub const FLT_MIN: f64 = f32::MIN_POSITIVE as f64;

const DEFAULT_C: f64 = 0.57735026919;

const fn c_flags() -> ParamFlags {
    ParamFlags::SPECULAR_PARAM
}

/// Parameter table of Lafortune (anisotropic `Cxy`).
pub const PARAMS: &[ParamSpec] = &[
    SPECULAR_ALBEDO,
    ParamSpec::vec2(
        "Cxy",
        [-DEFAULT_C, -DEFAULT_C],
        -FLT_MAX,
        FLT_MAX,
        c_flags(),
    )
    .typical(-1.0, 1.0)
    .describe("lobe coefficients (Cx, Cy); negative for a forward (mirror) lobe"),
    ParamSpec::scalar("Cz", DEFAULT_C, FLT_MIN, FLT_MAX, c_flags())
        .typical(0.01, 1.0)
        .describe("lobe coefficient Cz"),
    SHARPNESS.describe("lobe exponent n"),
];

/// x^n for x ≥ 0 in log space, capped: exp(min(n ln x, 700)) ([`exp_capped`]) where x > 0 (0⁰ = 1),
/// over the number type (the derivative is 0 where the cap holds).
#[inline(always)]
pub fn pow_capped<T: Real>(x: T, n: T) -> T {
    let zero_base = T::select(n.eq(0.0), T::from(1.0), T::from(0.0));
    let positive = x.gt(0.0);
    // Outside the lobe (x = 0) there is no power to take: skip ln and exp.
    if !positive.any() {
        return zero_base;
    }
    let p = exp_capped(n * x.ln());
    T::select(positive, p, zero_base)
}

/// A Lafortune lobe, optionally with Ngan et al.'s normalisation, over the number type `T`
/// (f64 by default).
#[derive(Debug, Clone)]
pub struct Lafortune<T = f64> {
    pub name: &'static str,
    pub values: Vec<ParamValue>,
    pub albedo: Rgb<T>,
    /// (Cx, Cy, Cz).
    pub c: V3<T>,
    pub lobe: PhongLobe<T>,
    /// Ngan et al.'s normalisation (n + 2)/(2π · max(|Cz|, |Cxy|)ⁿ) (NganLafortune).
    pub ngan: bool,
}

impl<T: Real> Lafortune<T> {
    /// Build from [`PARAMS`] (vec2 `Cxy`) or NganLafortune's table (scalar `Cxy`).
    pub fn from_params(name: &'static str, ngan: bool, p: &dyn ParamsOf<T>) -> Self {
        // A scalar `Cxy` (NganLafortune's table) is Cx = Cy.
        let [cx, cy] = match p.params().get("Cxy") {
            ParamValue::Scalar(_) => [p.scalar_of("Cxy"); 2],
            _ => p.vec2_of("Cxy"),
        };
        Lafortune {
            name,
            values: p.params().values().to_vec(),
            albedo: p.rgb_of("albedo"),
            c: V3::new(cx, cy, p.scalar_of("Cz")),
            lobe: PhongLobe {
                n: p.scalar_of("sharpness"),
            },
            ngan,
        }
    }

    /// max(|Cz|, |Cx|, |Cy|): bounds |C∘o| and C·(i∘o) for unit vectors (glam's
    /// `abs().max_element()`).
    #[inline(always)]
    fn c_max(&self) -> T {
        let c = self.c;
        c.x.abs().max(c.y.abs().max(c.z.abs()))
    }

    /// C∘o.
    #[inline(always)]
    fn c_times(&self, wo: V3<T>) -> V3<T> {
        V3::new(self.c.x * wo.x, self.c.y * wo.y, self.c.z * wo.z)
    }

    /// The unscaled value: max(C·(i∘o), 0)ⁿ, or for Ngan's form
    /// (n + 2)/(2π) · (max(C·(i∘o), 0)/max|C|)ⁿ, whose base is at most 1, so the power
    /// never overflows and never underflows to 0·∞.
    #[inline(always)]
    pub fn eval_unscaled_of(&self, wi: V3<T>, wo: V3<T>) -> T {
        let above = wi.z.gt(0.0) & wo.z.gt(0.0);
        let zero = T::from(0.0);
        if !above.any() {
            return zero;
        }
        let ioo = V3::new(wi.x * wo.x, wi.y * wo.y, wi.z * wo.z);
        let x = self.c.dot(ioo).max(zero);
        let n = self.lobe.n;
        let v = if self.ngan {
            let m = self.c_max();
            let f = (n + 2.0) / (2.0 * PI) * pow_capped((x / m).min(T::from(1.0)), n);
            T::select(m.eq(0.0), zero, f)
        } else {
            pow_capped(x, n)
        };
        T::select(above, v, zero)
    }

    /// The unscaled reflectance |C∘o|ⁿ 2π/(n + 2), or (|C∘o|/max|C|)ⁿ for Ngan's form.
    #[inline(always)]
    pub fn reflectance_unscaled_of(&self, wo: V3<T>) -> T {
        let r = self.c_times(wo).length();
        let n = self.lobe.n;
        if self.ngan {
            let m = self.c_max();
            let f = pow_capped((r / m).min(T::from(1.0)), n);
            T::select(m.eq(0.0), T::from(0.0), f)
        } else {
            pow_capped(r, n) * (T::from(2.0 * PI) / (n + 2.0))
        }
    }
}

impl Lafortune {
    /// The lobe axis normalize(C∘o), or None where C∘o = 0.
    #[inline]
    fn axis(&self, wo: DVec3) -> Option<DVec3> {
        let a = DVec3::from(self.c_times(wo.into()).normalize_or_zero());
        (a != DVec3::ZERO).then_some(a)
    }
}

impl<T: Real> BsdfOf<T> for Lafortune<T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        if !c.has_specular() {
            return Rgb::zero();
        }
        self.albedo * self.eval_unscaled_of(wi, wo)
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> T {
        let below = below_horizon(wi, wo);
        let zero = T::from(0.0);
        if !c.has_specular() || below.all() {
            return zero;
        }
        // The lobe axis normalize(C∘o); no lobe where C∘o = 0.
        let a = self.c_times(wo).normalize_or_zero();
        let no_axis = a.x.eq(0.0) & a.y.eq(0.0) & a.z.eq(0.0);
        T::select(below | no_axis, zero, self.lobe.density_of(a.dot(wi)))
    }
    fn reflectance_of(&self, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        if !c.has_specular() {
            return Rgb::zero();
        }
        self.albedo * self.reflectance_unscaled_of(wo)
    }
}

impl Bsdf for Lafortune {
    fn name(&self) -> &'static str {
        self.name
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.values.clone()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> Spectrum {
        crate::generic::eval_f64(self, wi, wo, c, mode)
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        sample_specular(
            u,
            c,
            |u| Some(self.lobe.sample(self.axis(wo)?, u)),
            |wi| self.pdf(wi, wo, c, unit),
        )
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> f64 {
        crate::generic::pdf_f64(self, wi, wo, c, mode)
    }
    fn reflectance(&self, wo: DVec3, c: Component, mode: TransportMode) -> Spectrum {
        self.reflectance_of(wo.into(), c, mode).into()
    }
}

inventory::submit! {
    ModelRegistration {
        name: "Lafortune",
        description: "one generalised cosine lobe (Lafortune et al.), anisotropic",
        citation: "Lafortune, Foo, Torrance, Greenberg 1997, Non-Linear Approximation of Reflectance Functions, SIGGRAPH",
        params: PARAMS,
        build: |p, _| Ok(Box::new(Lafortune::from_params("Lafortune", false, p))),
        differentiable: Some(|p, _| Ok(Box::new(Lafortune::from_params("Lafortune", false, p)))),
        anisotropic: true,
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::testing::*;

    pub fn lafortune(c: DVec3, n: f64, ngan: bool) -> Lafortune {
        Lafortune {
            name: "Lafortune",
            values: vec![],
            albedo: Spectrum::splat(0.5).into(),
            c: c.into(),
            lobe: PhongLobe { n },
            ngan,
        }
    }

    #[test]
    fn eval_matches_the_formula_and_bbm_reference_values() {
        let (i, o) = spec_directions();
        let m = lafortune(DVec3::new(-0.7, -0.5, 0.6), 10.0, false);
        let x: f64 = -0.7 * i.x * o.x - 0.5 * i.y * o.y + 0.6 * i.z * o.z;
        let f = m.eval(i, o, Component::ALL, TransportMode::Radiance).r();
        assert!(rel_close(f, 0.5 * x.powi(10), 1e-12));
        // Section 7 of the spec (float32 BBM).
        assert!(rel_close(f, 0.00336354, 1e-5), "{f}");
        let r = m
            .reflectance(o, Component::ALL, TransportMode::Radiance)
            .r();
        assert!(rel_close(r, 0.00219502, 1e-5), "{r}");
        assert!(rel_close(
            m.pdf(i, o, Component::ALL, TransportMode::Radiance),
            1.40465,
            1e-5
        ));
        let d = lafortune(DVec3::new(-DEFAULT_C, -DEFAULT_C, DEFAULT_C), 32.0, false);
        let f = d.eval(i, o, Component::ALL, TransportMode::Radiance).r();
        assert!(rel_close(f, 7.97128e-09, 1e-5), "{f}");
    }

    #[test]
    fn bounds_admit_the_default() {
        for s in PARAMS {
            assert!(s.in_bounds(s.default.as_ref().unwrap()), "{}", s.name);
        }
    }

    #[test]
    fn huge_coefficients_stay_finite() {
        let m = lafortune(DVec3::new(-FLT_MAX, -FLT_MAX, FLT_MAX), 1e6, false);
        let (i, o) = spec_directions();
        let f = m.eval(i, o, Component::ALL, TransportMode::Radiance);
        assert!(f.is_finite() && f.r() > 1e300, "{f:?}");
    }

    #[test]
    fn sampling_matches_pdf() {
        for (c, n) in [
            (DVec3::new(-0.7, -0.5, 0.6), 10.0),
            (DVec3::new(-1.0, -1.0, 1.0), 30.0),
            (DVec3::new(0.3, 0.5, 0.8), 5.0),
        ] {
            let m = lafortune(c, n, false);
            check_sampling(&m, true, &[0.95, 0.5, 0.2]);
        }
    }

    #[test]
    fn finite_everywhere() {
        check_finite_registered("Lafortune");
    }
}
