//! LowSmooth: the smooth-surface model of Low, Kronander, Ynnerman & Unger 2012, "BRDF Models
//! for Accurate and Efficient Rendering of Glossy Surfaces" (ACM TOG 31(1)), eqs. 10–22.
//!
//! With the projections i_p = i.xy, o_p = o.xy, D_p² = |i_p + o_p|² and
//! cos θd = √(1 − ¼|i_p − o_p|²):
//! f(i, o) = A · (1 + B D_p²)^(−C) · F_cook(η, cos θd) for i.z, o.z ≥ 0 (specular component;
//! no masking, no cosine division).
//!
//! Sampling draws i_p on the unit disk with density ∝ 1/(1 + B |i_p + o_p|²) (the lobe for
//! C = 1): with r² = sin²θo and L = ln((1 + B(1 − r²) + √(1 + 2B(1 + r²) + B²(1 − r²)²))/2),
//! E = 2 exp(u0 L), r_i² = (E − 2)(E + 2B r²)/(2EB) and
//! φ_i = φ_o + 2 atan(tan(π u1) √((1 + B(r_i + r_o)²)/(1 + B(r_i − r_o)²))).
//! pdf = B/(πL) / (1 + B D_p²) · i.z (solid angle), → i.z/π for B → 0 (computed with
//! ln_1p/expm1 so that small B stays accurate and B = 0 is cosine sampling).
//! reflectance ≈ 2π A K R0 with K = ∫ of the lobe at normal incidence
//! (ln(1 + B)/(2B) for C = 1, else (1 − (1 + B)^(1−C))/(2B(C − 1))) and R0 = ((η − 1)/(η + 1))².
//!
//! Parameters: `A` (RGB, 1, [0, FLT_MAX]), `B` (1, [0, FLT_MAX]), `C` (1, [0, FLT_MAX]),
//! `eta` (index of refraction, 1.3, [1, 5]).

use crate::generic::{BsdfOf, ParamsOf};
use crate::models::common_params::ETA;
use crate::models::directsample::{below_horizon, sample_specular};
use crate::models::fresnel::cook::Cook;
use crate::models::fresnel::ior_to_r0;
use crate::prelude::*;

const PARAMS: &[ParamSpec] = &[
    ParamSpec::rgb("A", 1.0, 0.0, FLT_MAX, ParamFlags::SPECULAR_PARAM)
        .typical(0.0, 2000.0)
        .describe("lobe amplitude"),
    ParamSpec::scalar(
        "B",
        1.0,
        0.0,
        FLT_MAX,
        ParamFlags::SPECULAR_PARAM.union(ParamFlags::ROUGHNESS),
    )
    .typical(0.0, 100000.0)
    .describe("lobe sharpness"),
    ParamSpec::scalar("C", 1.0, 0.0, FLT_MAX, ParamFlags::SPECULAR_PARAM)
        .typical(0.0, 3.0)
        .describe("lobe fall-off exponent"),
    ETA,
];

/// The model over the number type `T` (f64 by default).
#[derive(Debug, Clone)]
pub struct LowSmooth<T = f64> {
    pub values: Vec<ParamValue>,
    pub a: Rgb<T>,
    pub b: T,
    pub c: T,
    pub fresnel: Cook<T>,
}

/// |p|² of the projection p = (x, y) (glam's `DVec2::length_squared`).
#[inline(always)]
fn length_squared_2<T: Real>(x: T, y: T) -> T {
    x * x + y * y
}

/// sin²θ of `v` ([`spherical::sin2_theta`]).
#[inline(always)]
fn sin2_theta<T: Real>(v: V3<T>) -> T {
    (T::from(1.0) - v.z * v.z).max(T::from(0.0))
}

impl<T: Real> LowSmooth<T> {
    fn new(p: &dyn ParamsOf<T>) -> Self {
        LowSmooth {
            values: p.params().values().to_vec(),
            a: p.rgb_of("A"),
            b: p.scalar_of("B"),
            c: p.scalar_of("C"),
            fresnel: Cook {
                eta: p.scalar_of("eta"),
            },
        }
    }

    /// L(r²) = ln((1 + B(1 − r²) + √(1 + 2B(1 + r²) + B²(1 − r²)²))/2), written as
    /// ln_1p((B(1 − r²) + (√(1 + q) − 1))/2) to stay accurate for small B.
    #[inline(always)]
    fn ln_term_of(&self, r2: T) -> T {
        let b = self.b;
        let one_m = T::from(1.0) - r2;
        let q = b * 2.0 * (r2 + 1.0) + (b * one_m).powi(2);
        let sm1 = q / ((q + 1.0).sqrt() + 1.0);
        ((b * one_m + sm1) * 0.5).ln_1p()
    }

    /// B/L, the normalisation of the disk density times π; its limit 1 for B → 0.
    #[inline(always)]
    fn b_over_l_of(&self, r2: T) -> T {
        let l = self.ln_term_of(r2);
        T::select(self.b.gt(0.0) & l.gt(0.0), self.b / l, T::from(1.0))
    }

    /// K = ∫ of the lobe at normal incidence: 1/2 for B = 0, ln(1 + B)/(2B) for C = 1, else
    /// (1 − (1 + B)^(1−C))/(2B(C − 1)).
    #[inline(always)]
    fn lobe_integral_of(&self) -> T {
        let (b, cc) = (self.b, self.c);
        let c_one = b.ln_1p() / (b * 2.0);
        let general = -((T::from(1.0) - cc) * b.ln_1p()).exp_m1() / (b * 2.0 * (cc - 1.0));
        let k = T::select((cc - 1.0).abs().lt(EPS), c_one, general);
        T::select(b.eq(0.0), T::from(0.5), k)
    }
}

impl LowSmooth {
    /// A direction from the density of `pdf` for the uniform numbers `u`.
    #[inline]
    fn sample_wi(&self, wo: DVec3, u: [f64; 2]) -> DVec3 {
        let r2 = spherical::sin2_theta(wo);
        let b = self.b;
        let ri2 = if b > 0.0 {
            let l = self.ln_term_of(r2);
            let e = 2.0 * (u[0] * l).exp();
            // (E − 2)(E + 2B r²)/(2EB) with E − 2 = 2 expm1(u0 L).
            (u[0] * l).exp_m1() * (e + 2.0 * b * r2) / (e * b)
        } else {
            u[0]
        };
        let ri = ri2.clamp(0.0, 1.0).sqrt();
        let ro = r2.sqrt();
        let scale = ((1.0 + b * (ri + ro).powi(2)) / (1.0 + b * (ri - ro).powi(2))).sqrt();
        let phi = 2.0 * ((PI * u[1]).tan() * scale).atan() + spherical::phi(wo);
        let (s, co) = phi.sin_cos();
        DVec3::new(co * ri, s * ri, safe_sqrt(1.0 - ri * ri)).normalize()
    }
}

impl<T: Real> BsdfOf<T> for LowSmooth<T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let below = below_horizon(wi, wo);
        if !c.has_specular() || below.all() {
            return Rgb::zero();
        }
        let dp2 = length_squared_2(wi.x + wo.x, wi.y + wo.y);
        let cos_d = (T::from(1.0) - length_squared_2(wi.x - wo.x, wi.y - wo.y) * 0.25).safe_sqrt();
        let s = (self.b * dp2 + 1.0).powf(-self.c);
        Rgb::select(
            below,
            Rgb::zero(),
            self.a * (s * self.fresnel.scalar(cos_d)),
        )
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> T {
        let below = below_horizon(wi, wo);
        if !c.has_specular() || below.all() {
            return T::from(0.0);
        }
        let r2 = sin2_theta(wo);
        let dp2 = length_squared_2(wi.x + wo.x, wi.y + wo.y);
        let p = self.b_over_l_of(r2) / PI / (self.b * dp2 + 1.0) * wi.z;
        T::select(below, T::from(0.0), p)
    }
    fn reflectance_of(&self, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let above = wo.z.gt(0.0);
        if !c.has_specular() || !above.any() {
            return Rgb::zero();
        }
        let r0 = ior_to_r0(self.fresnel.eta);
        let r = self.a * (self.lobe_integral_of() * (2.0 * PI) * r0);
        Rgb::select(above, r, Rgb::zero())
    }
}

impl Bsdf for LowSmooth {
    fn name(&self) -> &'static str {
        "LowSmooth"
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
            |u| Some(self.sample_wi(wo, u)),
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
        name: "LowSmooth",
        description: "Low et al.'s smooth-surface model (projected-deviation lobe with Cook-Torrance Fresnel)",
        citation: "Low, Kronander, Ynnerman, Unger 2012, BRDF Models for Accurate and Efficient Rendering of Glossy Surfaces, ACM TOG 31(1)",
        params: PARAMS,
        build: |p, _| Ok(Box::new(LowSmooth::new(p))),
        differentiable: Some(|p, _| Ok(Box::new(LowSmooth::new(p)))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::*;

    fn low(b: f64, c: f64, eta: f64) -> LowSmooth {
        LowSmooth {
            values: vec![],
            a: Spectrum::splat(1.0).into(),
            b,
            c,
            fresnel: Cook { eta },
        }
    }

    #[test]
    fn matches_the_formula_and_bbm_reference_values() {
        let (i, o) = spec_directions();
        let m = low(20.0, 1.5, 2.0);
        let dp2 = (i.x + o.x).powi(2) + (i.y + o.y).powi(2);
        let cd = (1.0 - 0.25 * ((i.x - o.x).powi(2) + (i.y - o.y).powi(2))).sqrt();
        let e = (1.0 + 20.0 * dp2).powf(-1.5) * Cook { eta: 2.0 }.scalar(cd);
        let f = m.eval(i, o, Component::ALL, TransportMode::Radiance).r();
        assert!(rel_close(f, e, 1e-12), "{f} vs {e}");
        // Section 7 of the spec (float32 BBM).
        assert!(rel_close(f, 0.0674677, 1e-5), "{f}");
        assert!(rel_close(
            m.pdf(i, o, Component::ALL, TransportMode::Radiance),
            1.51959,
            1e-5
        ));
        let r = m
            .reflectance(o, Component::ALL, TransportMode::Radiance)
            .r();
        assert!(rel_close(r, 0.0272893, 1e-5), "{r}");
        let d = low(1.0, 1.0, 1.3);
        assert!(rel_close(
            d.eval(i, o, Component::ALL, TransportMode::Radiance).r(),
            0.0169617,
            1e-5
        ));
        assert!(rel_close(
            d.pdf(i, o, Component::ALL, TransportMode::Radiance),
            0.460413,
            1e-5
        ));
        let r = d
            .reflectance(o, Component::ALL, TransportMode::Radiance)
            .r();
        assert!(rel_close(r, 0.0370478, 1e-5), "{r}");
    }

    #[test]
    fn small_b_tends_to_cosine_sampling() {
        let (i, o) = spec_directions();
        for b in [0.0, 1e-300, 1e-12] {
            let p = low(b, 1.0, 1.3).pdf(i, o, Component::ALL, TransportMode::Radiance);
            assert!(rel_close(p, i.z / PI, 1e-9), "B = {b}: {p}");
        }
        // Reflectance limit K → 1/2.
        let r = low(0.0, 2.0, 1.5)
            .reflectance(o, Component::ALL, TransportMode::Radiance)
            .r();
        assert!(rel_close(r, PI * ior_to_r0(1.5), 1e-12));
    }

    #[test]
    fn sampling_matches_pdf() {
        for b in [0.0, 1.0, 20.0, 500.0] {
            let m = low(b, 1.0, 1.5);
            check_sampling(&m, true, &[1.0, 0.6, 0.1]);
        }
    }

    #[test]
    fn finite_everywhere() {
        check_finite_registered("LowSmooth");
    }
}
