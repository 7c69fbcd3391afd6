//! The He et al. 1991 BRDF, directional-specular term (shared physics of He, HeWestin,
//! HeHolzschuch and NganHe).
//!
//! X. D. He, K. E. Torrance, F. X. Sillion, D. P. Greenberg, 1991, "A Comprehensive Physical
//! Model for Light Reflection", SIGGRAPH '91 (Computer Graphics 25(4)), with the errata and
//! notes of N. Holzschuch and R. Pacanowski ("Demystifying the He-Torrance-Sillion-Greenberg
//! BRDF") and the reference code of Westin et al., as BBM combines them.
//!
//! f(i, o) = F(η, cos θ_h) · S(i, o) · G(i, o) · D(i, o) / (π i.z o.z) for i.z, o.z > 0, with
//! cos θ_h = √((1 + i·o)/2), σ0 = `roughness`, τ = `autocorrelation` (both in µm) and λ the
//! wavelength of each RGB channel, (0.645, 0.526, 0.444) µm:
//!
//! * S = S1(i)·S1(o) (eqs. 24–25): x = τ cot θ/(2σ0), E = ½ erfc(x),
//!   Λ = e/(2√π x) − E with e = 1 (paper) or exp(−x²) (errata), S1 = (1 − E)/(Λ + 1);
//!   S1 = 1 for σ0 < eps.
//! * G (eq. 76) = (v·v/v_z)² · [(s_r·k_i)² + (p_r·k_i)²][(s_i·k_r)² + (p_i·k_r)²]/|k_i×k_r|⁴
//!   with v = i + o, k_i = −i, k_r = o. Since (s, p, k) is orthonormal, each bracket is
//!   sin²θ_k (1 − (k_i·k_r)²), so G = (v·v/v_z)² exactly; bbm evaluates this form, which is
//!   also the limit where BBM's literal form is 0/0 (i or o at the normal: NaN in BBM).
//!   As BBM, G = 1 where (1 − (i·o)²)² ≤ eps.
//! * σ, the effective roughness (eqs. 80–83): K(t) = t erfc(τ/(2σ0 t)) for t = tan θ > eps,
//!   f0 = (K_i + K_o)/√(8π); solve x e^{x²/2} = f0 with 4 Newton steps from x = f0 (f0 ≤ 1)
//!   or √(2 ln f0); σ = σ0/√(1 + x²) (0 for σ0 ≤ eps).
//! * D (eqs. 78–79): g = (2πσ(i.z + o.z)/λ)², v_xy² = |i_xy + o_xy|²,
//!   D = π²τ²/(4λ²) · Σ_{m≥1} gᵐ/(m!·m) · exp(−g − E_b/m) with E_b = v_xy²τ²π²/λ²: the paper's
//!   v_xy²τ²/4 with v = k(k_r − k_i), k = 2π/λ (eq. 84), which Westin et al. write out and BBM's
//!   `Regular` form drops (there the lobe is 4π²/λ² wider than its normalisation assumes and
//!   He() reflects up to 6 times the incident energy). The series is summed per channel to a
//!   relative accuracy of eps ([`series`]); above g = `rough_threshold` (smallest channel) it is
//!   blended linearly, over one unit of g, into Beckmann's rough approximation exp(−E_b/g)/g.
//!   D = 0 for σ0 = 0 (the delta-specular term is not modelled).
//!
//! Sampling: the tabulated half-vector sampler ([`crate::models::tabulated`]) on Σ_rgb f(h, h).
//! reflectance(o) = F(η, o.z)·4/π (a rough placeholder, as BBM).
//!
//! The three variants differ only in [`Variant`] (eq. 25's exponential, the rough threshold);
//! NganHe is the Westin variant with a real (Cook) Fresnel term and an albedo scale.
//! Where bbm differs from BBM (eq. 78's exponent, the series' stopping rule, HeHolzschuch's
//! 10 terms): docs/deviations.md, "He family: eq. 78"; `bbm_rules` keeps BBM's form for the
//! test that shows those are the only differences.

// NaN-safe tests (`!(x > 0.0)` is true for NaN) are deliberate here.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

#[allow(clippy::module_inception)]
pub mod he;
pub mod heholzschuch;
pub mod hewestin;
pub mod nganhe;
pub mod series;

use crate::math::special;
use crate::models::common_params::{ETA, SPECULAR_ALBEDO};
use crate::models::fresnel::Fresnel;
use crate::models::tabulated::TabulatedSampler;
use crate::prelude::*;

/// Values of f below this are not worth summing eq. 78's series for: each channel of f is
/// within max(eps·f, F_ABSOLUTE) of its exact value.
pub const F_ABSOLUTE: f64 = 1e-30;

/// Wavelength of the R, G and B channels in µm (BBM's floatRGB configuration).
pub const WAVELENGTH: [f64; 3] = [0.645, 0.526, 0.444];

/// The formula choices that distinguish the He variants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variant {
    /// Include the errata's exp(−x²) in Λ (eq. 25).
    pub eq25_exp: bool,
    /// g above which the rough approximation is blended in (over one unit of g).
    pub rough_threshold: f64,
}

/// g above which HeHolzschuch, which otherwise sums the series at any roughness, takes
/// Beckmann's rough limit instead: the series would need more than ~3500 terms there
/// (11√g), and the limit's relative error is below 1e-4 (see the tests).
pub const SERIES_LIMIT: f64 = 1e5;

/// He et al. as published (no exponential in eq. 25).
pub const HE: Variant = Variant {
    eq25_exp: false,
    rough_threshold: 18.0,
};

/// Westin et al.'s implementation (errata exponential).
pub const HE_WESTIN: Variant = Variant {
    eq25_exp: true,
    rough_threshold: 18.0,
};

/// Holzschuch and Pacanowski's implementation (errata exponential, the series without the
/// rough approximation, summed until it has converged rather than to BBM's 10 terms).
pub const HE_HOLZSCHUCH: Variant = Variant {
    eq25_exp: true,
    rough_threshold: SERIES_LIMIT,
};

const ROUGHNESS: ParamSpec = ParamSpec::scalar(
    "roughness",
    0.18,
    0.0,
    FLT_MAX,
    ParamFlags::SPECULAR_PARAM.union(ParamFlags::ROUGHNESS),
)
.typical(0.0, 10.0)
.describe("surface height deviation σ0 (µm)");

const AUTOCORRELATION: ParamSpec = ParamSpec::scalar(
    "autocorrelation",
    3.0,
    0.0,
    FLT_MAX,
    ParamFlags::SPECULAR_PARAM.union(ParamFlags::ROUGHNESS),
)
.typical(0.0, 110.0)
.describe("surface autocorrelation length τ (µm)");

/// Parameters of He, HeWestin and HeHolzschuch (complex index per channel).
pub const COMPLEX_PARAMS: &[ParamSpec] = &[
    ROUGHNESS,
    AUTOCORRELATION,
    ParamSpec::complex_rgb(
        "eta",
        [1.3, 0.0],
        [0.1, 0.0],
        [5.0, 10.0],
        ParamFlags::SPECULAR_PARAM.union(ParamFlags::FRESNEL),
    )
    .describe("complex index of refraction n + ik per channel"),
];

/// Parameters of NganHe (albedo scale, real index of refraction).
pub const NGAN_PARAMS: &[ParamSpec] = &[SPECULAR_ALBEDO, ROUGHNESS, AUTOCORRELATION, ETA];

/// The He directional-specular BRDF with a Fresnel term `F`, sampled with the tabulated
/// half-vector sampler.
#[derive(Debug, Clone)]
pub struct HeBase<F> {
    /// Registered name.
    pub name: &'static str,
    /// Parameter values in table order (for printing).
    pub values: Vec<ParamValue>,
    /// σ0 (µm).
    pub roughness: f64,
    /// τ (µm).
    pub autocorrelation: f64,
    pub fresnel: F,
    pub variant: Variant,
    sampler: TabulatedSampler,
}

/// What the shadowing (eqs. 24–25) and the effective roughness (eq. 80) need of one
/// direction.
struct Side {
    /// S1(v)/v.z.
    s1_over_cos: f64,
    /// K(tan θ) = tan θ·erfc(τ cot θ/(2σ0)).
    k: f64,
}

/// Beyond this x = τ cot θ/(2σ0), erfc(x) < 2.2e-17 and e^{−x²} < 2.4e-16 are negligible
/// wherever a direction uses them, and are taken as 0 (two library exponentials and a
/// rational approximation saved for most of a sphere's pixels): in S1 (eqs. 24–25), 1 − ½erfc
/// is 1 in f64 and e^{−x²} adds below 1.1e-17 relative to (1 − ½erfc)·v.z; in σ (eq. 80),
/// K = tan θ·erfc(x) = τ/(2σ0 x)·erfc(x) < 1.8e-18·τ/σ0 changes f0 = (K_i + K_o)/√(8π) by
/// less than that, and σ by about as much relative (below 1e-14 for τ/σ0 up to 10⁴; T by
/// g times that, far below the series' tolerance).
const NEGLIGIBLE_X: f64 = 6.0;

/// erfc for x ≥ 0 as [`HeBase::side`] needs it: 0 beyond [`NEGLIGIBLE_X`] (also for +∞).
fn erfc(x: f64) -> f64 {
    if x > NEGLIGIBLE_X {
        0.0
    } else {
        special::erfc(x)
    }
}

/// Fresnel reflectance with non-finite values (0/0 at exactly grazing incidence for some
/// indices) replaced by the grazing limit 1.
fn fresnel_at<F: Fresnel>(f: &F, c: f64) -> Spectrum {
    f.eval(c).map(|x| if x.is_finite() { x } else { 1.0 })
}

impl<F: Fresnel> HeBase<F> {
    pub fn new(
        name: &'static str,
        values: Vec<ParamValue>,
        roughness: f64,
        autocorrelation: f64,
        fresnel: F,
        variant: Variant,
    ) -> Self {
        HeBase {
            name,
            values,
            roughness,
            autocorrelation,
            fresnel,
            variant,
            sampler: TabulatedSampler::new(),
        }
    }

    /// S1(v)/v.z (eqs. 24–25 divided by the cosine), for σ0 > eps and v.z > 0, written so that
    /// it stays finite at grazing angles: with s = sin θ and x = τ v.z/(2σ0 s),
    /// (Λ + 1)·v.z = σ0 s e/(√π τ) + (1 − E) v.z.
    pub fn s1_over_cos(&self, v: DVec3) -> f64 {
        self.side(v).s1_over_cos
    }

    /// S1(v)/v.z and eq. 80's K(tan θ) of one direction: both take erfc(τ cot θ/(2σ0)), so
    /// it is computed once.
    fn side(&self, v: DVec3) -> Side {
        let (s0, tau) = (self.roughness, self.autocorrelation);
        if s0 < EPS {
            return Side {
                s1_over_cos: 1.0 / v.z,
                k: 0.0,
            };
        }
        let s = spherical::sin_theta(v);
        let x = tau * v.z / (2.0 * s0 * s); // τ cot θ/(2σ0); +∞ at the normal
        let erfc_x = erfc(x);
        let e_half = 0.5 * erfc_x;
        let e = if !self.variant.eq25_exp {
            1.0
        } else if x > NEGLIGIBLE_X {
            0.0
        } else {
            (-x * x).exp()
        };
        let first = s0 * s * e / (PI.sqrt() * tau); // z/(2√π x)·e
        let r = (1.0 - e_half) / (first + (1.0 - e_half) * v.z);
        let t = s / v.z;
        Side {
            s1_over_cos: if r.is_finite() { r } else { 0.0 },
            // K(t) = t erfc(τ/(2σ0 t)) (eq. 80) for t > eps.
            k: if t > EPS { t * erfc_x } else { 0.0 },
        }
    }

    /// The shadowing term S1(v) itself (eqs. 24–25).
    pub fn s1(&self, v: DVec3) -> f64 {
        if self.roughness < EPS {
            1.0
        } else {
            self.s1_over_cos(v) * v.z
        }
    }

    /// Effective roughness σ (eqs. 80–83).
    pub fn sigma(&self, i: DVec3, o: DVec3) -> f64 {
        self.sigma_from(self.side(i).k, self.side(o).k)
    }

    /// σ from the two directions' K(tan θ) (eq. 80).
    fn sigma_from(&self, k_i: f64, k_o: f64) -> f64 {
        let s0 = self.roughness;
        if !(s0 > EPS) {
            return 0.0;
        }
        let f0 = (k_i + k_o) / (8.0 * PI).sqrt();
        if !f0.is_finite() {
            // x → ∞ as f0 → ∞.
            return 0.0;
        }
        let mut x = if f0 <= 1.0 {
            f0
        } else {
            safe_sqrt(2.0 * f0.ln())
        };
        for _ in 0..4 {
            // Newton on x e^{x²/2} − f0 with derivative (1 + x²) e^{x²/2}, divided through by
            // e^{x²/2} (same step, no overflow).
            x -= (x - f0 * (-0.5 * x * x).exp()) / (1.0 + x * x);
        }
        s0 / safe_sqrt(1.0 + x * x)
    }

    /// The series / rough-approximation part of D per channel, without the factor
    /// π²τ²/(4λ²), for the effective roughness `sigma`: returns (T, T/v_z²) where
    /// v_z = i.z + o.z (the second stays finite when v_z is tiny, where G = (v·v/v_z)² is
    /// huge); T only `with_t` (0 otherwise). Each channel's T/v_z² is within
    /// max(eps relative, `abs`) of the full series.
    fn d_series(
        &self,
        i: DVec3,
        o: DVec3,
        sigma: f64,
        abs: [f64; 3],
        with_t: bool,
    ) -> ([f64; 3], [f64; 3]) {
        let vz = i.z + o.z;
        let ln_vz2 = 2.0 * vz.ln();
        let vxy2 = (i.truncate() + o.truncate()).length_squared();
        let tau2 = self.autocorrelation * self.autocorrelation;
        // g = (2πσ v_z/λ)² (eq. 79) in log space, and the exponent base E = v_xy²τ²/4 with the
        // paper's v = k(k_r − k_i), k = 2π/λ: E = v_xy²τ²π²/λ² (eq. 78).
        // (ln(2π/λ) is folded to a constant: one logarithm per evaluation, not three.)
        let ln_sigma = sigma.ln();
        let ln_g: [f64; 3] =
            std::array::from_fn(|c| 2.0 * (ln_sigma + (2.0 * PI / WAVELENGTH[c]).ln()) + ln_vz2);
        let g: [f64; 3] = std::array::from_fn(|c| (2.0 * PI * sigma * vz / WAVELENGTH[c]).powi(2));
        let eb: [f64; 3] =
            std::array::from_fn(|c| vxy2 * tau2 * PI * PI / (WAVELENGTH[c] * WAVELENGTH[c]));
        let gmin = g[0].min(g[1]).min(g[2]);
        let thr = self.variant.rough_threshold;

        // Rough approximation (Beckmann 1963, eq. 47) and its blending weight.
        let mut rough = [0.0; 3];
        let mut weight = 0.0;
        if gmin > thr {
            for c in 0..3 {
                rough[c] = (-eb[c] / g[c]).exp() / g[c];
            }
            weight = (gmin - thr).clamp(0.0, 1.0);
        }

        // Eq. 78's series, each channel to its own tolerance.
        let mut sum = [0.0; 3];
        let mut sum_q = [0.0; 3];
        if !(gmin - 1.0 > thr) {
            let sums: [series::Sum; 3] = series::sum_many(
                std::array::from_fn(|c| series::Terms {
                    ln_g: ln_g[c],
                    g: g[c],
                    e: eb[c],
                    abs: abs[c],
                }),
                ln_vz2,
            );
            for c in 0..3 {
                if with_t {
                    sum[c] = sums[c].value();
                }
                sum_q[c] = sums[c].q;
            }
        }
        let mut t = [0.0; 3];
        let mut tq = [0.0; 3];
        for c in 0..3 {
            t[c] = sum[c] + weight * (rough[c] - sum[c]);
            tq[c] = sum_q[c] + weight * (rough[c] / (vz * vz) - sum_q[c]);
        }
        (t, tq)
    }

    /// The distribution term D (eqs. 78–79) per channel.
    pub fn d(&self, i: DVec3, o: DVec3) -> Spectrum {
        let (t, _) = self.d_series(i, o, self.sigma(i, o), [0.0; 3], true);
        let tau2 = self.autocorrelation * self.autocorrelation;
        Spectrum(std::array::from_fn(|c| {
            PI * PI * tau2 / (4.0 * WAVELENGTH[c] * WAVELENGTH[c]) * t[c]
        }))
    }

    /// The geometrical factor G (eq. 76), in its exact simplified form (v·v/v_z)².
    pub fn g(&self, i: DVec3, o: DVec3) -> f64 {
        let v = i + o;
        (v.length_squared() / v.z).powi(2)
    }

    /// The BRDF value for the specular component (no cosine), with eq. 76's G in its exact
    /// form everywhere (continuous at the retro-reflection i = o).
    pub fn brdf(&self, i: DVec3, o: DVec3) -> Spectrum {
        self.brdf_with(i, o, false)
    }

    /// The BRDF; with `bbm_retro_rule`, G = 1 where (1 − (i·o)²)² ≤ eps, as BBM does. The
    /// sampling tables are built with BBM's rule (they evaluate f(h, h), always in that cone),
    /// so bbm draws the same directions as BBM; the table is only a proposal density.
    fn brdf_with(&self, i: DVec3, o: DVec3, bbm_retro_rule: bool) -> Spectrum {
        self.brdf_from(i, o, bbm_retro_rule, |i, o, sigma, abs| {
            self.d_series(i, o, sigma, abs, false)
        })
    }

    /// The BRDF from F, S, G and a D series `series(i, o, σ, abs)` = (T, T/v_z²), whose
    /// T/v_z² needs an absolute accuracy of `abs` per channel (what makes f accurate to
    /// [`F_ABSOLUTE`]) besides the relative one.
    fn brdf_from(
        &self,
        i: DVec3,
        o: DVec3,
        bbm_retro_rule: bool,
        series: impl Fn(DVec3, DVec3, f64, [f64; 3]) -> ([f64; 3], [f64; 3]),
    ) -> Spectrum {
        if !(i.z > 0.0 && o.z > 0.0 && self.roughness > EPS) {
            // σ0 ≤ eps: σ = 0, g = 0 and the series vanishes (D = 0).
            return Spectrum::ZERO;
        }
        let tau2 = self.autocorrelation * self.autocorrelation;
        if tau2 == 0.0 {
            return Spectrum::ZERO; // D's factor π²τ²/(4λ²) is 0
        }
        let k = i.dot(o);
        let unit_g = bbm_retro_rule && (1.0 - k * k).powi(2) <= EPS;
        let v = i + o;
        let v4 = v.length_squared().powi(2);
        let (side_i, side_o) = (self.side(i), self.side(o));
        // σ first: its Newton steps are a chain of dependent exponentials, which the Fresnel
        // factor and the scales below, independent of it, fill.
        let sigma = self.sigma_from(side_i.k, side_o.k);
        let f = fresnel_at(&self.fresnel, safe_sqrt((1.0 + k) / 2.0));
        let s = side_i.s1_over_cos * side_o.s1_over_cos / PI;
        let nrm: [f64; 3] =
            std::array::from_fn(|c| PI * PI * tau2 / (4.0 * WAVELENGTH[c] * WAVELENGTH[c]));
        // f = scale · T/v_z² per channel.
        let scale: [f64; 3] = std::array::from_fn(|c| {
            let g = if unit_g { v.z * v.z } else { v4 };
            f[c] * s * nrm[c] * g
        });
        let abs = scale.map(|x| {
            if x > 0.0 {
                F_ABSOLUTE / x
            } else {
                f64::INFINITY
            }
        });
        let (_, tq) = series(i, o, sigma, abs);
        let out = Spectrum(std::array::from_fn(|c| scale[c] * tq[c]));
        if out.is_finite() {
            out
        } else {
            Spectrum::ZERO
        }
    }

    fn backscatter(&self, h: DVec3, c: Component) -> f64 {
        if c.has_specular() {
            self.brdf_with(h, h, true).sum()
        } else {
            0.0
        }
    }
}

impl<F: Fresnel + 'static> Bsdf for HeBase<F> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.values.clone()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if c.has_specular() {
            self.brdf(wi, wo)
        } else {
            Spectrum::ZERO
        }
    }
    fn sample(&self, wo: DVec3, u: [f64; 2], c: Component, _: TransportMode) -> Option<BsdfSample> {
        self.sampler.sample(wo, u, c, |h| self.backscatter(h, c))
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, _: TransportMode) -> f64 {
        self.sampler.pdf(wi, wo, c, |h| self.backscatter(h, c))
    }
    fn reflectance(&self, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if c.has_specular() && wo.z > 0.0 {
            fresnel_at(&self.fresnel, wo.z) * (4.0 / PI)
        } else {
            Spectrum::ZERO
        }
    }
}

/// Build one of the complex-index variants (He, HeWestin, HeHolzschuch).
pub fn build_complex(
    name: &'static str,
    variant: Variant,
    p: &Params,
) -> Result<Box<dyn Bsdf>, ModelError> {
    let (n, k) = p.rgb_pair("eta");
    Ok(Box::new(HeBase::new(
        name,
        p.values().to_vec(),
        p.scalar("roughness"),
        p.scalar("autocorrelation"),
        crate::models::fresnel::complex::Complex { n, k },
        variant,
    )))
}

#[cfg(test)]
mod bbm_rules;
#[cfg(test)]
mod tests;
