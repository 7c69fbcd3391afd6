//! Sampling, pdf and finiteness checks for the Beckmann family (CookTorrance,
//! LowCookTorrance, CookTorranceWalter, CookTorranceHeitz, NganCookTorrance) and EPD:
//! sample().pdf = pdf(), ∫pdf ≤ 1 by deterministic quadrature, a χ² test of sample
//! histograms against the integrated pdf (which rejects a planted defect), and finite
//! values everywhere within the parameter bounds.

use bbm::math::DVec3;
use bbm::testing::Chi2;
use bbm::{Bsdf, BsdfSample, Component, Spectrum, TransportMode};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

const MODELS: [&str; 6] = [
    "CookTorrance",
    "LowCookTorrance",
    "CookTorranceWalter",
    "CookTorranceHeitz",
    "NganCookTorrance",
    "EPD",
];

/// Model strings for the sampling tests: moderately rough (so a coarse grid resolves them),
/// including BBM's failing case CookTorranceWalter(roughness = 0.5) and anisotropic Heitz.
const SAMPLED: [&str; 9] = [
    "CookTorranceWalter(roughness = 0.5)",
    "CookTorranceWalter(roughness = 0.2, eta = 2)",
    "CookTorrance(roughness = 0.3)",
    "LowCookTorrance(roughness = 0.45, eta = 1.8)",
    "NganCookTorrance(roughness = 0.35, eta = 0.05)",
    "CookTorranceHeitz(roughness = [0.2, 0.5])",
    "CookTorranceHeitz(roughness = [0.6, 0.25], eta = 2.5)",
    "EPD(beta = 0.3, p = 1.5, eta = [0.2, 3])",
    "EPD(beta = 0.15, p = 0.5, eta = [1.5, 0])",
];

fn parse(s: &str) -> Box<dyn Bsdf> {
    bbm::parse_bsdf(s).unwrap_or_else(|e| panic!("{s}: {e}"))
}

fn dir(theta_deg: f64, phi_deg: f64) -> DVec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    DVec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

const VIEWS: [(f64, f64); 4] = [(0.0, 0.0), (35.0, 20.0), (65.0, 130.0), (82.0, 250.0)];

fn sample(b: &dyn Bsdf, wo: DVec3, u: [f64; 2]) -> Option<BsdfSample> {
    b.sample(wo, u, Component::ALL, TransportMode::Radiance)
}

fn pdf(b: &dyn Bsdf, wi: DVec3, wo: DVec3) -> f64 {
    b.pdf(wi, wo, Component::ALL, TransportMode::Radiance)
}

#[test]
fn sample_pdf_equals_pdf_of_the_sampled_direction() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    for s in SAMPLED.iter().copied().chain([
        "CookTorrance()",
        "EPD()",
        "CookTorranceHeitz(roughness = [0.05, 1])",
    ]) {
        let b = parse(s);
        for &(t, p) in VIEWS.iter().chain(&[(89.9, 10.0)]) {
            let wo = dir(t, p);
            let mut n = 0;
            for _ in 0..4000 {
                let u = [rng.gen::<f64>(), rng.gen::<f64>()];
                let Some(smp) = sample(&*b, wo, u) else {
                    continue;
                };
                n += 1;
                let p2 = pdf(&*b, smp.direction, wo);
                assert!(smp.pdf >= 0.0 && smp.pdf.is_finite(), "{s}: {smp:?}");
                assert!(
                    (smp.pdf - p2).abs() <= 1e-9 * p2.max(smp.pdf),
                    "{s} wo={wo}: sample pdf {} vs pdf {p2}",
                    smp.pdf
                );
                assert!((smp.direction.length() - 1.0).abs() < 1e-9);
            }
            assert!(n > 3000, "{s}: only {n} samples");
        }
    }
}

/// ∫ f(ω) dω over the upper hemisphere, midpoint rule in (z = cosθ, φ) with z refined near
/// the horizon and pole.
fn integrate_hemisphere(f: impl Fn(DVec3) -> f64, nz: usize, np: usize) -> f64 {
    let mut s = 0.0;
    for i in 0..nz {
        let z = (i as f64 + 0.5) / nz as f64;
        let r = (1.0 - z * z).max(0.0).sqrt();
        for j in 0..np {
            let p = (j as f64 + 0.5) / np as f64 * 2.0 * PI;
            s += f(DVec3::new(r * p.cos(), r * p.sin(), z));
        }
    }
    s * (1.0 / nz as f64) * (2.0 * PI / np as f64)
}

#[test]
fn pdf_integrates_to_at_most_one() {
    for s in SAMPLED {
        let b = parse(s);
        for &(t, p) in &VIEWS {
            let wo = dir(t, p);
            let total = integrate_hemisphere(|wi| pdf(&*b, wi, wo), 2000, 1000);
            // Mass reflected below the horizon is lost; rough models at grazing lose most.
            let floor = if t > 60.0 { 0.2 } else { 0.7 };
            assert!(
                total <= 1.0 + 2e-3 && total > floor,
                "{s} wo = ({t}°, {p}°): ∫pdf = {total}"
            );
        }
    }
}

#[test]
fn cook_torrance_pdf_is_the_normalised_visible_normal_density() {
    // BBM's CookTorrance pdf at its reference directions is 15.7392, π× too large (the
    // unnormalised D); bbm's must be that over π, up to the difference between the exact
    // Smith G1 (bbm's sampler normalisation) and the rational fit (BBM's), < 0.5%.
    let o = DVec3::new(-0.4, 0.1, 0.8).normalize();
    let i = DVec3::new(0.3, -0.05, 0.9).normalize();
    let ct = pdf(&*parse("CookTorrance()"), i, o);
    let ctw = pdf(&*parse("CookTorranceWalter()"), i, o);
    assert!((ct - ctw).abs() <= 1e-12 * ct, "{ct} vs {ctw}");
    assert!((ct / (15.7392 / PI) - 1.0).abs() < 5e-3, "{ct}");
    // CookTorranceWalter: BBM 5.00994 (same D, rational G1).
    assert!((ctw / 5.00994 - 1.0).abs() < 5e-3, "{ctw}");
}

/// χ² statistic of `n` samples of `b` for `wo` against the pdf integrated over a grid of
/// (z, φ) cells, plus one cell for samples lost below the horizon or failed. Returns
/// (χ², degrees of freedom); cells with expected count < 5 are pooled.
/// The chi-square engine's test (bbm::testing::chi2, the engine of `bbm check sample`) of
/// `b`'s samples for `wo` against the density `p_of`; a sample of zero pdf counts as missing.
fn chi2(
    b: &dyn Bsdf,
    p_of: &(dyn Fn(DVec3) -> f64 + Sync),
    wo: DVec3,
    n: usize,
    seed: u64,
) -> Chi2 {
    let draw = |u| {
        sample(b, wo, u)
            .filter(|s| s.pdf > 0.0)
            .map(|s| s.direction)
    };
    bbm::testing::chi2(draw, p_of, n, seed)
}

#[test]
fn samples_follow_the_pdf() {
    let mut failures = vec![];
    for (m, s) in SAMPLED.iter().enumerate() {
        let b = parse(s);
        for (v, &(t, p)) in VIEWS.iter().enumerate() {
            let wo = dir(t, p);
            let r = chi2(
                &*b,
                &|wi| pdf(&*b, wi, wo),
                wo,
                200_000,
                (m * 10 + v) as u64,
            );
            if !r.passes() {
                failures.push(format!("{s} wo = ({t}°, {p}°): {r:?}"));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// BBM's Beckmann visible-normal sampler as the spec describes it (section 2.3, isotropic):
/// the slope CDF normalised with exp(−cos²θ) instead of exp(−cot²θ); a target beyond the
/// reachable maximum gives slope (0, 0). Solved exactly here, so only the defect remains.
#[derive(Debug)]
struct BbmBeckmannSampler {
    alpha: f64,
    inner: Box<dyn Bsdf>,
}

impl Bsdf for BbmBeckmannSampler {
    fn name(&self) -> &'static str {
        "BbmBeckmannSampler"
    }
    fn param_values(&self) -> Vec<bbm::params::ParamValue> {
        vec![]
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> Spectrum {
        self.inner.eval(wi, wo, c, u)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> f64 {
        self.inner.pdf(wi, wo, c, u)
    }
    fn reflectance(&self, wo: DVec3, c: Component, u: TransportMode) -> Spectrum {
        self.inner.reflectance(wo, c, u)
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        use bbm::math::special::erfc;
        let a = self.alpha;
        let v = DVec3::new(wo.x * a, wo.y * a, wo.z).normalize();
        let sxy = (v.x * v.x + v.y * v.y).sqrt();
        let t = sxy / v.z;
        let (cp, sp) = (v.x / sxy, v.y / sxy);
        let k = 1.0 / PI.sqrt();
        let cdf = |x: f64| erfc(-x) + t * (-x * x).exp() * k;
        let cot = 1.0 / t;
        let target = u[0] * (2.0 - erfc(cot) + t * k * (-v.z * v.z).exp());
        let (x, y) = if target >= cdf(cot) {
            (0.0, 0.0)
        } else {
            let (mut lo, mut hi) = (-30.0, cot);
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if cdf(m) < target {
                    lo = m
                } else {
                    hi = m
                }
            }
            (lo, bbm::models::ndf::beckmann::erfinv_2u_minus_1(u[1]))
        };
        let (sx, sy) = ((cp * x - sp * y) * a, (sp * x + cp * y) * a);
        let m = DVec3::new(-sx, -sy, 1.0).normalize();
        let wi = 2.0 * m.dot(wo) * m - wo;
        Some(BsdfSample {
            direction: wi,
            pdf: self.pdf(wi, wo, c, unit),
            component: Component::SPECULAR,
        })
    }
}

#[test]
fn chi_square_rejects_bbms_beckmann_sampler() {
    // BBM's own defect: its samples for CookTorranceWalter(roughness = 0.5) are rejected,
    // and the harness accepts bbm's sampler for the same model and views.
    let b = BbmBeckmannSampler {
        alpha: 0.5,
        inner: parse("CookTorranceWalter(roughness = 0.5)"),
    };
    for (t, p) in [(35.0, 20.0), (65.0, 130.0)] {
        let wo = dir(t, p);
        let r = chi2(&b, &|wi| pdf(&b, wi, wo), wo, 200_000, 9);
        assert!(!r.passes(), "({t}°): BBM's sampler not rejected: {r:?}");
        let r = chi2(&*b.inner, &|wi| pdf(&*b.inner, wi, wo), wo, 200_000, 9);
        assert!(r.passes(), "({t}°): rejected: {r:?}");
    }
}

#[test]
fn chi_square_rejects_a_planted_defect() {
    // Samples of roughness 0.5 judged against the pdf of roughness 0.55 (a 10% error in the
    // lobe width, much smaller than BBM's exp(−cos²θ) defect) must be rejected; so must the
    // pdf scaled by 1.02 for CookTorrance (a normalisation error).
    let wo = dir(35.0, 20.0);
    let b = parse("CookTorranceWalter(roughness = 0.5)");
    let wrong = parse("CookTorranceWalter(roughness = 0.55)");
    let r = chi2(&*b, &|wi| pdf(&*wrong, wi, wo), wo, 200_000, 7);
    assert!(!r.passes(), "not rejected: {r:?}");
    let b = parse("CookTorrance(roughness = 0.3)");
    let r = chi2(&*b, &|wi| 1.02 * pdf(&*b, wi, wo), wo, 200_000, 8);
    assert!(!r.passes(), "not rejected: {r:?}");
    // And the same harness accepts the right pdf.
    let r = chi2(&*b, &|wi| pdf(&*b, wi, wo), wo, 200_000, 8);
    assert!(r.passes(), "rejected: {r:?}");
}

fn check_finite(b: &dyn Bsdf, s: &str, wi: DVec3, wo: DVec3) {
    for c in [Component::ALL, Component::DIFFUSE, Component::SPECULAR] {
        for unit in [TransportMode::Radiance, TransportMode::Importance] {
            let e: Spectrum = b.eval(wi, wo, c, unit);
            assert!(
                e.is_finite() && (0..3).all(|k| e[k] >= 0.0),
                "{s}: eval({wi}, {wo}) = {e:?}"
            );
            let p = b.pdf(wi, wo, c, unit);
            assert!(p.is_finite() && p >= 0.0, "{s}: pdf({wi}, {wo}) = {p}");
            let r = b.reflectance(wo, c, unit);
            assert!(r.is_finite(), "{s}: reflectance({wo}) = {r:?}");
            for u in [
                [0.0, 0.0],
                [1.0, 1.0],
                [0.0, 1.0],
                [1.0, 0.0],
                [0.5, 0.5],
                [1e-300, 0.999_999_999_999],
            ] {
                if let Some(smp) = b.sample(wo, u, c, unit) {
                    assert!(
                        smp.direction.is_finite() && smp.pdf.is_finite() && smp.pdf >= 0.0,
                        "{s}: sample({wo}, {u:?}) = {smp:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn finite_everywhere_within_bounds() {
    let reg = bbm::Registry::global().unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut dirs = vec![
        DVec3::Z,
        DVec3::X,
        -DVec3::Z,
        DVec3::new(1.0, 0.0, 1e-12).normalize(),
        DVec3::new(0.0, -1.0, 1e-300).normalize(),
        DVec3::new(0.6, 0.0, -0.8),
        DVec3::new(-0.6, 0.0, 0.8),
        DVec3::new(0.6, 0.0, 0.8),
        DVec3::new(0.0, 0.6, 0.8),
    ];
    for _ in 0..6 {
        let z: f64 = rng.gen_range(-0.2..1.0);
        let p: f64 = rng.gen_range(0.0..2.0 * PI);
        let r = (1.0 - z * z).sqrt();
        dirs.push(DVec3::new(r * p.cos(), r * p.sin(), z));
    }
    for name in MODELS {
        let reg = reg
            .get(name)
            .unwrap_or_else(|| panic!("{name} is not registered"));
        for trial in 0..24 {
            // Numbers from the bounds (or the typical range): the bounds themselves in the
            // first trials, then random values.
            let args: Vec<String> = reg
                .params
                .iter()
                .map(|spec| {
                    let lo = spec.lower.as_ref().unwrap().numbers();
                    let hi = spec.upper.as_ref().unwrap().numbers();
                    let nums: Vec<f64> = lo
                        .iter()
                        .zip(&hi)
                        .map(|(&l, &h)| {
                            let (l, h) = spec.typical.unwrap_or((l, h));
                            match trial {
                                0 => l,
                                1 => h,
                                2 => l + 1e-9 * (h - l),
                                _ => rng.gen_range(l..=h),
                            }
                        })
                        .collect();
                    let v = if nums.len() == 1 {
                        format!("{}", nums[0])
                    } else {
                        format!(
                            "[{}]",
                            nums.iter()
                                .map(|x| format!("{x}"))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    };
                    format!("{} = {v}", spec.name)
                })
                .collect();
            let s = format!("{name}({})", args.join(", "));
            let b = parse(&s);
            for &wi in &dirs {
                for &wo in &dirs {
                    check_finite(&*b, &s, wi, wo);
                }
            }
        }
    }
}
