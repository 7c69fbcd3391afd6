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
//! Derivatives: the terms are written once over bbm's number type ([`HeBase`] over `T`), so
//! over dual numbers they carry exact derivatives: of eq. 78's series term by term (the
//! terms taken are chosen on the values, [`series`]), of the four Newton steps of eq. 80, of
//! erfc and of the Fresnel term. The pdf's derivative is that of the tabulated sampler's
//! density with its table built over the same numbers (the f64 table bit for bit).
//! Non-smooth points: a change in the number of series terms taken (a jump below the
//! series' relative tolerance), the blend's ends (g = threshold and threshold + 1), the
//! cut-offs (x = 6, σ0 = eps, t = eps) and the table's nodes (the pdf is piecewise linear in
//! the warped angle); the derivative there is the one of the side taken.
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

use crate::generic::{BsdfOf, ParamsOf};
use crate::models::common_params::{ETA, SPECULAR_ALBEDO};
use crate::models::fresnel::{Fresnel, FresnelOf};
use crate::models::tabulated::TabulatedSampler;
use crate::prelude::*;
use series::SeriesReal;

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

/// The He directional-specular BRDF with a Fresnel term `F`, over the number type `T` (f64
/// for values, dual numbers for derivatives), sampled with the tabulated half-vector sampler.
#[derive(Debug, Clone)]
pub struct HeBase<F, T = f64> {
    /// Registered name.
    pub name: &'static str,
    /// Parameter values in table order (for printing).
    pub values: Vec<ParamValue>,
    /// σ0 (µm).
    pub roughness: T,
    /// τ (µm).
    pub autocorrelation: T,
    pub fresnel: F,
    pub variant: Variant,
    sampler: TabulatedSampler<T>,
}

/// What the shadowing (eqs. 24–25) and the effective roughness (eq. 80) need of one
/// direction.
struct Side<T> {
    /// S1(v)/v.z.
    s1_over_cos: T,
    /// K(tan θ) = tan θ·erfc(τ cot θ/(2σ0)).
    k: T,
}

/// Beyond this x = τ cot θ/(2σ0), erfc(x) < 2.2e-17 and e^{−x²} < 2.4e-16 are negligible
/// wherever a direction uses them, and are taken as 0 (two library exponentials and a
/// rational approximation saved for most of a sphere's pixels): in S1 (eqs. 24–25), 1 − ½erfc
/// is 1 in f64 and e^{−x²} adds below 1.1e-17 relative to (1 − ½erfc)·v.z; in σ (eq. 80),
/// K = tan θ·erfc(x) = τ/(2σ0 x)·erfc(x) < 1.8e-18·τ/σ0 changes f0 = (K_i + K_o)/√(8π) by
/// less than that, and σ by about as much relative (below 1e-14 for τ/σ0 up to 10⁴; T by
/// g times that, far below the series' tolerance). (Their derivatives are as negligible.)
const NEGLIGIBLE_X: f64 = 6.0;

/// `f(x)` for x ≤ [`NEGLIGIBLE_X`], 0 beyond (also for +∞), `f` not evaluated where no lane
/// needs it.
#[inline(always)]
fn unless_negligible<T: Real>(x: T, f: impl FnOnce(T) -> T) -> T {
    let far = x.gt(NEGLIGIBLE_X);
    if far.all() {
        return T::from(0.0);
    }
    T::select(far, T::from(0.0), f(x))
}

/// Fresnel reflectance with non-finite values (0/0 at exactly grazing incidence for some
/// indices) replaced by the grazing limit 1.
#[inline(always)]
fn fresnel_at<T: Real, F: FresnelOf<T>>(f: &F, c: T) -> Rgb<T> {
    f.fresnel(c)
        .map(|x| T::select(x.is_finite(), x, T::from(1.0)))
}

/// The factor π²τ²/(4λ²) of D per channel.
#[inline(always)]
fn d_factor<T: Real>(tau2: T) -> [T; 3] {
    std::array::from_fn(|c| tau2 * (PI * PI) / (4.0 * WAVELENGTH[c] * WAVELENGTH[c]))
}

impl<F, T: Real> HeBase<F, T> {
    pub fn new(
        name: &'static str,
        values: Vec<ParamValue>,
        roughness: T,
        autocorrelation: T,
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
}

impl<F: FresnelOf<T>, T: SeriesReal> HeBase<F, T> {
    /// S1(v)/v.z and eq. 80's K(tan θ) of one direction: both take erfc(τ cot θ/(2σ0)), so
    /// it is computed once. S1/v.z (eqs. 24–25 divided by the cosine) is written so that it
    /// stays finite at grazing angles: with s = sin θ and x = τ v.z/(2σ0 s),
    /// (Λ + 1)·v.z = σ0 s e/(√π τ) + (1 − E) v.z.
    #[inline(always)]
    fn side_of(&self, v: V3<T>) -> Side<T> {
        let (s0, tau) = (self.roughness, self.autocorrelation);
        let smooth = s0.lt(EPS);
        let one = T::from(1.0);
        if smooth.all() {
            return Side {
                s1_over_cos: one / v.z,
                k: T::from(0.0),
            };
        }
        // sin θ; 0 at the normal without √0 (whose derivative rule would turn the zero
        // partials of a constant direction, a sampling table's node, into NaN).
        let s2 = (one - v.z * v.z).max(T::from(0.0));
        let s = T::select(s2.gt(0.0), s2.sqrt(), T::from(0.0));
        let x = tau * v.z / (s0 * 2.0 * s); // τ cot θ/(2σ0); +∞ at the normal
        let erfc_x = unless_negligible(x, T::erfc);
        let e_half = erfc_x * 0.5;
        let e = if self.variant.eq25_exp {
            unless_negligible(x, |x| (-x * x).exp())
        } else {
            one
        };
        let first = s0 * s * e / (tau * PI.sqrt()); // z/(2√π x)·e
        let r = (one - e_half) / (first + (one - e_half) * v.z);
        let t = s / v.z;
        let zero = T::from(0.0);
        Side {
            s1_over_cos: T::select(smooth, one / v.z, T::select(r.is_finite(), r, zero)),
            // K(t) = t erfc(τ/(2σ0 t)) (eq. 80) for t > eps.
            k: T::select(t.gt(EPS) & !smooth, t * erfc_x, zero),
        }
    }

    /// σ from the two directions' K(tan θ) (eqs. 80–83): the derivative is that of the
    /// four Newton steps bbm takes.
    #[inline(always)]
    fn sigma_from(&self, k_i: T, k_o: T) -> T {
        let s0 = self.roughness;
        let zero = T::from(0.0);
        let rough = s0.gt(EPS);
        if !rough.any() {
            return zero;
        }
        let f0 = (k_i + k_o) / (8.0 * PI).sqrt();
        // x → ∞ as f0 → ∞: σ = 0.
        let valid = rough & f0.is_finite();
        if !valid.any() {
            return zero;
        }
        let small = f0.le(1.0);
        let mut x = if small.all() {
            f0
        } else {
            T::select(small, f0, (f0.ln() * 2.0).safe_sqrt())
        };
        for _ in 0..4 {
            // Newton on x e^{x²/2} − f0 with derivative (1 + x²) e^{x²/2}, divided through by
            // e^{x²/2} (same step, no overflow).
            x -= (x - f0 * (x * -0.5 * x).exp()) / (x * x + 1.0);
        }
        T::select(valid, s0 / (x * x + 1.0).safe_sqrt(), zero)
    }

    /// The series / rough-approximation part of D per channel, without the factor
    /// π²τ²/(4λ²), for the effective roughness `sigma`: returns (T, T/v_z²) where
    /// v_z = i.z + o.z (the second stays finite when v_z is tiny, where G = (v·v/v_z)² is
    /// huge); T only `with_t` (0 otherwise). Each channel's T/v_z² is within
    /// max(eps relative, `abs`) of the full series.
    fn d_series_of(
        &self,
        i: V3<T>,
        o: V3<T>,
        sigma: T,
        abs: [f64; 3],
        with_t: bool,
    ) -> ([T; 3], [T; 3]) {
        let vz = i.z + o.z;
        let ln_vz2 = vz.ln() * 2.0;
        let (vx, vy) = (i.x + o.x, i.y + o.y);
        let vxy2 = vx * vx + vy * vy;
        let tau2 = self.autocorrelation * self.autocorrelation;
        // g = (2πσ v_z/λ)² (eq. 79) in log space, and the exponent base E = v_xy²τ²/4 with the
        // paper's v = k(k_r − k_i), k = 2π/λ: E = v_xy²τ²π²/λ² (eq. 78).
        // (ln(2π/λ) is folded to a constant: one logarithm per evaluation, not three.)
        let ln_sigma = sigma.ln();
        let ln_g: [T; 3] =
            std::array::from_fn(|c| (ln_sigma + (2.0 * PI / WAVELENGTH[c]).ln()) * 2.0 + ln_vz2);
        let g: [T; 3] = std::array::from_fn(|c| (sigma * (2.0 * PI) * vz / WAVELENGTH[c]).powi(2));
        let eb: [T; 3] =
            std::array::from_fn(|c| vxy2 * tau2 * PI * PI / (WAVELENGTH[c] * WAVELENGTH[c]));
        let gmin = g[0].min(g[1]).min(g[2]);
        let (rough, weight) = self.rough_part(g, eb, gmin);

        // Eq. 78's series, each channel to its own tolerance.
        let zero = T::from(0.0);
        let mut sum = [zero; 3];
        let mut sum_q = [zero; 3];
        let on = !(gmin - 1.0).gt(self.variant.rough_threshold);
        if on.any() {
            let sums: [series::Sum<T>; 3] = series::sum_many(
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
                    sum[c] = T::select(on, sums[c].value(), zero);
                }
                sum_q[c] = T::select(on, sums[c].q, zero);
            }
        }
        let t = std::array::from_fn(|c| sum[c] + weight * (rough[c] - sum[c]));
        let tq = std::array::from_fn(|c| sum_q[c] + weight * (rough[c] / (vz * vz) - sum_q[c]));
        (t, tq)
    }

    /// Beckmann's rough approximation (1963, eq. 47) per channel and its blending weight
    /// (0 up to g = `rough_threshold`, 1 from one unit of g above it).
    #[inline(always)]
    fn rough_part(&self, g: [T; 3], eb: [T; 3], gmin: T) -> ([T; 3], T) {
        let zero = T::from(0.0);
        let thr = self.variant.rough_threshold;
        let on = gmin.gt(thr);
        if !on.any() {
            return ([zero; 3], zero);
        }
        let rough = std::array::from_fn(|c| T::select(on, (-eb[c] / g[c]).exp() / g[c], zero));
        // clamp(g − thr, 0, 1) for g > thr.
        (rough, T::select(on, (gmin - thr).min(T::from(1.0)), zero))
    }

    /// The BRDF; with `bbm_retro_rule`, G = 1 where (1 − (i·o)²)² ≤ eps, as BBM does. The
    /// sampling tables are built with BBM's rule (they evaluate f(h, h), always in that cone),
    /// so bbm draws the same directions as BBM; the table is only a proposal density.
    fn brdf_with_of(&self, i: V3<T>, o: V3<T>, bbm_retro_rule: bool) -> Rgb<T> {
        self.brdf_from(i, o, bbm_retro_rule, |i, o, sigma, abs| {
            self.d_series_of(i, o, sigma, abs, false)
        })
    }

    /// The BRDF from F, S, G and a D series `series(i, o, σ, abs)` = (T, T/v_z²), whose
    /// T/v_z² needs an absolute accuracy of `abs` per channel (what makes f accurate to
    /// [`F_ABSOLUTE`]) besides the relative one.
    fn brdf_from(
        &self,
        i: V3<T>,
        o: V3<T>,
        bbm_retro_rule: bool,
        series: impl Fn(V3<T>, V3<T>, T, [f64; 3]) -> ([T; 3], [T; 3]),
    ) -> Rgb<T> {
        // σ0 ≤ eps: σ = 0, g = 0 and the series vanishes (D = 0); τ = 0: D's factor is 0.
        let tau2 = self.autocorrelation * self.autocorrelation;
        let valid = i.z.gt(0.0) & o.z.gt(0.0) & self.roughness.gt(EPS) & !tau2.eq(0.0);
        if !valid.any() {
            return Rgb::zero();
        }
        let k = i.dot(o);
        let v = i + o;
        let v4 = v.dot(v).powi(2);
        let g = if bbm_retro_rule {
            let unit_g = (T::from(1.0) - k * k).powi(2).le(EPS);
            T::select(unit_g, v.z * v.z, v4)
        } else {
            v4
        };
        let (side_i, side_o) = (self.side_of(i), self.side_of(o));
        // σ first: its Newton steps are a chain of dependent exponentials, which the Fresnel
        // factor and the scales below, independent of it, fill.
        let sigma = self.sigma_from(side_i.k, side_o.k);
        let f = fresnel_at(&self.fresnel, ((k + 1.0) / 2.0).safe_sqrt());
        let s = side_i.s1_over_cos * side_o.s1_over_cos / PI;
        let nrm = d_factor(tau2);
        // f = scale · T/v_z² per channel.
        let scale: [T; 3] = std::array::from_fn(|c| f.0[c] * s * nrm[c] * g);
        // The stopping rule's tolerance: a choice of terms, no number to differentiate.
        let abs = scale.map(|x| {
            let x = x.value();
            if x > 0.0 {
                F_ABSOLUTE / x
            } else {
                f64::INFINITY
            }
        });
        let (_, tq) = series(i, o, sigma, abs);
        let out = Rgb(std::array::from_fn(|c| scale[c] * tq[c]));
        let finite = out.0[0].is_finite() & out.0[1].is_finite() & out.0[2].is_finite();
        Rgb::select(valid & finite, out, Rgb::zero())
    }

    /// Σ_rgb f(h, h) of the component: what the sampling table holds.
    fn backscatter_of(&self, h: V3<T>, c: Component) -> T {
        if !c.has_specular() {
            return T::from(0.0);
        }
        let [r, g, b] = self.brdf_with_of(h, h, true).0;
        r + g + b
    }
}

/// The f64 terms, for the tests and for BBM's rules.
impl<F: Fresnel> HeBase<F> {
    /// S1(v)/v.z (eqs. 24–25 divided by the cosine), for σ0 > eps and v.z > 0.
    pub fn s1_over_cos(&self, v: DVec3) -> f64 {
        self.side_of(v.into()).s1_over_cos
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
        self.sigma_from(self.side_of(i.into()).k, self.side_of(o.into()).k)
    }

    /// [`HeBase::d_series_of`] on f64 directions.
    fn d_series(
        &self,
        i: DVec3,
        o: DVec3,
        sigma: f64,
        abs: [f64; 3],
        with_t: bool,
    ) -> ([f64; 3], [f64; 3]) {
        self.d_series_of(i.into(), o.into(), sigma, abs, with_t)
    }

    /// The distribution term D (eqs. 78–79) per channel.
    pub fn d(&self, i: DVec3, o: DVec3) -> Spectrum {
        let (t, _) = self.d_series(i, o, self.sigma(i, o), [0.0; 3], true);
        let tau2 = self.autocorrelation * self.autocorrelation;
        let nrm = d_factor(tau2);
        Spectrum(std::array::from_fn(|c| nrm[c] * t[c]))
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

    /// [`HeBase::brdf_with_of`] on f64 directions.
    fn brdf_with(&self, i: DVec3, o: DVec3, bbm_retro_rule: bool) -> Spectrum {
        self.brdf_with_of(i.into(), o.into(), bbm_retro_rule).into()
    }

    fn backscatter(&self, h: DVec3, c: Component) -> f64 {
        self.backscatter_of(h.into(), c)
    }
}

impl<F, T> BsdfOf<T> for HeBase<F, T>
where
    T: SeriesReal,
    F: FresnelOf<T> + Send + Sync,
{
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        if c.has_specular() {
            self.brdf_with_of(wi, wo, false)
        } else {
            Rgb::zero()
        }
    }
    /// The tabulated sampler's density, its table built over `T` from the model's values
    /// (the same nodes and order: the f64 table is bit for bit the sampler's), so the pdf's
    /// derivative with respect to the parameters is that of the normalised table.
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, _: TransportMode) -> T {
        self.sampler
            .pdf_of(wi, wo, c, |h| self.backscatter_of(h, c))
    }
    fn reflectance_of(&self, wo: V3<T>, c: Component, _: TransportMode) -> Rgb<T> {
        let above = wo.z.gt(0.0);
        if !c.has_specular() || !above.any() {
            return Rgb::zero();
        }
        let r = fresnel_at(&self.fresnel, wo.z) * T::from(4.0 / PI);
        Rgb::select(above, r, Rgb::zero())
    }
}

impl<F: Fresnel + 'static> Bsdf for HeBase<F> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.values.clone()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> Spectrum {
        crate::generic::eval_f64(self, wi, wo, c, mode)
    }
    fn sample(&self, wo: DVec3, u: [f64; 2], c: Component, _: TransportMode) -> Option<BsdfSample> {
        self.sampler.sample(wo, u, c, |h| self.backscatter(h, c))
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, mode: TransportMode) -> f64 {
        crate::generic::pdf_f64(self, wi, wo, c, mode)
    }
    fn reflectance(&self, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if c.has_specular() && wo.z > 0.0 {
            Spectrum::from(fresnel_at(&self.fresnel, wo.z)) * (4.0 / PI)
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
        crate::models::fresnel::complex::Complex::from((n, k)),
        variant,
    )))
}

/// [`build_complex`] over the number type `T` (the index `eta`, n then k, read as a pair).
pub fn complex_of<T: SeriesReal>(
    name: &'static str,
    variant: Variant,
    p: &dyn ParamsOf<T>,
) -> HeBase<crate::models::fresnel::complex::Complex<T>, T> {
    let (n, k) = p.rgb_pair_of("eta");
    HeBase::new(
        name,
        p.params().values().to_vec(),
        p.scalar_of("roughness"),
        p.scalar_of("autocorrelation"),
        crate::models::fresnel::complex::Complex { n, k },
        variant,
    )
}

#[cfg(test)]
mod bbm_rules;
#[cfg(test)]
mod tests;
