//! The shifted gamma distribution, SGD (Bagher, Soler, Holzschuch 2012, "Accurate Fitting of
//! Measured Reflectances Using a Shifted Gamma Micro-facet Distribution", CGF 31(4)), with the
//! paper's normalisation K and masking term. Every parameter is RGB and D and G1 are
//! evaluated per channel, so this block does not implement the scalar [`super::Ndf`] trait.
//!
//! With t = α + tan²θ/α: P22 = e^(−t)/t^p, D(m) = K P22/(π cos⁴θ_m).
//!
//! K, Λ, c, θ0 and k are functions of α and p in the paper, which the published fits list
//! (fits/bagher_sgd.fit) and BBM takes as independent values (its `Dependent` attributes):
//!
//! * K = 1/(α Γ(1 − p, α)) makes ∫ D m.z dω = 1 (every fit's K is this to 5 digits). A K
//!   given in the string is used as given, with BBM's rule P22 = 0 where t^p ≤ eps; otherwise
//!   bbm computes it ([`ln_normalisation`]) and evaluates D in log space (no such rule needed).
//! * Λ, c, θ0, k are the paper's fit of G1(v) = 1 + Λ (1 − e^(c (θ_v − θ0)^k)) for
//!   θ_v > θ0 (else 1) to Smith's masking of the SGD with that α and p (the fits agree with
//!   Smith's G1 within 0.5 %). Given (all four, as the fits do), that form is used. Not given,
//!   bbm uses Smith's G1 itself, G1 = 1/(1 + Λ_Smith(cot θ_v)) ([`super::smith`]), tabulated
//!   per channel on first use, which is what the fit approximates; the masking is then exact
//!   (∫ G1(v) ⟨v·m⟩ D dω = v.z) and the model reflects at most the light it receives.
//!
//! The fitted values reach c = 1.6e109 (fits/bagher_sgd.fit), where c (θ − θ0)^k is still
//! moderate for the fitted k, but arbitrary parameters overflow e^(…). The exponent is
//! saturated at 80 (e^80 ≈ 5.5e34, about the float range in which BBM computes; BBM itself
//! gives ±inf/NaN there), so G1 stays finite: see docs/deviations.md.
//!
//! Sampling is that of an isotropic GGX distribution of visible normals whose roughness is the
//! mean of the three α channels (as BBM); pdf = D_GGX G1_GGX(wo) |wo·m|/wo.z.
//!
//! Parameters (RGB): K, Λ, c, θ0, k (dependent), α and p.

use super::ggx::Ggx;
use super::smith;
use super::{powf_safe_of, Distribution, Ndf};
use crate::math::rgb::Rgb;
use crate::math::{DVec3, Mask, Real, EPS, V3};
use crate::spectrum::Spectrum;
use std::f64::consts::PI;
use std::sync::{Arc, OnceLock};

/// Largest exponent of the masking term's e^(c (θ − θ0)^k).
pub const MASKING_EXPONENT_CAP: f64 = 80.0;

/// The normalisation of D per channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Normalisation<T = f64> {
    /// K as given (BBM's form).
    Given(Rgb<T>),
    /// The paper's K(α, p), as ln K.
    Paper(Rgb<T>),
}

/// The masking term G1 per channel.
#[derive(Debug, Clone)]
pub enum Masking<T = f64> {
    /// The paper's fitted form with the given Λ, c, θ0, k.
    Fitted {
        lambda: Rgb<T>,
        c: Rgb<T>,
        theta0: Rgb<T>,
        k: Rgb<T>,
    },
    /// Smith's G1 of the SGD, tabulated on first use (shared by clones).
    Smith(Arc<[OnceLock<SmithTable<T>>; 3]>),
}

/// The SGD over the number type `T` (f64 by default).
#[derive(Debug, Clone)]
pub struct Sgd<T = f64> {
    pub norm: Normalisation<T>,
    pub masking: Masking<T>,
    pub alpha: Rgb<T>,
    pub p: Rgb<T>,
    /// The sampling distribution: isotropic GGX with the mean α.
    pub sampler: Ggx<T>,
}

/// ln K for the paper's K = 1/(α Γ(1 − p, α)), which makes ∫ D(m) m.z dω = 1, for α > 0 and
/// any real p (Γ(1 − p, α) is the upper incomplete gamma function, also for 1 − p ≤ 0).
pub fn ln_normalisation<T: Real>(alpha: T, p: T) -> T {
    // Γ(1 − p, α) = ∫_α^∞ e^(−u) u^(−p) du = α^(1−p) ∫_0^∞ e^φ(s) ds with u = α e^s and
    // φ(s) = (1 − p) s − α e^s, which is concave: integrate e^(φ − φ*) over the interval
    // around its maximum s* where it exceeds e^(−60). The interval's ends move with s*; how
    // far from it they lie is found on the values (the integrand there is e^(−60) of its
    // peak).
    let q = T::from(1.0) - p;
    let phi = |s: T| q * s - alpha * s.exp();
    let s_star = T::select(q.gt(alpha), (q / alpha).ln(), T::from(0.0));
    let top = phi(s_star);
    let inside = |s: T| phi(s) - top + 60.0;
    let hi = s_star + crossing(&inside, s_star, 1.0);
    let zero = T::from(0.0);
    let lo = if (s_star.gt(0.0) & inside(zero).lt(0.0)).any() {
        (s_star - crossing(&inside, s_star, -1.0)).max(zero)
    } else {
        zero
    };
    let j = smith::integrate_of::<16, T>(&|s| (phi(s) - top).exp(), lo, hi, 1e-12);
    (p - 2.0) * alpha.ln() - top - j.ln()
}

/// How far from `from` the concave `f`, positive there, crosses 0 going in direction `dir`
/// (±1): a distance found by bisection on the values.
fn crossing<T: Real>(f: &impl Fn(T) -> T, from: T, dir: f64) -> f64 {
    let at = |d: f64| f(from + dir * d);
    let ahead = |d: f64| at(d).ge(0.0).any();
    let behind = |d: f64| at(d).lt(0.0).any();
    let mut d = 1.0;
    if behind(d) {
        while behind(0.5 * d) && d > 1e-300 {
            d *= 0.5;
        }
    } else {
        while ahead(d) && d < 1e300 {
            d *= 2.0;
        }
    }
    // at(d/2) ≥ 0 > at(d): bisect.
    let (mut a, mut b) = (0.5 * d, d);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if ahead(m) {
            a = m;
        } else {
            b = m;
        }
        if b - a <= 1e-13 * b {
            break;
        }
    }
    b
}

/// Smith's G1 of one channel of the SGD, tabulated in z = μ/(μ + σ) (μ = cot θ_v, σ the
/// rms slope), uniform in z from G1 = 0 at the horizon to 1 at the normal; over `T`, every
/// node carries its derivative with respect to α and p.
#[derive(Debug, Clone)]
pub struct SmithTable<T = f64> {
    sigma: T,
    g1: Vec<T>,
}

/// Nodes of a Smith table.
pub const SMITH_NODES: usize = 257;

impl<T: Real> SmithTable<T> {
    /// The table of the SGD (α, p) with normalisation ln K.
    pub fn new(alpha: T, p: T, ln_k: T) -> Self {
        // E[ρ²] = α (E[t] − α), E[t] = Γ(2 − p, α)/Γ(1 − p, α).
        let mean_t = (ln_k - ln_normalisation(alpha, p - 1.0)).exp();
        let sigma = (alpha * (mean_t - alpha)).sqrt();
        let g1 = (0..SMITH_NODES)
            .map(|j| {
                let z = j as f64 / (SMITH_NODES - 1) as f64;
                if j == 0 {
                    T::from(0.0)
                } else if j + 1 == SMITH_NODES {
                    T::from(1.0)
                } else {
                    let mu = sigma * z / (1.0 - z);
                    T::from(1.0) / (smith_lambda(alpha, p, ln_k, mu) + 1.0)
                }
            })
            .collect();
        SmithTable { sigma, g1 }
    }

    /// G1 at μ = cot θ_v ≥ 0 (linear interpolation in z; the derivative is that of the
    /// interpolant, constant in μ within a cell). The cell is chosen by the value (a packet
    /// type gathers per lane).
    pub fn at(&self, mu: T) -> T {
        let x = mu / (mu + self.sigma) * (SMITH_NODES - 1) as f64;
        let j = (x.value() as usize).min(SMITH_NODES - 2);
        let w = x - j as f64;
        let v = self.g1[j] + w * (self.g1[j + 1] - self.g1[j]);
        let v = T::select(mu.is_finite(), v, T::from(1.0));
        T::select(mu.gt(0.0), v, T::from(0.0))
    }
}

/// Smith's Λ(μ) of the SGD (α, p): P22(ρ) = K e^(−t)/(π t^p), t = α + ρ²/α, written as
/// scale · e^(−(t − α) − p ln(t/α)) (at most `scale`, at ρ = 0).
pub fn smith_lambda<T: Real>(alpha: T, p: T, ln_k: T, mu: T) -> T {
    // ρ_max: where e^(−(t − α)) or (t/α)^(−p) falls below e^(−50) (the mass beyond is
    // below 1e-20).
    let ln_rho2 = (alpha * 50.0)
        .ln()
        .min(alpha.ln() * 2.0 + (T::from(50.0) / p).exp_m1().ln());
    let (some, u_max) = smith::u_max_of(ln_rho2 * 0.5, mu.ln());
    if !some.any() {
        return T::from(0.0);
    }
    let scale = (ln_k - alpha - p * alpha.ln()).exp() / PI;
    let p22 = |rho: T| {
        let x = rho * rho / alpha; // t − α
        (-x - p * (x / alpha).ln_1p()).exp()
    };
    let l = scale * 2.0 * smith::lambda_integral_of::<6, T>(mu, u_max, 1e-7, p22);
    T::select(some, l, T::from(0.0))
}

/// The polar angle of v (v.z > 0) as [`crate::math::spherical::theta`] computes it there:
/// 2 asin(|v − ẑ|/2).
#[inline(always)]
fn theta_of<T: Real>(v: V3<T>) -> T {
    let d = V3::new(v.x, v.y, v.z - 1.0);
    (d.length() * 0.5).min(T::from(1.0)).asin() * 2.0
}

impl<T: Real + PartialEq> Sgd<T> {
    /// An SGD with α and p and, where given, K and the fitted masking (Λ, c, θ0, k).
    pub fn new(
        alpha: Rgb<T>,
        p: Rgb<T>,
        k_norm: Option<Rgb<T>>,
        fitted: Option<[Rgb<T>; 4]>,
    ) -> Self {
        let norm = match k_norm {
            Some(k) => Normalisation::Given(k),
            None => Normalisation::Paper(alpha.zip(p, ln_normalisation)),
        };
        let masking = match fitted {
            Some([lambda, c, theta0, k]) => Masking::Fitted {
                lambda,
                c,
                theta0,
                k,
            },
            None => Masking::Smith(Arc::new([const { OnceLock::new() }; 3])),
        };
        let [a0, a1, a2] = alpha.0;
        Sgd {
            norm,
            masking,
            alpha,
            p,
            sampler: Ggx::isotropic((a0 + a1 + a2) / 3.0),
        }
    }

    /// The paper's ln K of channel `ch`: Smith's masking is that of the normalised
    /// distribution, whatever K the string gives.
    fn paper_ln_k(&self, ch: usize) -> T {
        match self.norm {
            Normalisation::Given(_) => ln_normalisation(self.alpha.0[ch], self.p.0[ch]),
            Normalisation::Paper(l) => l.0[ch],
        }
    }

    /// D(m) per channel; 0 for m.z ≤ 0.
    pub fn d_of(&self, m: V3<T>) -> Rgb<T> {
        let zero = T::from(0.0);
        let tan2 = (T::from(1.0) - m.z * m.z).max(zero) / (m.z * m.z);
        let cos4 = (m.z * m.z) * (m.z * m.z);
        let channel = |ch: usize| {
            let (a, p) = (self.alpha.0[ch], self.p.0[ch]);
            let t = a + tan2 / a;
            let v = match self.norm {
                Normalisation::Given(k) => {
                    let den = powf_safe_of(t, p);
                    let p22 = T::select(den.gt(EPS), (-t).exp() / den, zero);
                    k.0[ch] * p22
                }
                // ln K − t − p ln t = ln K − p ln α − t − p ln(t/α): no overflow for large p.
                Normalisation::Paper(l) => {
                    let x = tan2 / (a * a);
                    (l.0[ch] - p * a.ln() - t - p * x.ln_1p()).exp()
                }
            };
            let d = T::select(!v.eq(0.0) & v.is_finite(), v / (cos4 * PI), zero);
            T::select(m.z.le(0.0), zero, d)
        };
        Rgb([channel(0), channel(1), channel(2)])
    }

    /// G1(v, m) per channel; 0 unless v.z > 0 and v·m > 0.
    pub fn g1_of(&self, v: V3<T>, m: V3<T>) -> Rgb<T> {
        let back = v.z.le(0.0) | v.dot(m).le(0.0);
        if back.all() {
            return Rgb::zero();
        }
        let g = match &self.masking {
            Masking::Fitted {
                lambda,
                c,
                theta0,
                k,
            } => {
                let theta = theta_of(v);
                let channel = |ch: usize| {
                    let (c, t0) = (c.0[ch], theta0.0[ch]);
                    let x = T::select(
                        c.eq(0.0),
                        T::from(0.0),
                        c * powf_safe_of(theta - t0, k.0[ch]),
                    );
                    let nan = !x.eq(x);
                    let e = T::select(
                        nan,
                        T::from(1.0),
                        x.min(T::from(MASKING_EXPONENT_CAP)).exp(),
                    );
                    let masked = lambda.0[ch] * (T::from(1.0) - e) + 1.0;
                    T::select(theta.gt(t0), masked, T::from(1.0))
                };
                Rgb([channel(0), channel(1), channel(2)])
            }
            Masking::Smith(tables) => {
                let sin = (T::from(1.0) - v.z * v.z).max(T::from(0.0)).sqrt();
                let mu = v.z / sin;
                Rgb(std::array::from_fn(|ch| {
                    self.smith_table(tables, ch).at(mu)
                }))
            }
        };
        Rgb::select(back, Rgb::zero(), g)
    }

    fn smith_table<'a>(
        &self,
        tables: &'a [OnceLock<SmithTable<T>>; 3],
        ch: usize,
    ) -> &'a SmithTable<T> {
        tables[ch].get_or_init(|| {
            let (a, p) = (self.alpha.0[ch], self.p.0[ch]);
            // Channels with the same α and p (and, over dual numbers, the same derivatives)
            // share one table's values.
            match (0..ch).find(|&o| self.alpha.0[o] == a && self.p.0[o] == p) {
                Some(o) => self.smith_table(tables, o).clone(),
                None => SmithTable::new(a, p, self.paper_ln_k(ch)),
            }
        })
    }

    /// Density of [`Sgd::sample`] (solid angle over m).
    #[inline(always)]
    pub fn pdf_of(&self, wo: V3<T>, m: V3<T>) -> T {
        self.sampler.pdf_of(wo, m)
    }
}

impl Sgd {
    /// D(m) per channel; 0 for m.z ≤ 0.
    pub fn d(&self, m: DVec3) -> Spectrum {
        self.d_of(m.into()).into()
    }

    /// G1(v, m) per channel; 0 unless v.z > 0 and v·m > 0.
    pub fn g1(&self, v: DVec3, m: DVec3) -> Spectrum {
        self.g1_of(v.into(), m.into()).into()
    }

    /// A microfacet normal for the view `wo` (GGX visible normals with the mean α).
    pub fn sample(&self, wo: DVec3, u: [f64; 2]) -> DVec3 {
        if !crate::prelude::valid_u(u) {
            return DVec3::ZERO;
        }
        self.sampler.sample(wo, u)
    }

    /// Density of [`Sgd::sample`] (solid angle over m).
    pub fn pdf(&self, wo: DVec3, m: DVec3) -> f64 {
        self.sampler.pdf(wo, m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::spherical;
    use crate::testing as checks;

    fn sgd(alpha: Spectrum, p: Spectrum, k_norm: Spectrum) -> Sgd {
        Sgd::new(
            alpha.into(),
            p.into(),
            Some(k_norm.into()),
            Some(
                [
                    Spectrum::splat(2.0),
                    Spectrum::new(0.5, 1.0, 2.0),
                    Spectrum::new(0.3, 0.8, 1.2),
                    Spectrum::new(1.5, 2.0, 0.7),
                ]
                .map(Rgb::from),
            ),
        )
    }

    #[test]
    fn p_zero_is_beckmann() {
        // p = 0: K e^(−α − tan²/α)/(π cos⁴), Beckmann with m² = α once K = e^α/α.
        let alpha = Spectrum::new(0.05, 0.2, 0.6);
        let k_norm = alpha.map(|a| a.exp() / a);
        let s = sgd(alpha, Spectrum::ZERO, k_norm);
        for m in [
            DVec3::Z,
            DVec3::new(0.2, 0.1, 0.9),
            DVec3::new(0.7, -0.3, 0.4),
        ] {
            let m = m.normalize();
            let d = s.d(m);
            for ch in 0..3 {
                let a = alpha[ch];
                let t2 = (1.0 - m.z * m.z) / (m.z * m.z);
                let b = (-t2 / a).exp() / (PI * a * m.z.powi(4));
                assert!(
                    (d[ch] / b - 1.0).abs() < 1e-12,
                    "{m:?} {ch}: {} vs {b}",
                    d[ch]
                );
            }
        }
    }

    #[test]
    fn projected_area_is_one_with_the_matching_k() {
        // For p = 0 the K of the Beckmann identity above normalises D: ∫ D m.z dω = 1.
        let alpha = Spectrum::new(0.05, 0.2, 0.6);
        let s = sgd(alpha, Spectrum::ZERO, alpha.map(|a| a.exp() / a));
        for ch in 0..3 {
            let v = checks::integrate(|m| s.d(m)[ch] * m.z, PI / 2.0, 4000, 50);
            assert!((v - 1.0).abs() < 2e-3, "{ch}: {v}");
        }
    }

    #[test]
    fn masking_is_one_up_to_theta0_then_follows_the_fit() {
        let s = sgd(Spectrum::splat(0.1), Spectrum::splat(0.6), Spectrum::ONE);
        let v = crate::math::spherical::from_angles(0.4, 1.0);
        let g = s.g1(v, DVec3::Z);
        // channel 2: θ0 = 1.2 > θ = 1.0, so 1
        assert_eq!(g[2], 1.0);
        // channels 0, 1: 1 + 2(1 − exp(c (θ − θ0)^k))
        for (ch, (c, t0, k)) in [(0.5f64, 0.3f64, 1.5f64), (1.0, 0.8, 2.0)]
            .into_iter()
            .enumerate()
        {
            let e = 1.0 + 2.0 * (1.0 - (c * (1.0f64 - t0).powf(k)).exp());
            assert!((g[ch] - e).abs() < 1e-12, "{ch}");
        }
        assert_eq!(s.g1(-v, DVec3::Z), Spectrum::ZERO);
    }

    #[test]
    fn huge_fitted_masking_constants_stay_finite() {
        // chrome-steel (fits/bagher_sgd.fit): c = 1.6e109, k = 257.5, θ0 = 1.2, Λ = 68.8.
        let big = Sgd::new(
            Spectrum::splat(3.13288e-05).into(),
            Spectrum::splat(0.152758).into(),
            Some(Spectrum::splat(28628.9).into()),
            Some(
                [
                    Spectrum::new(68.7898, f32::MAX as f64, 0.0),
                    Spectrum::new(1.63655e109, f32::MAX as f64, f32::MAX as f64),
                    Spectrum::new(1.2003, -(f32::MAX as f64), 0.0),
                    Spectrum::new(257.536, f32::MAX as f64, 0.0),
                ]
                .map(Rgb::from),
            ),
        );
        for t in [0.0, 1.0, 1.3, 1.5, 1.5706] {
            let v = crate::math::spherical::from_angles(0.0, t);
            let g = big.g1(v, DVec3::Z);
            assert!(g.is_finite(), "θ = {t}: {g:?}");
            assert!(big.d(v).is_finite());
        }
        // Within the fitted range the value is the formula's, unsaturated.
        let v = crate::math::spherical::from_angles(0.0, 1.5);
        let x = 1.63655e109 * (1.5f64 - 1.2003).powf(257.536);
        assert!(x < MASKING_EXPONENT_CAP);
        let e = 1.0 + 68.7898 * (1.0 - x.exp());
        assert!((big.g1(v, DVec3::Z)[0] - e).abs() < 1e-9 * e.abs().max(1.0));
    }

    #[test]
    fn samples_follow_the_pdf() {
        let s = sgd(
            Spectrum::new(0.1, 0.3, 0.5),
            Spectrum::splat(0.6),
            Spectrum::ONE,
        );
        for (k, wo) in checks::views().into_iter().enumerate() {
            let r = checks::chi2(
                |u| Some(s.sample(wo, u)),
                |m| s.pdf(wo, m),
                200_000,
                400 + k as u64,
            );
            assert!(r.passes(), "{wo:?}: {r:?}");
        }
    }

    /// ∫ f(m) dω over the upper hemisphere by adaptive cubature in (s, φ) with θ = π s²/2, so
    /// that a lobe at the normal is resolved.
    fn hemisphere(f: impl Fn(DVec3) -> f64 + Sync) -> f64 {
        use crate::math::cubature::{integrate_2d, Tolerance};
        integrate_2d(
            |u: f64, phi: f64| {
                let theta = 0.5 * PI * u * u;
                f(spherical::from_angles(phi, theta)) * theta.sin() * PI * u
            },
            [0.0, 1.0],
            [0.0, 2.0 * PI],
            Tolerance {
                grid: 8,
                abs: 1e-10,
                rel: 1e-8,
                max_evals: 400_000,
            },
        )
        .value[0]
    }

    /// E1(x) by its power series (x ≤ 1).
    fn e1(x: f64) -> f64 {
        let mut s = 0.0;
        let mut term = 1.0;
        for k in 1..60 {
            term *= -x / k as f64;
            s += term / k as f64;
        }
        -0.577_215_664_901_532_9 - x.ln() - s
    }

    #[test]
    fn paper_normalisation_matches_closed_forms_of_the_incomplete_gamma() {
        use crate::math::special::erfc;
        for a in [1e-6, 1e-3, 0.1, 0.4, 1.0] {
            let sq = f64::sqrt(a);
            // Γ(1 − p, α) for p = 0, 0.5, 1, 1.5, 2.
            let gammas = [
                (0.0, (-a).exp()),
                (0.5, PI.sqrt() * erfc(sq)),
                (1.0, e1(a)),
                (1.5, 2.0 * (-a).exp() / sq - 2.0 * PI.sqrt() * erfc(sq)),
                (2.0, (-a).exp() / a - e1(a)),
            ];
            for (p, g) in gammas {
                let k = -(a * g).ln();
                let ours = ln_normalisation(a, p);
                assert!((ours - k).abs() < 1e-9, "α {a} p {p}: {ours} vs {k}");
            }
        }
        // Large p: Γ(1 − p, α) ≈ α^(1−p) e^(−α)/(p − 1 + α).
        let (a, p) = (0.2f64, 1e6f64);
        let k = -(a.ln() + (1.0 - p) * a.ln() - a - (p - 1.0 + a).ln());
        assert!((ln_normalisation(a, p) - k).abs() < 1e-5);
        assert!(ln_normalisation(1.0, f32::MAX as f64).is_finite());
        assert!(ln_normalisation(EPS, 0.0).is_finite());
    }

    #[test]
    fn published_fits_list_the_papers_normalisation() {
        // fits/bagher_sgd.fit: (α, p, K) of alum-bronze, beige-fabric, chrome-steel, teflon.
        for (a, p, k) in [
            (0.014832, 0.459076, 46.3841),
            (0.39455, 0.474725, 3.8249),
            (3.13288e-05, 0.152758, 28628.9),
            (0.678586, 1.2402, 3.91529),
        ] {
            let ours = ln_normalisation(a, p).exp();
            assert!((ours / k - 1.0).abs() < 2e-5, "α {a} p {p}: {ours} vs {k}");
        }
    }

    /// The SGD with everything computed from α and p.
    fn paper(a: f64, p: f64) -> Sgd {
        Sgd::new(Rgb::splat(a), Rgb::splat(p), None, None)
    }

    #[test]
    fn paper_normalisation_gives_unit_projected_area_for_any_alpha_and_p() {
        for a in [1e-3, 0.03, 0.1, 0.4, 1.0] {
            for p in [0.0, 0.3, 0.64, 1.0, 1.7, 4.0, 30.0] {
                let s = paper(a, p);
                let v = hemisphere(|m| s.d(m)[0] * m.z);
                assert!((v - 1.0).abs() < 1e-5, "α {a} p {p}: {v}");
            }
        }
    }

    #[test]
    fn smith_masking_satisfies_the_smith_relation() {
        // ∫ G1(v) ⟨v·m⟩ D(m) dω = v.z: the masking is exact, not fitted.
        for (a, p) in [(0.05, 0.64), (0.3, 0.2), (0.9, 1.5), (0.01, 3.0)] {
            let s = paper(a, p);
            for deg in [0.0f64, 40.0, 70.0, 85.0, 89.0] {
                let v = spherical::from_angles(0.7, deg.to_radians());
                let g = s.g1(v, DVec3::Z)[0];
                let proj = hemisphere(|m| s.d(m)[0] * v.dot(m).max(0.0));
                assert!(
                    (g * proj / v.z - 1.0).abs() < 2e-4,
                    "α {a} p {p} {deg}°: {g} {proj}"
                );
            }
        }
    }

    #[test]
    fn smith_table_interpolates_the_exact_masking() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        use rand::{Rng, SeedableRng};
        for (a, p) in [(0.05, 0.64), (0.7, 0.0), (1e-4, 0.4), (0.2, 8.0)] {
            let l = ln_normalisation(a, p);
            let t = SmithTable::new(a, p, l);
            for _ in 0..200 {
                let mu = (rng.gen::<f64>() * 12.0 - 8.0).exp();
                let exact = 1.0 / (1.0 + smith_lambda(a, p, l, mu));
                assert!(
                    (t.at(mu) - exact).abs() < 1e-4,
                    "α {a} p {p} μ {mu}: {} vs {exact}",
                    t.at(mu)
                );
            }
        }
    }

    #[test]
    fn the_papers_fitted_masking_approximates_smiths() {
        // fits/bagher_sgd.fit's (Λ, c, k, θ0) against Smith's G1 for the same α and p: the fit
        // is what the paper's dependent masking parameters are.
        for (a, p, lam, c, k, t0) in [
            (0.014832, 0.459076, 2.60672, 1.12717e-07, 47.783, 0.205635),
            (0.39455, 0.474725, 2.26283, 0.0375346, 7.52635, 0.217453),
            (0.678586, 1.2402, 2.09871, 0.0378525, 6.8689, 0.166634),
        ] {
            let fitted = Sgd::new(
                Rgb::splat(a),
                Rgb::splat(p),
                None,
                Some([lam, c, t0, k].map(Rgb::splat)),
            );
            let smith = paper(a, p);
            for deg in [30.0f64, 60.0, 80.0, 85.0, 88.0, 89.5] {
                let v = spherical::from_angles(0.0, deg.to_radians());
                let (f, s) = (fitted.g1(v, DVec3::Z)[0], smith.g1(v, DVec3::Z)[0]);
                assert!(
                    (f - s).abs() < 5e-3,
                    "α {a} p {p} {deg}°: fit {f} Smith {s}"
                );
            }
        }
    }

    #[test]
    fn extreme_parameters_stay_finite() {
        for (a, p) in [
            (EPS, 0.0),
            (EPS, 50.0),
            (1.0, f32::MAX as f64),
            (1.0, 0.0),
            (0.5, 1e-12),
        ] {
            let s = paper(a, p);
            for m in [
                DVec3::Z,
                DVec3::new(0.6, 0.0, 0.8),
                DVec3::new(1.0, 0.0, 1e-9).normalize(),
            ] {
                assert!(s.d(m).is_finite(), "α {a} p {p} {m}");
                assert!(s.g1(m, DVec3::Z).is_finite(), "α {a} p {p} {m}");
            }
        }
    }
}
