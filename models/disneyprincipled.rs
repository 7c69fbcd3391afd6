//! DisneyPrincipled: the BRDF of Burley 2012, "Physically-Based Shading at Disney" (SIGGRAPH
//! course notes, Practical Physically Based Shading in Film and Game Production), as its
//! reference shader (`disney.brdf` of BRDF Explorer) defines it. With h = normalize(i + o),
//! l = i·h (= o·h), F(x) = (1 − x)⁵, C_tint = base / lum(base) (1 if lum = 0),
//! lum = 0.3 R + 0.6 G + 0.1 B:
//!
//! - diffuse: base/π · mix(f_d, f_ss, subsurface) · (1 − metallic), with
//!   f_d = (1 + (F_d90 − 1) F(i.z)) (1 + (F_d90 − 1) F(o.z)), F_d90 = ½ + 2 l² r, and Burley's
//!   subsurface approximation f_ss = 1.25 (f_s (1/(i.z + o.z) − ½) + ½),
//!   f_s = (1 + (l² r − 1) F(i.z)) (1 + (l² r − 1) F(o.z));
//! - sheen: F(l) · sheen · mix(1, C_tint, sheenTint) · (1 − metallic);
//! - specular: D_GGX(h) F_s G1(i) G1(o) / (4 i.z o.z), anisotropic GGX with
//!   αx = max(0.001, r²/a), αy = max(0.001, r² a), a = √(1 − 0.9 anisotropic), separable Smith
//!   G1, F_s = mix(C_s0, 1, F(l)), C_s0 = mix(0.08 specular · mix(1, C_tint, specularTint),
//!   base, metallic);
//! - clearcoat: ¼ clearcoat · D_GTR1(h; α_c) F_c G1(i; ¼) G1(o; ¼) / (4 i.z o.z), with
//!   D_GTR1 = (α² − 1)/(π ln α² (1 + (α² − 1) h.z²)), α_c = mix(0.1, 0.001, clearcoatGloss),
//!   F_c = mix(0.04, 1, F(l)), G1 the GGX Smith term at α = ¼.
//!
//! Components: diffuse and sheen are Diffuse, specular and clearcoat are Specular. Sampling is
//! a one-sample mixture (cosine-weighted for the diffuse lobe, GGX visible normals for the
//! specular lobe, GTR1 normals for the clearcoat), chosen with probabilities proportional to
//! rough albedos of the lobes; the pdf is the mixture's. The BRDF is reciprocal, so both
//! units agree. reflectance ≈ (1 − metallic) base + mix(C_s0, 1, F(o.z)) + ¼ clearcoat F_c(o.z).
//!
//! Parameters (the shader's names, defaults and ranges): `baseColor` (RGB, [0.82, 0.67, 0.16],
//! [0, 1]), `metallic`, `subsurface` (0), `specular` (0.5), `roughness` r (0.5), `specularTint`
//! (0), `anisotropic` (0), `sheen` (0), `sheenTint` (0.5), `clearcoat` (0), `clearcoatGloss`
//! (1), all in [0, 1].
//!
//! Against Mitsuba 3's `principled` (which follows Burley 2015, with transmission): its diffuse
//! lobe is Burley 2015's split form, Lambert plus a retro-reflection term, which is the same
//! function as Burley 2012's diffuse here (Mitsuba's `flatness` 0, bbm's `subsurface` 0): the
//! two diffuse lobes agree to 5e-7, Mitsuba's float32 (measured in issue 22's sweep). Its
//! sheen and its specular Fresnel for dielectrics differ. For `metallic = 1` the two define
//! the same specular lobe (pinned by python/tests/test_mitsuba_principled.py).

use crate::generic::{BsdfOf, ParamsOf};
use crate::models::fresnel::schlick::Schlick;
use crate::models::fresnel::FresnelOf;
use crate::models::lambertian::{pdf_cosine_of, sample_cosine};
use crate::models::microfacet::reflected_pdf_of;
use crate::models::microfacet::sample_reflected;
use crate::models::ndf::ggx::Ggx;
use crate::models::ndf::{Distribution, Ndf};
use crate::prelude::*;

const fn unit(name: &'static str, default: f64, flags: ParamFlags) -> ParamSpec {
    ParamSpec::scalar(name, default, 0.0, 1.0, flags)
}

const PARAMS: &[ParamSpec] = &[
    ParamSpec::rgb3(
        "baseColor",
        [0.82, 0.67, 0.16],
        0.0,
        1.0,
        ParamFlags::DIFFUSE_PARAM,
    )
    .describe("base colour"),
    unit("metallic", 0.0, ParamFlags::SPECULAR_PARAM).describe("metallic blend"),
    unit("subsurface", 0.0, ParamFlags::DIFFUSE_PARAM).describe("subsurface blend"),
    unit("specular", 0.5, ParamFlags::SPECULAR_PARAM).describe("specular amount (0.5: R0 = 0.04)"),
    unit(
        "roughness",
        0.5,
        ParamFlags::SPECULAR_PARAM.union(ParamFlags::ROUGHNESS),
    )
    .describe("perceptual roughness r (α = r²)"),
    unit("specularTint", 0.0, ParamFlags::SPECULAR_PARAM).describe("specular tint towards base"),
    unit("anisotropic", 0.0, ParamFlags::SPECULAR_PARAM).describe("anisotropy"),
    unit("sheen", 0.0, ParamFlags::DIFFUSE_PARAM).describe("sheen amount"),
    unit("sheenTint", 0.5, ParamFlags::DIFFUSE_PARAM).describe("sheen tint towards base"),
    unit("clearcoat", 0.0, ParamFlags::SPECULAR_PARAM).describe("clearcoat amount"),
    unit("clearcoatGloss", 1.0, ParamFlags::SPECULAR_PARAM).describe("clearcoat gloss"),
];

/// Schlick's weight (1 − x)⁵ for x clamped to [0, 1].
#[inline]
fn schlick_weight<T: Real>(x: T) -> T {
    let m = clamp_of(T::from(1.0) - x, 0.0, 1.0);
    let m2 = m * m;
    m2 * m2 * m
}

#[inline]
fn mix<T: Real>(a: Rgb<T>, b: Rgb<T>, t: T) -> Rgb<T> {
    a * (T::from(1.0) - t) + b * t
}

fn luminance<T: Real>(c: Rgb<T>) -> T {
    let [r, g, b] = c.0;
    r * 0.3 + g * 0.6 + b * 0.1
}

/// Burley's GTR1 ("Berry") distribution of the clearcoat, 0.001 ≤ α < 1.
#[derive(Debug, Clone, Copy)]
struct Gtr1<T = f64> {
    alpha: T,
}

impl<T: Real> Gtr1<T> {
    fn d(&self, m: V3<T>) -> T {
        let a2 = self.alpha * self.alpha;
        let d = (a2 - 1.0) / (a2.ln() * PI * ((a2 - 1.0) * m.z * m.z + 1.0));
        T::select(m.z.le(0.0), T::from(0.0), d)
    }
}

impl Gtr1 {
    /// A normal with density D(m) m.z: cos²θ = (1 − α^(2(1 − u0)))/(1 − α²), φ = 2π u1.
    fn sample(&self, u: [f64; 2]) -> DVec3 {
        let a2 = self.alpha * self.alpha;
        let cos2 = ((1.0 - a2.powf(1.0 - u[0])) / (1.0 - a2)).clamp(0.0, 1.0);
        let (sin, cos) = ((1.0 - cos2).sqrt(), cos2.sqrt());
        let phi = 2.0 * PI * u[1];
        DVec3::new(sin * phi.cos(), sin * phi.sin(), cos)
    }
}

/// The lobes in sampling order (2 is the clearcoat).
const DIFFUSE: usize = 0;
const SPEC: usize = 1;

/// Disney's principled BRDF over the number type `T` (f64 by default).
#[derive(Debug, Clone)]
pub struct DisneyPrincipled<T = f64> {
    values: Vec<ParamValue>,
    base: Rgb<T>,
    metallic: T,
    subsurface: T,
    roughness: T,
    sheen: Rgb<T>,
    clearcoat: T,
    /// Schlick's Fresnel of the specular lobe, R0 = C_s0.
    fresnel: Schlick<T>,
    ggx: Ggx<T>,
    coat: Gtr1<T>,
    coat_masking: Ggx<T>,
    /// Unnormalised lobe selection weights (diffuse, specular, clearcoat).
    weights: [T; 3],
}

impl<T: Real> DisneyPrincipled<T> {
    pub fn new(p: &dyn ParamsOf<T>) -> Self {
        let s = |n: &str| clamp_of(p.scalar_of(n), 0.0, 1.0);
        let (zero, one) = (T::from(0.0), Rgb::splat(T::from(1.0)));
        let base = p.rgb_of("baseColor").map(|v| v.max(zero));
        let lum = luminance(base);
        let tint = Rgb::select(lum.gt(0.0), base / lum, one);
        let (metallic, r) = (s("metallic"), s("roughness"));
        let spec0 = mix(
            mix(one, tint, s("specularTint")) * (s("specular") * 0.08),
            base,
            metallic,
        );
        let sheen = mix(one, tint, s("sheenTint")) * (s("sheen") * (T::from(1.0) - metallic));
        let aspect = (T::from(1.0) - s("anisotropic") * 0.9).sqrt();
        let floor = T::from(0.001);
        let ggx = Ggx::anisotropic((r * r / aspect).max(floor), (r * r * aspect).max(floor));
        let clearcoat = s("clearcoat");
        let gloss = s("clearcoatGloss");
        let min_weight = T::from(0.02);
        // Rough albedos: a lobe that can reflect gets a share, so every lobe is reachable.
        let weights = [
            (T::from(1.0) - metallic) * (lum + luminance(sheen)).max(min_weight),
            luminance(mix(spec0, one, T::from(0.1))).max(min_weight),
            clearcoat * 0.25 * 0.1,
        ];
        DisneyPrincipled {
            values: p.params().values().to_vec(),
            base,
            metallic,
            subsurface: s("subsurface"),
            roughness: r,
            sheen,
            clearcoat,
            fresnel: Schlick { r0: spec0 },
            ggx,
            coat: Gtr1 {
                alpha: (T::from(1.0) - gloss) * 0.1 + gloss * 0.001,
            },
            coat_masking: Ggx::isotropic(T::from(0.25)),
            weights,
        }
    }

    /// The selection probabilities of the lobes that component `c` includes.
    fn probabilities(&self, c: Component) -> [T; 3] {
        let on = [c.has_diffuse(), c.has_specular(), c.has_specular()];
        let zero = T::from(0.0);
        let w: [T; 3] = std::array::from_fn(|k| if on[k] { self.weights[k] } else { zero });
        // f64's iterator sum: from −0, in order.
        let total = w.iter().fold(T::from(-0.0), |a, &b| a + b);
        let positive = total.gt(0.0);
        w.map(|v| T::select(positive, v / total, zero))
    }

    fn eval_diffuse(&self, wi: V3<T>, wo: V3<T>, l: T) -> Rgb<T> {
        let one = T::from(1.0);
        let (fl, fv) = (schlick_weight(wi.z), schlick_weight(wo.z));
        let rl2 = l * l * self.roughness;
        let fd90 = rl2 * 2.0 + 0.5;
        let fd = ((fd90 - 1.0) * fl + 1.0) * ((fd90 - 1.0) * fv + 1.0);
        let fss = ((rl2 - 1.0) * fl + 1.0) * ((rl2 - 1.0) * fv + 1.0);
        let ss = (fss * (one / (wi.z + wo.z) - 0.5) + 0.5) * 1.25;
        let diffuse = fd + (ss - fd) * self.subsurface;
        self.base * (diffuse * (one - self.metallic) / PI) + self.sheen * schlick_weight(l)
    }

    fn eval_specular(&self, wi: V3<T>, wo: V3<T>, h: V3<T>, l: T) -> Rgb<T> {
        let fh = schlick_weight(l);
        let spec = self.ggx.d_of(h) * self.ggx.g1_of(wi, h) * self.ggx.g1_of(wo, h);
        let f = self.fresnel.fresnel(l) * div_by_product(spec * 0.25, wi.z, wo.z);
        let coated = self.clearcoat.gt(0.0);
        if !coated.any() {
            return f;
        }
        let g = self.coat_masking.g1_of(wi, h) * self.coat_masking.g1_of(wo, h);
        let fc = fh * 0.96 + 0.04;
        let coat = self.clearcoat * 0.0625 * self.coat.d(h) * fc * g;
        Rgb::select(coated, f + Rgb::splat(div_by_product(coat, wi.z, wo.z)), f)
    }

    fn lobe_pdf(&self, lobe: usize, wi: V3<T>, wo: V3<T>) -> T {
        match lobe {
            DIFFUSE => pdf_cosine_of(wi, wo),
            SPEC => reflected_pdf_of(wi, wo, |wo, h| self.ggx.pdf_of(wo, h)),
            _ => reflected_pdf_of(wi, wo, |_, h| self.coat.d(h) * h.z),
        }
    }
}

impl DisneyPrincipled {
    fn build(p: &Params, _: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
        Ok(Box::new(Self::new(p)))
    }

    fn sample_lobe(&self, lobe: usize, wo: DVec3, u: [f64; 2]) -> Option<DVec3> {
        let s = match lobe {
            DIFFUSE => sample_cosine(wo, u),
            SPEC => sample_reflected(wo, u, |wo, u| self.ggx.sample(wo, u), |_| 0.0),
            _ => sample_reflected(wo, u, |_, u| self.coat.sample(u), |_| 0.0),
        };
        s.map(|s| s.direction)
    }
}

impl<T: Real> BsdfOf<T> for DisneyPrincipled<T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let above = !(wi.z.le(0.0) | wo.z.le(0.0));
        if !above.any() {
            return Rgb::zero();
        }
        let h = wi.halfway(wo);
        // i·h and o·h agree up to round-off: their mean keeps eval reciprocal.
        let l = clamp_of((wi.dot(h) + wo.dot(h)) * 0.5, 0.0, 1.0);
        let mut f = Rgb::zero();
        if c.has_diffuse() {
            f = f + self.eval_diffuse(wi, wo, l);
        }
        if c.has_specular() {
            f = f + self.eval_specular(wi, wo, h, l);
        }
        Rgb::select(above, f.map(saturate), Rgb::zero())
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> T {
        let p = self.probabilities(c);
        let mut sum = T::from(-0.0);
        for (k, &pk) in p.iter().enumerate() {
            let on = pk.gt(0.0);
            if on.any() {
                sum = T::select(on, sum + pk * self.lobe_pdf(k, wi, wo), sum);
            }
        }
        sum
    }
    fn reflectance_of(&self, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let above = !wo.z.le(0.0);
        if !above.any() {
            return Rgb::zero();
        }
        let fo = schlick_weight(wo.z);
        let mut r = Rgb::zero();
        if c.has_diffuse() {
            r = r + (self.base * (T::from(1.0) - self.metallic) + self.sheen * fo);
        }
        if c.has_specular() {
            r = r + self.fresnel.fresnel(wo.z);
            r = r + Rgb::splat(self.clearcoat * 0.25 * (fo * 0.96 + 0.04));
        }
        Rgb::select(above, r, Rgb::zero())
    }
}

impl Bsdf for DisneyPrincipled {
    fn name(&self) -> &'static str {
        "DisneyPrincipled"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.values.clone()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        crate::generic::eval_f64(self, wi, wo, c, unit)
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        if !valid_u(u) || wo.z <= 0.0 {
            return None;
        }
        let p = self.probabilities(c);
        // Pick a lobe with u0 and stretch the rest of u0 back over [0, 1).
        let mut start = 0.0;
        let mut lobe = None;
        for (k, &pk) in p.iter().enumerate() {
            if pk > 0.0 && (u[0] < start + pk || start + pk >= 1.0) {
                lobe = Some((k, ((u[0] - start) / pk).clamp(0.0, 1.0)));
                break;
            }
            start += pk;
        }
        let (k, u0) = lobe?;
        let wi = self.sample_lobe(k, wo, [u0, u[1]])?;
        Some(BsdfSample {
            direction: wi,
            pdf: self.pdf(wi, wo, c, unit),
            component: if k == DIFFUSE {
                Component::DIFFUSE
            } else {
                Component::SPECULAR
            },
        })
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
        name: "DisneyPrincipled",
        description: "Disney's principled BRDF (diffuse with subsurface, sheen, anisotropic GGX specular, clearcoat)",
        citation: "Burley 2012, Physically-Based Shading at Disney, SIGGRAPH course notes",
        params: PARAMS,
        build: DisneyPrincipled::build,
        differentiable: Some(|p, _| Ok(Box::new(DisneyPrincipled::new(p)))),
        anisotropic: true,
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::*;

    fn disney(s: &str) -> Box<dyn Bsdf> {
        model(&format!("DisneyPrincipled({s})"))
    }

    /// Every lobe switched on, anisotropic, tinted (also in tests/check_disney_full.rs, which
    /// runs every check on it: models do not import the tools).
    const FULL: &str = "baseColor = [0.7, 0.3, 0.1], metallic = 0.3, subsurface = 0.6, \
        specular = 0.7, roughness = 0.4, specularTint = 0.5, anisotropic = 0.8, sheen = 1, \
        sheenTint = 0.5, clearcoat = 1, clearcoatGloss = 0.6";

    #[test]
    fn eval_follows_burleys_shader_term_by_term() {
        // Burley's disney.brdf, written out for one direction pair with every lobe on.
        let b = disney(FULL);
        let (i, o) = (
            DVec3::new(0.3, -0.2, 0.9).normalize(),
            DVec3::new(-0.5, 0.1, 0.7).normalize(),
        );
        let h = (i + o).normalize();
        let (nl, nv, nh, lh) = (i.z, o.z, h.z, i.dot(h));
        let w = |x: f64| (1.0 - x).powi(5);
        let base = [0.7, 0.3, 0.1];
        let lum = 0.3 * 0.7 + 0.6 * 0.3 + 0.1 * 0.1;
        let (metallic, subsurface, specular, r) = (0.3, 0.6, 0.7, 0.4);
        let (spec_tint, aniso, sheen, sheen_tint, cc, gloss) = (0.5, 0.8, 1.0, 0.5, 1.0, 0.6);
        let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
        let (fl, fv, fh) = (w(nl), w(nv), w(lh));
        let fd90 = 0.5 + 2.0 * lh * lh * r;
        let fd = lerp(1.0, fd90, fl) * lerp(1.0, fd90, fv);
        let fss90 = lh * lh * r;
        let fss = lerp(1.0, fss90, fl) * lerp(1.0, fss90, fv);
        let ss = 1.25 * (fss * (1.0 / (nl + nv) - 0.5) + 0.5);
        let aspect = (1.0 - aniso * 0.9f64).sqrt();
        let (ax, ay) = ((r * r / aspect).max(0.001), (r * r * aspect).max(0.001));
        let ds = 1.0 / (PI * ax * ay * ((h.x / ax).powi(2) + (h.y / ay).powi(2) + nh * nh).powi(2));
        let g_aniso =
            |v: DVec3| 1.0 / (v.z + ((v.x * ax).powi(2) + (v.y * ay).powi(2) + v.z * v.z).sqrt());
        let gs = g_aniso(i) * g_aniso(o);
        let g_iso = |n: f64, a: f64| 1.0 / (n + (a * a + n * n - a * a * n * n).sqrt());
        let gr = g_iso(nl, 0.25) * g_iso(nv, 0.25);
        let a = lerp(0.1, 0.001, gloss);
        let dr = (a * a - 1.0) / (PI * (a * a).ln() * (1.0 + (a * a - 1.0) * nh * nh));
        let fr = lerp(0.04, 1.0, fh);
        for (ch, &base) in base.iter().enumerate() {
            let tint = base / lum;
            let cspec0 = lerp(specular * 0.08 * lerp(1.0, tint, spec_tint), base, metallic);
            let fs = lerp(cspec0, 1.0, fh);
            let fsheen = fh * sheen * lerp(1.0, tint, sheen_tint);
            let diffuse = (lerp(fd, ss, subsurface) * base / PI + fsheen) * (1.0 - metallic);
            let spec = gs * fs * ds + 0.25 * cc * gr * fr * dr;
            let f = b.eval(i, o, Component::ALL, TransportMode::Radiance).0[ch];
            assert!(
                rel_close(f, diffuse + spec, 1e-12),
                "{ch}: {f} vs {}",
                diffuse + spec
            );
            let d = b.eval(i, o, Component::DIFFUSE, TransportMode::Radiance).0[ch];
            assert!(rel_close(d, diffuse, 1e-12), "{ch}: {d} vs {diffuse}");
        }
    }

    #[test]
    fn every_lobe_samples_its_pdf() {
        for s in [
            FULL,
            "metallic = 1, roughness = 0.3",
            "roughness = 0.2, clearcoat = 1, clearcoatGloss = 0.5",
            "baseColor = 0, sheen = 1",
        ] {
            let b = disney(s);
            assert_sample_pdf_consistent(b.as_ref(), 2000, 7);
            for (k, wo) in views().into_iter().enumerate() {
                let r = bsdf_chi2(b.as_ref(), wo, 200_000, 900 + k as u64);
                assert!(r.passes(), "{s} at {wo:?}: {r:?}");
            }
        }
    }

    #[test]
    fn energy_stays_below_one_except_burleys_rough_white_diffuse() {
        let albedo = |b: &dyn Bsdf, z: f64| {
            let f = |i, o| b.eval(i, o, Component::ALL, TransportMode::Radiance);
            max_albedo(f, out_direction(z, 0.4))
        };
        for s in [FULL, "metallic = 1, baseColor = 1, roughness = 0.2"] {
            let b = disney(s);
            for z in [1.0, 0.7, 0.3] {
                let (a, err) = albedo(b.as_ref(), z);
                assert!(a <= 1.0 + err, "{s} at {z}: {a}");
            }
        }
        // Burley's diffuse is not energy conserving by design: its grazing retro-reflection
        // (F_d90 = 1/2 + 2 l² r) takes a white, rough surface above 1 (1.18 at 73°), as in
        // the paper's shader. Pinned, so that a change of the lobe is seen.
        let white = disney("baseColor = 1, roughness = 1");
        let (a, _) = albedo(white.as_ref(), 0.3);
        assert!(a > 1.1 && a < 1.25, "{a}");
        // A white metal loses only what single scattering loses.
        let metal = disney("metallic = 1, baseColor = 1, roughness = 0.2");
        let (a, _) = albedo(metal.as_ref(), 1.0);
        assert!(a > 0.95 && a <= 1.0, "{a}");
    }

    #[test]
    fn metallic_one_is_a_pure_specular_lobe() {
        let b = disney("metallic = 1, sheen = 1, subsurface = 1");
        let (i, o) = spec_directions();
        assert!(b
            .eval(i, o, Component::DIFFUSE, TransportMode::Radiance)
            .is_zero());
        // Nothing to sample in the diffuse component: no diffuse draws, no density.
        assert_eq!(
            b.pdf(i, o, Component::DIFFUSE, TransportMode::Radiance),
            0.0
        );
        assert!(b
            .sample(o, [0.3, 0.6], Component::DIFFUSE, TransportMode::Radiance)
            .is_none());
        assert!(
            b.eval(i, o, Component::SPECULAR, TransportMode::Radiance)
                .r()
                > 0.0
        );
    }
}
