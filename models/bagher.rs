//! Bagher: the shifted gamma distribution (SGD) microfacet model (Bagher, Soler, Holzschuch
//! 2012, "Accurate Fitting of Measured Reflectances Using a Shifted Gamma Micro-facet
//! Distribution", CGF 31(4)), in BBM's Cook-normalised microfacet form. D, G1 and F are RGB,
//! so the model is evaluated per channel here rather than through the scalar microfacet base:
//!
//! f = albedo · D(h) G1(i) G1(o) F(½(i·h + o·h)) / (π i.z o.z), per channel, with
//! D = K e^(−t)/(t^p π cos⁴θ_h), t = α + tan²θ_h/α, G1(v) = 1 + Λ (1 − e^(c (θ_v − θ0)^k))
//! for θ_v > θ0 (else 1), F(c) = F0 + (1 − F0)(1 − c)⁵ − F1 c (models/ndf/sgd.rs,
//! models/fresnel/bagher.rs). The fitted values can make f negative; they are used as given.
//!
//! K, Λ, c, θ0 and k depend on α and p in the paper (K = 1/(α Γ(1 − p, α)) normalises D;
//! Λ, c, θ0, k are a fit of Smith's masking). A string that gives them (the published fits
//! give all five) keeps them, as BBM; one that does not gets the paper's K and Smith's G1
//! itself, so every α, p gives a normalised D and exact masking (BBM takes its defaults
//! K = 7.5, Λ = c = k = 1, θ0 = π/2 instead, which let Bagher(alpha = 0.4) reflect more light
//! than it receives). Λ, c, θ0, k go together: giving some but not all is an error. Values
//! not given are not printed, so a printed model parses back the same.
//!
//! Sampling: isotropic GGX visible normals with α = mean(alpha), i = reflect(o, m);
//! pdf = D_GGX(h) G1_GGX(o) / (4 o.z). reflectance ≈ albedo · 4 F(o.z)/π.
//!
//! Parameters in BBM's order: `albedo` (RGB, 0.5, [0, 1]); the dependent `K`, `Lambda`, `c`,
//! `theta0`, `k` (RGB in [0, FLT_MAX], computed when not given); `alpha`
//! (RGB, 0.1, [eps, 1]); `p` (RGB, 0.64, [0, FLT_MAX]); `eta` = (F0, F1), a pair of RGB
//! (default (1, 0), bounds F0 ∈ [0, 1], F1 ∈ [−1, 1]).

use crate::generic::{BsdfOf, ParamsOf};
use crate::models::common_params::SPECULAR_ALBEDO;
use crate::models::fresnel::bagher::Bagher as BagherFresnel;
use crate::models::fresnel::{Fresnel, FresnelOf};
use crate::models::microfacet::{reflected_pdf, reflected_pdf_of, sample_reflected};
use crate::models::ndf::sgd::Sgd;
use crate::prelude::*;

const DEP: ParamFlags = ParamFlags::DEPENDENT;

const PARAMS: &[ParamSpec] = &[
    SPECULAR_ALBEDO,
    ParamSpec::computed_rgb("K", 0.0, FLT_MAX, DEP)
        .typical(0.1, 1000.0)
        .describe("NDF normalisation 1/(α Γ(1 − p, α)); computed from alpha and p when not given"),
    ParamSpec::computed_rgb("Lambda", 0.0, FLT_MAX, DEP)
        .typical(0.0, 10.0)
        .describe("masking amplitude Λ of the fitted G1; Smith's G1 of alpha and p when the four masking parameters are not given"),
    ParamSpec::computed_rgb("c", 0.0, FLT_MAX, DEP)
        .typical(0.0, 10.0)
        .describe("masking rate c of the fitted G1 (with Lambda, theta0, k)"),
    ParamSpec::computed_rgb("theta0", 0.0, FLT_MAX, DEP)
        .typical(0.0, 1.6)
        .describe("masking onset angle θ0 of the fitted G1 (with Lambda, c, k)"),
    ParamSpec::computed_rgb("k", 0.0, FLT_MAX, DEP)
        .typical(0.1, 50.0)
        .describe("masking exponent k of the fitted G1 (with Lambda, c, theta0)"),
    ParamSpec::rgb(
        "alpha",
        0.1,
        EPS,
        1.0,
        ParamFlags::SPECULAR_PARAM.union(ParamFlags::ROUGHNESS),
    )
    .describe("SGD α"),
    ParamSpec::rgb("p", 0.64, 0.0, FLT_MAX, ParamFlags::SPECULAR_PARAM)
        .typical(0.0, 2.0)
        .describe("SGD shape p"),
    ParamSpec::rgb_pair(
        "eta",
        [1.0, 0.0],
        [0.0, -1.0],
        [1.0, 1.0],
        ParamFlags::SPECULAR_PARAM.union(ParamFlags::FRESNEL),
    )
    .describe("Fresnel (F0, F1)"),
];

/// The model over the number type `T` (f64 by default).
#[derive(Debug, Clone)]
pub struct Bagher<T = f64> {
    values: Vec<ParamValue>,
    albedo: Rgb<T>,
    ndf: Sgd<T>,
    fresnel: BagherFresnel<T>,
}

impl Bagher {
    fn pdf_specular(&self, wi: DVec3, wo: DVec3) -> f64 {
        reflected_pdf(wi, wo, |wo, h| self.ndf.pdf(wo, h))
    }
}

impl<T: Real + PartialEq> BsdfOf<T> for Bagher<T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let above = !(wi.z.le(0.0) | wo.z.le(0.0));
        if !c.has_specular() || !above.any() {
            return Rgb::zero();
        }
        let h = wi.halfway(wo);
        let facing = above & !(wi.dot(h).le(0.0) | wo.dot(h).le(0.0));
        if !facing.any() {
            return Rgb::zero();
        }
        let d = self.ndf.d_of(h);
        let ok = facing & !(d.0[0].eq(0.0) & d.0[1].eq(0.0) & d.0[2].eq(0.0));
        if !ok.any() {
            return Rgb::zero();
        }
        let g = self.ndf.g1_of(wi, h) * self.ndf.g1_of(wo, h);
        let f = self.fresnel.fresnel((wi.dot(h) + wo.dot(h)) * 0.5);
        // i.z·o.z may underflow; saturate where the exact value exceeds the f64 range at
        // grazing angles.
        let v = (self.albedo * d * g * f / T::from(PI))
            .map(|v| saturate(div_by_product(v, wi.z, wo.z)));
        Rgb::select(ok, v, Rgb::zero())
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> T {
        if !c.has_specular() {
            return T::from(0.0);
        }
        reflected_pdf_of(wi, wo, |wo, h| self.ndf.pdf_of(wo, h))
    }
    fn reflectance_of(&self, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let above = !wo.z.le(0.0);
        if !c.has_specular() || !above.any() {
            return Rgb::zero();
        }
        let r = self.albedo * self.fresnel.fresnel(wo.z) * T::from(4.0 / PI);
        Rgb::select(above, r, Rgb::zero())
    }
}

impl Bsdf for Bagher {
    fn name(&self) -> &'static str {
        "Bagher"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.values.clone()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> Spectrum {
        crate::generic::eval_f64(self, wi, wo, c, mode)
    }
    fn sample(&self, wo: DVec3, u: [f64; 2], c: Component, _: TransportMode) -> Option<BsdfSample> {
        if !c.has_specular() {
            return None;
        }
        sample_reflected(
            wo,
            u,
            |wo, u| self.ndf.sample(wo, u),
            |wi| self.pdf_specular(wi, wo),
        )
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> f64 {
        crate::generic::pdf_f64(self, wi, wo, c, mode)
    }
    fn reflectance(&self, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if !c.has_specular() || wo.z <= 0.0 {
            return Spectrum::ZERO;
        }
        Spectrum::from(self.albedo) * self.fresnel.eval(wo.z) * (4.0 / PI)
    }
}

/// The fitted masking parameters, which go together.
const MASKING: [&str; 4] = ["Lambda", "c", "theta0", "k"];

/// The fitted masking (Λ, c, θ0, k) if the string gives all four, none if it gives none.
fn fitted_masking<T: Real>(p: &dyn ParamsOf<T>) -> Result<Option<[Rgb<T>; 4]>, ModelError> {
    let params = p.params();
    let given: Vec<bool> = MASKING
        .iter()
        .map(|n| params.rgb_given(n).is_some())
        .collect();
    match given.iter().filter(|&&g| g).count() {
        0 => Ok(None),
        4 => Ok(Some(MASKING.map(|n| p.rgb_of(n)))),
        _ => {
            let (given, missing): (Vec<&str>, Vec<&str>) =
                MASKING.iter().partition(|n| params.rgb_given(n).is_some());
            Err(ModelError(format!(
                "{} given without {}: the four masking parameters are one fit of Smith's G1 \
                 (as in bagher_sgd.fit); give all four, or none for Smith's G1 of alpha and p",
                given.join(", "),
                missing.join(", ")
            )))
        }
    }
}

/// The model over the number type `T`, with the Fresnel pair (F0, F1) given apart (the
/// registration reads it from the RGB pair `eta`).
pub fn bagher<T: Real + PartialEq>(
    p: &dyn ParamsOf<T>,
    (f0, f1): (Rgb<T>, Rgb<T>),
) -> Result<Bagher<T>, ModelError> {
    let fitted = fitted_masking(p)?;
    let k_norm = p.params().rgb_given("K").map(|_| p.rgb_of("K"));
    Ok(Bagher {
        values: p.params().values().to_vec(),
        albedo: p.rgb_of("albedo"),
        ndf: Sgd::new(p.rgb_of("alpha"), p.rgb_of("p"), k_norm, fitted),
        fresnel: BagherFresnel { f0, f1 },
    })
}

fn build(p: &Params, _: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
    let (f0, f1) = p.rgb_pair("eta");
    Ok(Box::new(bagher(p, (f0.into(), f1.into()))?))
}

inventory::submit! {
    ModelRegistration {
        name: "Bagher",
        description: "shifted gamma distribution (SGD) microfacet reflection with the paper's normalisation and masking",
        citation: "Bagher, Soler, Holzschuch 2012, Accurate Fitting of Measured Reflectances Using a Shifted Gamma Micro-facet Distribution, CGF 31(4)",
        params: PARAMS,
        build,
        differentiable: Some(|p, _| Ok(Box::new(bagher(p, p.rgb_pair_of("eta"))?))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use crate::prelude::*;
    use crate::testing as checks;

    const CHECK: &str = "Bagher(albedo = [0.5, 0.5, 0.5], K = [50, 20, 5], Lambda = [2, 3, 4], c = [0.1, 0.2, 0.3], theta0 = [0.2, 0.3, 0.4], k = [2, 3, 4], alpha = [0.01, 0.05, 0.2], p = [0.3, 0.5, 0.9], eta = [[0.5, 0.6, 0.7], [0.1, 0.2, 0.3]])";

    #[test]
    fn eval_is_per_channel_and_matches_the_formula() {
        let b = checks::model(CHECK);
        let o = DVec3::new(-0.4, 0.1, 0.8).normalize();
        let i = DVec3::new(0.3, -0.05, 0.9).normalize();
        let h = halfway(i, o);
        let v = b.eval(i, o, Component::ALL, TransportMode::Radiance);
        let (kk, lam, c, t0, k, al, p) = (
            [50.0, 20.0, 5.0],
            [2.0, 3.0, 4.0],
            [0.1, 0.2, 0.3],
            [0.2, 0.3, 0.4],
            [2.0, 3.0, 4.0],
            [0.01, 0.05, 0.2],
            [0.3, 0.5, 0.9],
        );
        let (f0, f1) = ([0.5, 0.6, 0.7], [0.1, 0.2, 0.3]);
        let g1 = |w: DVec3, ch: usize| {
            let th = w.z.acos();
            if th > t0[ch] {
                1.0 + lam[ch] * (1.0 - (c[ch] * (th - t0[ch]).powf(k[ch])).exp())
            } else {
                1.0
            }
        };
        for ch in 0..3 {
            let t = al[ch] + (1.0 - h.z * h.z) / (h.z * h.z) / al[ch];
            let d = kk[ch] * (-t).exp() / t.powf(p[ch]) / (PI * h.z.powi(4));
            let cc = 0.5 * (i.dot(h) + o.dot(h));
            let f = f0[ch] + (1.0 - f0[ch]) * (1.0 - cc).powi(5) - f1[ch] * cc;
            let e = 0.5 * d * g1(i, ch) * g1(o, ch) * f / (PI * i.z * o.z);
            assert!((v[ch] / e - 1.0).abs() < 1e-10, "{ch}: {} vs {e}", v[ch]);
        }
        // and BBM's §7 check value
        let bbm = [0.776945, 1.03884, 0.385366];
        for ch in 0..3 {
            assert!((v[ch] / bbm[ch] - 1.0).abs() < 1e-4, "{v:?}");
        }
    }

    #[test]
    fn samples_follow_the_pdf() {
        let b = checks::model(CHECK);
        checks::assert_bsdf_chi2_passes(b.as_ref(), 200);
    }

    #[test]
    fn sample_pdf_consistent_and_pdf_integrates_to_at_most_one() {
        for s in ["Bagher()", CHECK] {
            let b = checks::model(s);
            checks::assert_sample_pdf_consistent(b.as_ref(), 2000, 6);
            checks::assert_pdf_integral_within(b.as_ref(), 0.3, 1.0 + 1e-3);
        }
    }

    #[test]
    fn published_fits_with_huge_constants_stay_finite() {
        // bagher_sgd:chrome-steel, which BBM cannot even read (c = 1.6e109 > FLT_MAX).
        let b = checks::model("Bagher(albedo = [0.129782, 0.109032, 0.0524555], alpha = [5.51292e-05, 3.13288e-05, 4.51944e-05], p = [0.207979, 0.152758, 0.325431], eta = [[1.18818e-12, 2.06813e-11, 0.580895], [-0.316807, -0.265326, -0.419105]], K = [15466.8, 28628.9, 16531.2], Lambda = [12.8988, 68.7898, 4.68237], c = [1.43049e+84, 1.63655e+109, 44.7025], k = [197.744, 257.536, 618.155], theta0 = [1.20035, 1.2003, 0.579562])");
        checks::assert_finite_everywhere(b.as_ref());
    }

    #[test]
    fn finite_everywhere() {
        checks::assert_model_finite("Bagher", 100);
    }

    /// An upper bound of the directional albedo (all channels).
    fn max_albedo(b: &dyn Bsdf, o: DVec3) -> f64 {
        checks::max_albedo(
            |i, o| b.eval(i, o, Component::ALL, TransportMode::Radiance),
            o,
        )
        .0
    }

    #[test]
    fn default_normalisation_is_7_7436() {
        // docs/deviations.md quotes Bagher()'s K: 1/(α Γ(1 − p, α)) at the default α = 0.1,
        // p = 0.64 (mpmath: 7.74363005120283).
        let default = |name: &str| {
            super::PARAMS
                .iter()
                .find(|p| p.name == name)
                .unwrap()
                .default
                .clone()
        };
        assert_eq!(default("alpha"), Some(ParamValue::Rgb([0.1; 3])));
        assert_eq!(default("p"), Some(ParamValue::Rgb([0.64; 3])));
        let k = crate::models::ndf::sgd::ln_normalisation(0.1f64, 0.64).exp();
        assert!((k - 7.74363005120283).abs() < 1e-9, "{k}");
    }

    #[test]
    fn dependents_not_given_make_every_alpha_and_p_normalised() {
        // BBM's fixed K = 7.5 (normalising α ≈ 0.1, p = 0.64 only) and θ0 = π/2 (no masking)
        // let Bagher(alpha = 0.4) reflect more than it receives; with the paper's K and
        // Smith's masking the albedo is at most albedo·4/π·F at every angle (the model's
        // Cook normalisation divides by π i.z o.z where Walter's divides by 4 i.z o.z, so a
        // sharp lobe at normal incidence reflects 4/π·albedo; the default (F0, F1) = (1, 0)
        // gives F = 1): with albedo = π/4, at most 1.
        let bbm = checks::model(
            "Bagher(alpha = 0.4, K = 7.5, Lambda = 1, c = 1, theta0 = 1.5707963267948966, k = 1)",
        );
        // (BBM's albedo 0.5 default: 1.22 at the normal, 2.8 at 85°.)
        assert!(max_albedo(bbm.as_ref(), DVec3::Z) > 1.2);
        assert!(
            max_albedo(
                bbm.as_ref(),
                spherical::from_angles(0.0, 85f64.to_radians())
            ) > 2.5
        );
        for a in [0.001, 0.05, 0.1, 0.4, 0.8, 1.0] {
            for p in [0.0, 0.64, 1.2, 3.0] {
                let b = checks::model(&format!(
                    "Bagher(albedo = {}, alpha = {a}, p = {p})",
                    PI / 4.0
                ));
                for deg in [0.0f64, 30.0, 60.0, 75.0, 85.0, 89.0] {
                    let o = spherical::from_angles(0.3, deg.to_radians());
                    let v = max_albedo(b.as_ref(), o);
                    assert!(v <= 1.0 + 1e-4 && v > 0.0, "α {a} p {p} at {deg}°: {v}");
                }
            }
        }
    }

    #[test]
    fn given_dependents_are_kept_and_partial_masking_is_an_error() {
        // The published fits give all five: bbm uses them as given (fits.tsv agrees with BBM).
        let fit = checks::model("Bagher(K = [50, 20, 5], Lambda = [2, 3, 4], c = [0.1, 0.2, 0.3], theta0 = [0.2, 0.3, 0.4], k = [2, 3, 4])");
        assert!(fit.to_string().contains("K = [50, 20, 5]"));
        // Computed ones are not printed, so the string parses back to "computed".
        let b = checks::model("Bagher(alpha = 0.4)");
        let s = b.to_string();
        assert!(
            !s.contains("K =") && !s.contains("Lambda =") && s.contains("alpha = [0.4, 0.4, 0.4]"),
            "{s}"
        );
        assert_eq!(checks::model(&s).to_string(), s);
        let (i, o) = checks::spec_directions();
        assert_eq!(
            checks::model(&s).eval(i, o, Component::ALL, TransportMode::Radiance),
            b.eval(i, o, Component::ALL, TransportMode::Radiance)
        );
        // K alone: the given K with Smith's masking.
        let k = checks::model("Bagher(alpha = 0.4, K = 3)");
        assert!(k.to_string().contains("K = [3, 3, 3]"));
        let e = crate::importer::parse_bsdf("Bagher(alpha = 0.4, Lambda = 2, c = 1)").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("Lambda, c given without theta0, k"), "{msg}");
    }
}

/// Exact derivatives through the SGD's quadratures and Smith tables: the model over dual
/// numbers (the registry's Lift for the RGB parameters, the Fresnel pair seeded by hand, as
/// the Lift cannot read an RGB pair yet) against Richardson differences of the f64 model.
#[cfg(test)]
mod gradient_tests {
    use super::*;
    use crate::generic::{is_differentiable, Lift};
    use crate::math::dual::Grad;

    /// The model's inputs: (parameter index, number index) of every differentiable number.
    fn inputs(p: &Params) -> Vec<(usize, usize)> {
        let mut out = vec![];
        for (k, (s, v)) in p.specs().iter().zip(p.values()).enumerate() {
            if is_differentiable(s, v) {
                out.extend((0..v.numbers().len()).map(|i| (k, i)));
            }
        }
        out
    }

    /// The f64 model with number `i` of parameter `k` moved by `h`.
    fn moved(p: &Params, (k, i): (usize, usize), h: f64) -> Bagher {
        let mut values = p.values().to_vec();
        let mut n = values[k].numbers();
        n[i] += h;
        values[k] = ParamValue::from_numbers(p.specs()[k].kind, &n).unwrap();
        let q = Params::new(p.specs(), values);
        let (f0, f1) = q.rgb_pair("eta");
        bagher(&q, (f0.into(), f1.into())).unwrap()
    }

    /// [eval r, g, b, pdf] of the f64 model.
    fn values(b: &Bagher, wi: DVec3, wo: DVec3) -> [f64; 4] {
        let f = b.eval(wi, wo, Component::ALL, TransportMode::Radiance);
        [
            f[0],
            f[1],
            f[2],
            b.pdf(wi, wo, Component::ALL, TransportMode::Radiance),
        ]
    }

    fn check(s: &str, wi: DVec3, wo: DVec3) {
        let b = crate::parse_bsdf(s).unwrap();
        let reg = crate::registry::Registry::global()
            .unwrap()
            .get("Bagher")
            .unwrap();
        let p = Params::new(reg.params, b.param_values());
        let numbers = inputs(&p);
        assert_eq!(numbers.len(), 15, "albedo, alpha, p and (F0, F1)");
        let eta = numbers
            .iter()
            .position(|&(k, _)| p.specs()[k].name == "eta")
            .unwrap();
        for window in (0..numbers.len()).step_by(8) {
            let (f0, f1) = p.rgb_pair("eta");
            let seed = |v: Spectrum, at: usize| {
                Rgb(std::array::from_fn(|c| Grad::input(v[c], at + c, window)))
            };
            let lift = Lift::new(&p, 0, window);
            let dual = bagher::<Grad>(&lift, (seed(f0, eta), seed(f1, eta + 3))).unwrap();
            let constant = |v: DVec3| V3::new(Grad::from(v.x), Grad::from(v.y), Grad::from(v.z));
            let (di, d_o) = (constant(wi), constant(wo));
            let f = dual.eval_of(di, d_o, Component::ALL, TransportMode::Radiance);
            let pdf = dual.pdf_of(di, d_o, Component::ALL, TransportMode::Radiance);
            let plain = values(&moved(&p, numbers[0], 0.0), wi, wo);
            let got = [f.0[0].v, f.0[1].v, f.0[2].v, pdf.v];
            assert_eq!(
                got.map(f64::to_bits),
                plain.map(f64::to_bits),
                "{s}: values"
            );
            for (slot, &input) in numbers.iter().enumerate().skip(window).take(8) {
                let x = p.values()[input.0].numbers()[input.1];
                let h = 1e-3 * x.abs().max(0.05);
                let c = |h: f64| {
                    let (a, b) = (
                        values(&moved(&p, input, h), wi, wo),
                        values(&moved(&p, input, -h), wi, wo),
                    );
                    [0, 1, 2, 3].map(|k| (a[k] - b[k]) / (2.0 * h))
                };
                let (c1, c2) = (c(h), c(h / 2.0));
                let exact = [f.0[0], f.0[1], f.0[2], pdf].map(|d| d.d[slot - window]);
                for k in 0..4 {
                    let numeric = (4.0 * c2[k] - c1[k]) / 3.0;
                    let tol = 1e-6 * numeric.abs() + 1e-10 * plain[k].abs().max(1e-3);
                    assert!(
                        (exact[k] - numeric).abs() <= tol,
                        "{s}: d[{k}]/d input {input:?}: exact {} vs numeric {numeric}",
                        exact[k]
                    );
                }
            }
        }
    }

    #[test]
    fn derivatives_through_the_fitted_masking_are_exact() {
        let (wi, wo) = (
            spherical::from_angles(0.4, 1.1),
            spherical::from_angles(3.0, 0.7),
        );
        check("Bagher(albedo = [0.5, 0.6, 0.7], K = [50, 20, 5], Lambda = [2, 3, 4], c = [0.1, 0.2, 0.3], theta0 = [0.2, 0.3, 0.4], k = [2, 3, 4], alpha = [0.1, 0.15, 0.2], p = [0.3, 0.5, 0.9], eta = [[0.5, 0.6, 0.7], [0.1, 0.2, 0.3]])", wi, wo);
    }

    #[test]
    fn derivatives_through_the_paper_normalisation_and_smith_tables_are_exact() {
        let (wi, wo) = (
            spherical::from_angles(0.4, 0.9),
            spherical::from_angles(3.0, 0.6),
        );
        check("Bagher(albedo = [0.5, 0.6, 0.7], alpha = [0.3, 0.4, 0.5], p = [0.3, 0.64, 1.2], eta = [[0.5, 0.6, 0.7], [0.1, 0.2, 0.3]])", wi, wo);
    }
}
