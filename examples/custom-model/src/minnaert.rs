//! Minnaert: M. Minnaert 1941, "The reciprocity principle in lunar photometry", Astrophysical
//! Journal 93, 403–410.
//!
//! f(i, o) = albedo · (k + 1)/(2π) · (i.z · o.z)^(k − 1) for i.z, o.z > 0 (k = 1: Lambertian
//! with albedo / π… times (k + 1)/2 = 1). Reciprocal by construction. Sampling draws i with
//! density pdf(i) = (k + 1)/(2π) · i.z^k (cos θ = u₁^(1/(k+1)), φ = 2π u₂), so f cos / pdf =
//! albedo · o.z^(k − 1) is constant in i; reflectance(o) = albedo · o.z^(k − 1) exactly.
//!
//! Parameters: `albedo` (RGB, 0.5, [0, 1]), `k` (limb darkening, 1.5, [1, 10]).

use bbm::generic::{BsdfOf, ParamsOf};
use bbm::prelude::*;

const PARAMS: &[ParamSpec] = &[
    ParamSpec::rgb("albedo", 0.5, 0.0, 1.0, ParamFlags::DIFFUSE_SCALE).describe("albedo"),
    ParamSpec::scalar("k", 1.5, 1.0, 10.0, ParamFlags::DIFFUSE_PARAM)
        .describe("limb-darkening exponent (1: Lambertian)"),
];

/// The model over bbm's number type `T`: f64 for values, dual numbers for exact derivatives
/// (`bbm eval --grad`, `bbm::grad`). Its eval, pdf and reflectance are written once, below.
#[derive(Debug, Clone)]
pub struct Minnaert<T = f64> {
    albedo: Rgb<T>,
    k: T,
}

impl<T: Real> Minnaert<T> {
    fn new(p: &dyn ParamsOf<T>) -> Self {
        Minnaert {
            albedo: p.rgb_of("albedo"),
            k: p.scalar_of("k"),
        }
    }

    /// (k + 1)/(2π) · i.z^k above the horizon. A branch on a number is a mask and a select,
    /// so that the same code runs lane by lane on SIMD packets.
    fn lobe_pdf(&self, wi: V3<T>) -> T {
        let p = (self.k + 1.0) / (2.0 * PI) * wi.z.powf(self.k);
        T::select(wi.z.gt(0.0), p, T::from(0.0))
    }
}

impl<T: Real> BsdfOf<T> for Minnaert<T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let above = wi.z.gt(0.0) & wo.z.gt(0.0);
        // A shortcut that skips the work where no lane needs it.
        if !c.has_diffuse() || !above.any() {
            return Rgb::zero();
        }
        let f = self.albedo * ((self.k + 1.0) / (2.0 * PI) * (wi.z * wo.z).powf(self.k - 1.0));
        Rgb::select(above, f, Rgb::zero())
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> T {
        if !c.has_diffuse() {
            return T::from(0.0);
        }
        T::select(wo.z.gt(0.0), self.lobe_pdf(wi), T::from(0.0))
    }
    fn reflectance_of(&self, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let above = wo.z.gt(0.0);
        if !c.has_diffuse() || !above.any() {
            return Rgb::zero();
        }
        Rgb::select(above, self.albedo * wo.z.powf(self.k - 1.0), Rgb::zero())
    }
}

/// The f64 model: eval, pdf and reflectance are the generic code's f64 instance; sampling
/// (which has no derivatives to give) is written on f64.
impl Bsdf for Minnaert {
    fn name(&self) -> &'static str {
        "Minnaert"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        vec![ParamValue::Rgb(self.albedo.0), ParamValue::Scalar(self.k)]
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> Spectrum {
        bbm::generic::eval_f64(self, wi, wo, c, mode)
    }
    fn sample(&self, wo: DVec3, u: [f64; 2], c: Component, _: TransportMode) -> Option<BsdfSample> {
        if !c.has_diffuse() || !valid_u(u) || wo.z <= 0.0 {
            return None;
        }
        let cos = u[0].powf(1.0 / (self.k + 1.0));
        let sin = safe_sqrt(1.0 - cos * cos);
        let phi = 2.0 * PI * u[1];
        let wi = DVec3::new(sin * phi.cos(), sin * phi.sin(), cos);
        Some(BsdfSample {
            direction: wi,
            pdf: self.lobe_pdf(wi.into()),
            component: Component::DIFFUSE,
        })
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> f64 {
        bbm::generic::pdf_f64(self, wi, wo, c, mode)
    }
    fn reflectance(&self, wo: DVec3, c: Component, mode: TransportMode) -> Spectrum {
        self.reflectance_of(wo.into(), c, mode).into()
    }
}

inventory::submit! {
    ModelRegistration {
        name: "Minnaert",
        description: "Minnaert's limb-darkening reflector (example of a model outside bbm)",
        citation: "M. Minnaert 1941, The reciprocity principle in lunar photometry, Astrophysical Journal 93",
        params: PARAMS,
        build: |p, _| Ok(Box::new(Minnaert::new(p))),
        differentiable: Some(|p, _| Ok(Box::new(Minnaert::new(p)))),
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bbm::registry::Registry;

    #[test]
    fn the_registry_sees_the_model_and_it_round_trips() {
        assert!(Registry::global().unwrap().get("Minnaert").is_some());
        let b = bbm::parse_bsdf("Minnaert(albedo = 0.8, k = 2)").unwrap();
        assert_eq!(b.to_string(), "Minnaert(albedo = [0.8, 0.8, 0.8], k = 2)");
    }

    #[test]
    fn k_one_is_lambertian() {
        let m = bbm::parse_bsdf("Minnaert(albedo = 0.6, k = 1)").unwrap();
        let l = bbm::parse_bsdf("Lambertian(albedo = 0.6)").unwrap();
        let (i, o) = (
            DVec3::new(0.3, 0.4, 0.866).normalize(),
            DVec3::new(-0.5, 0.1, 0.86).normalize(),
        );
        let (a, b) = (
            m.eval(i, o, Component::ALL, TransportMode::Radiance),
            l.eval(i, o, Component::ALL, TransportMode::Radiance),
        );
        assert!((a - b).abs().max_channel() < 1e-15, "{a:?} {b:?}");
    }

    #[test]
    fn sample_weight_is_the_reflectance() {
        let m = bbm::parse_bsdf("Minnaert(albedo = 0.7, k = 3)").unwrap();
        let o = DVec3::new(0.6, 0.0, 0.8);
        let s = m
            .sample(o, [0.3, 0.7], Component::ALL, TransportMode::Radiance)
            .unwrap();
        let w = m.eval(s.direction, o, Component::ALL, TransportMode::Radiance)
            * (s.direction.z / s.pdf);
        let r = m.reflectance(o, Component::ALL, TransportMode::Radiance);
        assert!((w - r).abs().max_channel() < 1e-12, "{w:?} {r:?}");
        assert_eq!(
            s.pdf,
            m.pdf(s.direction, o, Component::ALL, TransportMode::Radiance)
        );
    }

    /// The model with the given parameters (printed with the shortest round-trip digits, so
    /// the numbers parse back exactly).
    fn minnaert(albedo: [f64; 3], k: f64) -> Box<dyn Bsdf> {
        let [r, g, b] = albedo;
        bbm::parse_bsdf(&format!("Minnaert(albedo = [{r}, {g}, {b}], k = {k})")).unwrap()
    }

    /// eval's three channels and the pdf.
    fn values(b: &dyn Bsdf, wi: DVec3, wo: DVec3) -> [f64; 4] {
        let f = b.eval(wi, wo, Component::ALL, TransportMode::Radiance);
        [
            f[0],
            f[1],
            f[2],
            b.pdf(wi, wo, Component::ALL, TransportMode::Radiance),
        ]
    }

    #[test]
    fn derivatives_agree_with_central_differences() {
        use bbm::grad::{Differentiable, DIRECTION_INPUTS};
        let (albedo, k) = ([0.7, 0.5, 0.3], 2.5);
        let wi = DVec3::new(0.3, 0.4, 0.866).normalize();
        let wo = DVec3::new(-0.5, 0.1, 0.86).normalize();
        let b = minnaert(albedo, k);
        let d = Differentiable::new(b.as_ref()).unwrap();
        let params = ["albedo[r]", "albedo[g]", "albedo[b]", "k"].map(|n| format!("Minnaert.{n}"));
        let names: Vec<String> = params
            .into_iter()
            .chain(DIRECTION_INPUTS.map(String::from))
            .collect();
        assert_eq!(d.inputs(), names);
        let n = names.len();
        let (mut f, mut df) = ([Spectrum::ZERO], vec![[0.0; 3]; n]);
        let (mut p, mut dp) = ([0.0], vec![0.0; n]);
        let (all, radiance) = (Component::ALL, TransportMode::Radiance);
        d.eval(&[wi], &[wo], all, radiance, &mut f, &mut df)
            .unwrap();
        d.pdf(&[wi], &[wo], all, radiance, &mut p, &mut dp).unwrap();
        let value = values(b.as_ref(), wi, wo);
        assert_eq!([f[0][0], f[0][1], f[0][2], p[0]], value, "values are f64's");
        // The values with input j moved by h: a parameter, or a direction's component.
        let at = |j: usize, h: f64| {
            let (mut a, mut k, mut i, mut o) = (albedo, k, wi, wo);
            match j {
                0..=2 => a[j] += h,
                3 => k += h,
                4..=6 => i[j - 4] += h,
                _ => o[j - 7] += h,
            }
            values(minnaert(a, k).as_ref(), i, o)
        };
        let h = 1e-5;
        for j in 0..n {
            let (up, down) = (at(j, h), at(j, -h));
            let exact = [df[j][0], df[j][1], df[j][2], dp[j]];
            for c in 0..4 {
                let numeric = (up[c] - down[c]) / (2.0 * h);
                let err = (exact[c] - numeric).abs();
                let what = ["eval[r]", "eval[g]", "eval[b]", "pdf"][c];
                assert!(
                    err < 1e-8,
                    "d {what}/d {}: {} vs {numeric}",
                    names[j],
                    exact[c]
                );
            }
        }
        // d eval[r]/d k is far above the tolerance, so the comparison has something to catch.
        assert!(df[3][0].abs() > 1e-3, "{:?}", df[3]);
    }
}
