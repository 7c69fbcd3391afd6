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

use crate::models::common_params::{SHARPNESS, SPECULAR_ALBEDO};
use crate::models::directsample::{outside_specular, sample_specular};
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

/// x^n for x ≥ 0 in log space, capped (0⁰ = 1).
#[inline]
pub fn pow_capped(x: f64, n: f64) -> f64 {
    if x > 0.0 {
        exp_capped(n * x.ln())
    } else if n == 0.0 {
        1.0
    } else {
        0.0
    }
}

/// A Lafortune lobe, optionally with Ngan et al.'s normalisation.
#[derive(Debug, Clone)]
pub struct Lafortune {
    pub name: &'static str,
    pub values: Vec<ParamValue>,
    pub albedo: Spectrum,
    /// (Cx, Cy, Cz).
    pub c: DVec3,
    pub lobe: PhongLobe,
    /// Ngan et al.'s normalisation (n + 2)/(2π · max(|Cz|, |Cxy|)ⁿ) (NganLafortune).
    pub ngan: bool,
}

impl Lafortune {
    /// Build from [`PARAMS`] (vec2 `Cxy`) or NganLafortune's table (scalar `Cxy`).
    pub fn from_params(name: &'static str, ngan: bool, p: &Params) -> Lafortune {
        let [cx, cy] = p.vec2_or_scalar("Cxy");
        Lafortune {
            name,
            values: p.values().to_vec(),
            albedo: p.rgb("albedo"),
            c: DVec3::new(cx, cy, p.scalar("Cz")),
            lobe: PhongLobe {
                n: p.scalar("sharpness"),
            },
            ngan,
        }
    }

    fn build(p: &Params, _: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
        Ok(Box::new(Lafortune::from_params("Lafortune", false, p)))
    }

    /// max(|Cz|, |Cx|, |Cy|): bounds |C∘o| and C·(i∘o) for unit vectors.
    #[inline]
    fn c_max(&self) -> f64 {
        self.c.abs().max_element()
    }

    /// The lobe axis normalize(C∘o), or None where C∘o = 0.
    #[inline]
    fn axis(&self, wo: DVec3) -> Option<DVec3> {
        let a = (self.c * wo).normalize_or_zero();
        (a != DVec3::ZERO).then_some(a)
    }

    /// The unscaled value: max(C·(i∘o), 0)ⁿ, or for Ngan's form
    /// (n + 2)/(2π) · (max(C·(i∘o), 0)/max|C|)ⁿ, whose base is at most 1, so the power
    /// never overflows and never underflows to 0·∞.
    #[inline]
    pub fn eval_unscaled(&self, wi: DVec3, wo: DVec3) -> f64 {
        if wi.z <= 0.0 || wo.z <= 0.0 {
            return 0.0;
        }
        let x = self.c.dot(wi * wo).max(0.0);
        let n = self.lobe.n;
        if self.ngan {
            let m = self.c_max();
            if m == 0.0 {
                return 0.0;
            }
            (n + 2.0) / (2.0 * PI) * pow_capped((x / m).min(1.0), n)
        } else {
            pow_capped(x, n)
        }
    }

    /// The unscaled reflectance |C∘o|ⁿ 2π/(n + 2), or (|C∘o|/max|C|)ⁿ for Ngan's form.
    #[inline]
    pub fn reflectance_unscaled(&self, wo: DVec3) -> f64 {
        let r = (self.c * wo).length();
        let n = self.lobe.n;
        if self.ngan {
            let m = self.c_max();
            if m == 0.0 {
                return 0.0;
            }
            pow_capped((r / m).min(1.0), n)
        } else {
            pow_capped(r, n) * (2.0 * PI / (n + 2.0))
        }
    }
}

impl Bsdf for Lafortune {
    fn name(&self) -> &'static str {
        self.name
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.values.clone()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if !c.has_specular() {
            return Spectrum::ZERO;
        }
        self.albedo * self.eval_unscaled(wi, wo)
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
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, _: TransportMode) -> f64 {
        if outside_specular(wi, wo, c) {
            return 0.0;
        }
        match self.axis(wo) {
            Some(a) => self.lobe.density(a.dot(wi)),
            None => 0.0,
        }
    }
    fn reflectance(&self, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if !c.has_specular() {
            return Spectrum::ZERO;
        }
        self.albedo * self.reflectance_unscaled(wo)
    }
}

inventory::submit! {
    ModelRegistration {
        name: "Lafortune",
        description: "one generalised cosine lobe (Lafortune et al.), anisotropic",
        citation: "Lafortune, Foo, Torrance, Greenberg 1997, Non-Linear Approximation of Reflectance Functions, SIGGRAPH",
        params: PARAMS,
        build: Lafortune::build,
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
            albedo: Spectrum::splat(0.5),
            c,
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
