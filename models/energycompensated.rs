//! EnergyCompensated: the multiple-scattering lobe of Kulla & Conty 2017, "Revisiting
//! Physically Based Shading at Imageworks" (SIGGRAPH course "Physically Based Shading in
//! Theory and Practice"), added to a single-scattering microfacet reflection model, which
//! loses the energy of light that leaves after more than one bounce on the microsurface.
//!
//! With E(μ) the directional albedo of the inner lobe with Fresnel 1 (its NDF and masking at
//! its roughness α), E_avg = 2 ∫ E(μ) μ dμ, and F_avg = 2 ∫ F(μ) μ dμ the cosine-weighted
//! average of the inner model's microfacet reflectance F (its albedo times its Fresnel term):
//!
//! f = f_inner + F_ms (1 − E(μi)) (1 − E(μo)) / (π (1 − E_avg)),
//! F_ms = F_avg² E_avg / (1 − F_avg (1 − E_avg))  (per RGB channel).
//!
//! The added lobe integrates to 1 − E(μo) times F_ms: with `furnace = true` (Fresnel 1 and
//! albedo 1 in both lobes, so F_ms = 1) the directional albedo is exactly 1 for every view, up
//! to the tables' accuracy (models/albedotable.rs); with Fresnel it is E_F(μo) + F_ms (1 −
//! E(μo)), E_F the inner model's own albedo (the series of bounces with average Fresnel F_avg).
//!
//! How the wrapper finds its inner model's lobe: through the trait methods
//! [`Bsdf::microfacet_lobe`] (f64) and [`BsdfOf::microfacet_lobe_of`] (any number type), which
//! the generic microfacet base (models/microfacet.rs) gives when its normalisation is Walter's
//! and its NDF is of a one-parameter family
//! ([`crate::models::ndf::Distribution::roughness_of`]: GGX, normalised Beckmann): GGX, GGXHeitz,
//! CookTorranceWalter, CookTorranceHeitz. The E table is the family's (one per NDF and
//! masking type). An anisotropic inner model (αx ≠ αy) is looked up at α = √(αx αy), an
//! approximation (Kulla & Conty's tables are isotropic), as is any α > 1 (the last row).
//!
//! Sampling: the added lobe is cosine-weighted, chosen with probability (1 − E(μo)) F̄_ms /
//! ((1 − E(μo)) F̄_ms + E(μo) F̄(μo)) (bars: channel means), else the inner model's sampler;
//! pdf is the mixture. `reflectance(wo)` = E(μo) F(μo) + (1 − E(μo)) F_ms.
//!
//! Derivatives: the added lobe is written once over the number type ([`Compensation`]), so the
//! inner model's parameters reach it through α (the tables' interpolant is bilinear in (√α, v),
//! piecewise smooth: its derivative jumps on the grid lines), F_avg and the inner lobe.
//!
//! Arguments: one microfacet model, then `furnace` (false).

use crate::generic::{BsdfOf, ParamsOf};
use crate::models::albedotable::gauss_legendre;
use crate::prelude::*;
use std::fmt;

const PARAMS: &[ParamSpec] = &[ParamSpec::boolean("furnace", false, ParamFlags::NONE)
    .describe("white furnace: Fresnel 1 and albedo 1 in both lobes")];

/// The added lobe over the number type `T`, with its constants computed once from the inner
/// lobe; the f64 model and its dual-number twin share it.
#[derive(Debug)]
struct Compensation<T: Real> {
    furnace: bool,
    table: &'static dyn DirectionalAlbedoOf<T>,
    /// The roughness the table is read at.
    alpha: T,
    /// 1 − E_avg: the average energy the inner lobe loses.
    loss_avg: T,
    /// F_ms, the colour of the added lobe (1 in the furnace).
    tint: Rgb<T>,
}

impl<T: Real> Compensation<T> {
    /// The constants of the lobe `lobe` of the model `inner` (its name, for the error).
    fn new(
        lobe: Option<&dyn MicrofacetLobeOf<T>>,
        furnace: bool,
        inner: &str,
    ) -> Result<Self, ModelError> {
        let refuse = || {
            ModelError(format!(
                "EnergyCompensated needs a single-scattering microfacet model with a GGX or \
                 Beckmann distribution and Walter's normalisation (GGX, GGXHeitz, \
                 CookTorranceWalter, CookTorranceHeitz), not {inner}"
            ))
        };
        let lobe = lobe.ok_or_else(refuse)?;
        let (table, [ax, ay]) = lobe.albedo_table_of().ok_or_else(refuse)?;
        let (x, y) = (ax.value(), ay.value());
        if !(x.is_finite() && y.is_finite() && x >= 0.0 && y >= 0.0) {
            return Err(ModelError(format!(
                "roughness [{x}, {y}] is not a roughness"
            )));
        }
        let alpha = (ax * ay).sqrt();
        let e_avg = table.e_avg_of(alpha);
        let tint = if furnace {
            Rgb::splat(T::from(1.0))
        } else {
            let f_avg = cosine_average(|mu| lobe.facet_reflectance_of(mu));
            f_avg.map(|f| f * f * e_avg / (T::from(1.0) - f * (T::from(1.0) - e_avg)))
        };
        Ok(Compensation {
            furnace,
            table,
            alpha,
            loss_avg: T::from(1.0) - e_avg,
            tint: tint.map(|t| T::select(t.is_finite(), t, T::from(0.0))),
        })
    }

    /// E(μ) of the inner lobe.
    #[inline]
    fn e(&self, mu: T) -> T {
        self.table.e_of(self.alpha, mu)
    }

    /// The added lobe (without its tint): (1 − E(μi))(1 − E(μo))/(π(1 − E_avg)).
    fn multiple(&self, wi: V3<T>, wo: V3<T>) -> T {
        let on = wi.z.gt(0.0) & wo.z.gt(0.0) & self.loss_avg.gt(1e-12);
        if !on.any() {
            return T::from(0.0);
        }
        let one = T::from(1.0);
        let m = (one - self.e(wi.z)) * (one - self.e(wo.z)) / (self.loss_avg * PI);
        T::select(on, m, T::from(0.0))
    }

    /// The microfacet reflectance at the cosine μ (1 in the furnace).
    fn facet(&self, lobe: Option<&dyn MicrofacetLobeOf<T>>, mu: T) -> Rgb<T> {
        match lobe {
            Some(l) if !self.furnace => l.facet_reflectance_of(mu),
            _ => Rgb::splat(T::from(1.0)),
        }
    }

    /// eval, given the inner model's value (used unless in the furnace).
    fn eval(
        &self,
        lobe: Option<&dyn MicrofacetLobeOf<T>>,
        inner: impl FnOnce() -> Rgb<T>,
        (wi, wo): (V3<T>, V3<T>),
        c: Component,
    ) -> Rgb<T> {
        let single = match lobe {
            _ if !self.furnace => inner(),
            Some(l) if c.has_specular() => Rgb::splat(l.white_of(wi, wo)),
            _ => Rgb::zero(),
        };
        if !c.has_specular() {
            return single;
        }
        (single + self.tint * self.multiple(wi, wo)).map(saturate)
    }

    /// The probability of sampling the added lobe for `wo`.
    fn multiple_probability(&self, lobe: Option<&dyn MicrofacetLobeOf<T>>, wo: V3<T>) -> T {
        let zero = T::from(0.0);
        let e = self.e(wo.z);
        let m = (T::from(1.0) - e) * self.tint.mean().max(zero);
        let s = e * self.facet(lobe, wo.z).mean().max(zero);
        let total = m + s;
        let ok = total.gt(0.0) & m.is_finite() & s.is_finite();
        T::select(ok, m / T::select(ok, total, T::from(1.0)), zero)
    }

    /// The mixture of the inner sampler (density `inner`) and the cosine lobe, the latter
    /// with probability `p`.
    fn mixture_pdf(&self, inner: impl FnOnce() -> T, wi: V3<T>, p: T) -> T {
        let both = p.lt(1.0);
        let inner = if both.any() { inner() } else { T::from(0.0) };
        let inner = T::select(both, inner, T::from(0.0));
        let cosine = T::select(wi.z.ge(0.0), wi.z / PI, T::from(0.0));
        saturate((T::from(1.0) - p) * inner + p * cosine)
    }

    /// pdf, given the inner model's density.
    fn pdf(
        &self,
        lobe: Option<&dyn MicrofacetLobeOf<T>>,
        inner: impl FnOnce() -> T,
        (wi, wo): (V3<T>, V3<T>),
        c: Component,
    ) -> T {
        let up = wo.z.gt(0.0);
        if !c.has_specular() || !up.any() {
            return T::from(0.0);
        }
        let p = self.multiple_probability(lobe, wo);
        T::select(up, self.mixture_pdf(inner, wi, p), T::from(0.0))
    }

    /// E(μo) F(μo) + (1 − E(μo)) F_ms.
    fn reflectance(
        &self,
        lobe: Option<&dyn MicrofacetLobeOf<T>>,
        wo: V3<T>,
        c: Component,
    ) -> Rgb<T> {
        let up = wo.z.gt(0.0);
        if !c.has_specular() || !up.any() {
            return Rgb::zero();
        }
        let e = self.e(wo.z);
        let r = self.facet(lobe, wo.z) * e + self.tint * (T::from(1.0) - e);
        Rgb::select(up, r, Rgb::zero())
    }
}

/// 2 ∫₀¹ f(μ) μ dμ by 64-point Gauss-Legendre.
fn cosine_average<T: Real>(f: impl Fn(T) -> Rgb<T>) -> Rgb<T> {
    gauss_legendre(64)
        .into_iter()
        .fold(Rgb::zero(), |s, (mu, w)| {
            s + f(T::from(mu)) * T::from(2.0 * w * mu)
        })
}

#[derive(Debug)]
pub struct EnergyCompensated {
    inner: Box<dyn Bsdf>,
    lobe: Compensation<f64>,
}

impl EnergyCompensated {
    /// Wrap `inner`, a single-scattering microfacet model (see the module documentation).
    pub fn new(inner: Box<dyn Bsdf>, furnace: bool) -> Result<Self, ModelError> {
        let lobe = Compensation::new(inner.microfacet_lobe(), furnace, inner.name())?;
        Ok(EnergyCompensated { inner, lobe })
    }

    fn build(p: &Params, children: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
        let inner = only_child(children)?;
        Ok(Box::new(Self::new(inner, p.boolean("furnace"))?))
    }

    fn inner_lobe(&self) -> Option<&dyn MicrofacetLobeOf<f64>> {
        self.inner.microfacet_lobe()
    }
}

/// The one model of `children`.
fn only_child<B>(children: Vec<B>) -> Result<B, ModelError> {
    let mut children = children.into_iter();
    match (children.next(), children.next()) {
        (Some(inner), None) => Ok(inner),
        _ => Err(ModelError(
            "EnergyCompensated takes exactly one model, e.g. EnergyCompensated(GGX())".into(),
        )),
    }
}

impl Bsdf for EnergyCompensated {
    fn name(&self) -> &'static str {
        "EnergyCompensated"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        vec![ParamValue::Bool(self.lobe.furnace)]
    }
    fn children(&self) -> &[Box<dyn Bsdf>] {
        std::slice::from_ref(&self.inner)
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        let inner = || self.inner.eval(wi, wo, c, unit).into();
        let v = self
            .lobe
            .eval(self.inner_lobe(), inner, (wi.into(), wo.into()), c);
        v.into()
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        if !c.has_specular() || !valid_u(u) || wo.z <= 0.0 {
            return None;
        }
        let p = self.lobe.multiple_probability(self.inner_lobe(), wo.into());
        let s = if u[0] < p {
            BsdfSample {
                direction: crate::math::warp::cosine_hemisphere([u[0] / p, u[1]]),
                pdf: 0.0,
                component: Component::SPECULAR,
            }
        } else {
            let u0 = ((u[0] - p) / (1.0 - p)).min(1.0);
            self.inner.sample(wo, [u0, u[1]], c, unit)?
        };
        let inner = || self.inner.pdf(s.direction, wo, c, unit);
        Some(BsdfSample {
            pdf: self.lobe.mixture_pdf(inner, s.direction.into(), p),
            ..s
        })
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> f64 {
        let inner = || self.inner.pdf(wi, wo, c, unit);
        self.lobe
            .pdf(self.inner_lobe(), inner, (wi.into(), wo.into()), c)
    }
    fn reflectance(&self, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        self.lobe
            .reflectance(self.inner_lobe(), wo.into(), c)
            .into()
    }
    fn write_string(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("EnergyCompensated(")?;
        self.inner.write_string(f)?;
        write!(f, ", furnace = {})", self.lobe.furnace)
    }
}

/// [`EnergyCompensated`] over the number type `T` (the dual-number twin for derivatives).
struct EnergyCompensatedOf<T: Real> {
    inner: Box<dyn BsdfOf<T>>,
    lobe: Compensation<T>,
}

impl<T: Real> EnergyCompensatedOf<T> {
    fn build(
        p: &dyn ParamsOf<T>,
        children: Vec<Box<dyn BsdfOf<T>>>,
    ) -> Result<Box<dyn BsdfOf<T>>, ModelError> {
        let inner = only_child(children)?;
        let furnace = p.params().boolean("furnace");
        let lobe = Compensation::new(inner.microfacet_lobe_of(), furnace, "its model")?;
        Ok(Box::new(EnergyCompensatedOf { inner, lobe }))
    }
}

impl<T: Real> BsdfOf<T> for EnergyCompensatedOf<T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, mode: TransportMode) -> Rgb<T> {
        let inner = || self.inner.eval_of(wi, wo, c, mode);
        self.lobe
            .eval(self.inner.microfacet_lobe_of(), inner, (wi, wo), c)
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, mode: TransportMode) -> T {
        let inner = || self.inner.pdf_of(wi, wo, c, mode);
        self.lobe
            .pdf(self.inner.microfacet_lobe_of(), inner, (wi, wo), c)
    }
    fn reflectance_of(&self, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        self.lobe
            .reflectance(self.inner.microfacet_lobe_of(), wo, c)
    }
}

inventory::submit! {
    ModelRegistration {
        name: "EnergyCompensated",
        description: "a microfacet model with the multiple-scattering lobe it lacks (tabulated albedo)",
        citation: "Kulla, Conty 2017, Revisiting Physically Based Shading at Imageworks, SIGGRAPH course notes",
        params: PARAMS,
        build: EnergyCompensated::build,
        differentiable: Some(EnergyCompensatedOf::build),
        takes_children: true,
        example: "EnergyCompensated(GGX(roughness = 0.8))",
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::albedotable::directional_albedo;
    use crate::models::fresnel::cook::Cook;
    use crate::models::masking::uncorrelated::Uncorrelated;
    use crate::models::ndf::ggx::Ggx;
    use crate::testing as checks;

    /// ∫ f(wi, wo) wi.z dωi by the check engine's adaptive cubature over the half vector
    /// (the definition, not the tables' cubature); the channels are equal in these tests.
    fn albedo(b: &dyn Bsdf, wo: DVec3) -> f64 {
        let (a, err) = checks::max_albedo(
            |wi, wo| b.eval(wi, wo, Component::ALL, TransportMode::Radiance),
            wo,
        );
        assert!(err < 2e-4, "{b}: cubature error {err}");
        a
    }

    fn view(mu: f64) -> DVec3 {
        checks::out_direction(mu, 0.3)
    }

    const ROUGHNESS: [f64; 7] = [0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0];
    const VIEWS: [f64; 7] = [1.0, 0.8, 0.5, 0.3, 0.15, 0.07, 0.03];

    #[test]
    fn the_white_furnace_reflects_everything() {
        let mut worst = (0.0f64, 0.0, 0.0);
        for alpha in ROUGHNESS {
            for inner in ["GGX", "GGXHeitz", "CookTorranceWalter"] {
                let b = checks::model(&format!(
                    "EnergyCompensated({inner}(roughness = {alpha}), furnace = true)"
                ));
                for mu in VIEWS {
                    let a = albedo(b.as_ref(), view(mu));
                    if (a - 1.0).abs() > worst.0.abs() {
                        worst = (a - 1.0, alpha, mu);
                    }
                    assert!((a - 1.0).abs() < 0.005, "{b} μ {mu}: albedo {a}");
                }
            }
        }
        crate::console::note(format!(
            "furnace: worst albedo − 1 = {worst:?} (error, α, μ)"
        ));
    }

    #[test]
    fn without_compensation_the_lobe_loses_the_tabulated_energy() {
        // The inner white lobe alone (furnace minus the added lobe) integrates to E(μ):
        // GGX at α = 1 loses about 40 % at normal incidence and more at grazing views.
        let nodes = crate::models::albedotable::gauss_legendre(48);
        for alpha in [0.2, 0.6, 1.0] {
            let b = checks::model(&format!(
                "EnergyCompensated(GGX(roughness = {alpha}), furnace = true)"
            ));
            let ec = b.as_ref() as *const dyn Bsdf as *const EnergyCompensated;
            // SAFETY: the model string above builds an EnergyCompensated.
            let ec = unsafe { &*ec };
            let lobe = ec.inner_lobe().unwrap();
            for mu in [1.0, 0.5, 0.1] {
                let wo = view(mu);
                let single = checks::integrate(
                    |wi| lobe.white_of(wi.into(), wo.into()) * wi.z,
                    PI / 2.0,
                    1200,
                    600,
                );
                let e =
                    directional_albedo(&Ggx::isotropic(alpha), &Uncorrelated, alpha, mu, &nodes);
                assert!(
                    (single - e).abs() < 1e-3,
                    "α {alpha} μ {mu}: {single} vs {e}"
                );
                if alpha == 1.0 {
                    assert!(
                        1.0 - single > 0.35,
                        "α 1 μ {mu}: loses only {}",
                        1.0 - single
                    );
                }
            }
        }
    }

    #[test]
    fn with_fresnel_the_albedo_follows_kulla_and_contys_formula() {
        let nodes = crate::models::albedotable::gauss_legendre(48);
        for (alpha, eta, a) in [(0.3, 1.5, 1.0), (0.8, 2.5, 0.7), (1.0, 1.3, 0.9)] {
            let inner = format!("GGX(roughness = {alpha}, eta = {eta}, albedo = {a})");
            let b = checks::model(&format!("EnergyCompensated({inner})"));
            let single = checks::model(&inner);
            // F_avg by a midpoint rule of the Cook Fresnel term, E_avg by the cubature.
            let n = 4000;
            let f_avg = (0..n)
                .map(|k| {
                    let mu = (k as f64 + 0.5) / n as f64;
                    2.0 * a * Cook { eta }.scalar(mu) * mu / n as f64
                })
                .sum::<f64>();
            let e_avg = (0..n)
                .map(|k| {
                    let mu = (k as f64 + 0.5) / n as f64;
                    let e = directional_albedo(
                        &Ggx::isotropic(alpha),
                        &Uncorrelated,
                        alpha,
                        mu,
                        &nodes,
                    );
                    2.0 * e * mu / n as f64
                })
                .step_by(1)
                .sum::<f64>();
            let f_ms = f_avg * f_avg * e_avg / (1.0 - f_avg * (1.0 - e_avg));
            for mu in [1.0, 0.6, 0.2] {
                let wo = view(mu);
                let e =
                    directional_albedo(&Ggx::isotropic(alpha), &Uncorrelated, alpha, mu, &nodes);
                let expected = albedo(single.as_ref(), wo) + f_ms * (1.0 - e);
                let got = albedo(b.as_ref(), wo);
                assert!(
                    (got - expected).abs() < 2e-3,
                    "{inner} μ {mu}: {got} vs {expected} (F_ms {f_ms})"
                );
                assert!(got <= 1.0 + 1e-3, "{inner} μ {mu}: {got}");
            }
        }
    }

    #[test]
    fn samples_follow_the_pdf_and_match_it() {
        for (k, s) in [
            "EnergyCompensated(GGX(roughness = 0.8))",
            "EnergyCompensated(GGXHeitz(roughness = [0.3, 0.6]), furnace = true)",
            "EnergyCompensated(CookTorranceWalter(roughness = 0.5))",
        ]
        .into_iter()
        .enumerate()
        {
            let b = checks::model(s);
            checks::assert_bsdf_chi2_passes(b.as_ref(), 40 + 10 * k as u64);
            checks::assert_sample_pdf_consistent(b.as_ref(), 1000, 3);
            checks::assert_finite_everywhere(b.as_ref());
            checks::assert_batches_match_single_queries(b.as_ref());
        }
    }

    #[test]
    fn reciprocal_and_printed_in_a_form_that_parses_back() {
        let b =
            checks::model("EnergyCompensated(GGX(roughness = 0.6, eta = 1.7), furnace = false)");
        for (wi, wo) in [
            (DVec3::new(0.3, 0.1, 0.9), DVec3::new(-0.6, 0.2, 0.4)),
            (DVec3::new(0.8, -0.1, 0.1), DVec3::new(0.1, 0.1, 0.95)),
        ] {
            let (wi, wo) = (wi.normalize(), wo.normalize());
            let a = b.eval(wi, wo, Component::ALL, TransportMode::Radiance);
            let c = b.eval(wo, wi, Component::ALL, TransportMode::Radiance);
            assert!(
                (a - c).abs().max_channel() <= 1e-12 * a.max_channel(),
                "{a:?} {c:?}"
            );
        }
        let s = b.to_string();
        assert!(s.starts_with("EnergyCompensated(GGX(") && s.ends_with(", furnace = false)"));
        assert_eq!(checks::model(&s).to_string(), s);
    }

    #[test]
    fn only_tabulated_microfacet_models_can_be_wrapped() {
        for s in [
            "EnergyCompensated(Lambertian())",
            "EnergyCompensated(CookTorrance())",
            "EnergyCompensated(Ribardiere())",
            "EnergyCompensated(GGX(), GGX())",
            "EnergyCompensated(GGX(), furnace = 2)",
        ] {
            assert!(crate::parse_bsdf(s).is_err(), "{s}");
        }
        assert!(crate::parse_bsdf("EnergyCompensated(GGX(), furnace = 1)").is_ok());
    }
}
