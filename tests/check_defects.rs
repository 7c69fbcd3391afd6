//! Proof that the checks can fail: each check passes on a correct model and fails on the same
//! model with one planted defect (`bbm::tools::check::defects`). Seeds are fixed (the
//! default seed 0), so every verdict here is reproducible.
//!
//! Strength needed by the chi-square test (measured with these seeds, 10 x 20 bins, 10 trials,
//! α = 0.01 with Šidák over the trials; run with `--nocapture` for the figures):
//! - 5% roughness mismatch (GGX α = 0.1 sampled with α = 0.105; also α = 0.3): not detected at
//!   3,000 samples (min p 0.04 / 0.001), detected from 10,000 samples (min p 8e-5 / 1e-4),
//!   p ~ 1e-10 at 30,000 and p ~ 1e-54 at BBM's default 100,000. Beckmann (CookTorranceWalter
//!   and CookTorranceHeitz at roughness 0.2 vs 0.21): p ~ 3e-196 at the default.
//! - 2% pdf scale: the deterministic mass criterion (∫pdf ≤ 1 + 1e-4) fails at any sample
//!   count; the χ² statistic alone (through the not-histogrammed cell) reaches p ~ 4e-7 at 3,000
//!   samples on GGX, and on Lambertian (no sample is lost there, every expected count is just
//!   2% high) p ~ 2e-5 at 100,000.
//!
//! So BBM's default strength (100,000 samples, 10 x 20 bins, 10 trials, 4096 pdf evaluations
//! per bin) detects both defects on GGX, Lambertian (scale) and Beckmann lobes.

use bbm::bsdf::{Bsdf, Component, TransportMode};
use bbm::math::DVec3;
use bbm::tools::check::defects::{Broken, Defect};
use bbm::tools::check::{run_check, AllOptions, CheckResult, Status};

fn model(s: &str) -> Box<dyn Bsdf> {
    bbm::parse_bsdf(s).unwrap_or_else(|e| panic!("{s}: {e}"))
}

fn broken(s: &str, d: Defect) -> Box<dyn Bsdf> {
    Box::new(Broken::new(model(s), d))
}

fn run(check: &str, b: &dyn Bsdf, o: &AllOptions) -> CheckResult {
    let r = run_check(check, b, o).unwrap();
    println!("{}\n{}", r.bsdf, r.text());
    r
}

fn status(r: &CheckResult, criterion: &str) -> Status {
    r.criteria
        .iter()
        .find(|c| c.name == criterion)
        .unwrap_or_else(|| panic!("no criterion {criterion} in {}", r.text()))
        .status
}

fn assert_passes(check: &str, b: &dyn Bsdf, o: &AllOptions) {
    let r = run(check, b, o);
    assert!(
        r.passed(),
        "{check} should pass on {}:\n{}",
        r.bsdf,
        r.text()
    );
}

fn assert_fails(check: &str, criterion: &str, b: &dyn Bsdf, o: &AllOptions) -> CheckResult {
    let r = run(check, b, o);
    assert_eq!(
        status(&r, criterion),
        Status::Fail,
        "{check}/{criterion} should fail on {}:\n{}",
        r.bsdf,
        r.text()
    );
    assert!(!r.passed());
    r
}

#[test]
fn reflectance_catches_energy_gain_and_wrong_sample_weights() {
    let mut o = AllOptions::default();
    o.reflectance.directions = Some(3);
    for m in ["Lambertian()", "GGX(roughness = 0.3)"] {
        assert_passes("reflectance", model(m).as_ref(), &o);
    }
    // Lambertian with albedo 0.5 scaled by 3: directional albedo 1.5.
    assert_fails(
        "reflectance",
        "energy",
        broken("Lambertian()", Defect::EvalScale(3.0)).as_ref(),
        &o,
    );
    // Sample weights off by 2%: the BSDF-sampled estimate disagrees with the cosine one.
    assert_fails(
        "reflectance",
        "agreement",
        broken("Lambertian()", Defect::PdfScale(1.02)).as_ref(),
        &o,
    );
    assert_fails(
        "reflectance",
        "agreement",
        broken("GGX(roughness = 0.3, albedo = 1)", Defect::PdfScale(1.1)).as_ref(),
        &o,
    );
}

#[test]
fn reciprocity_and_adjoint_catch_broken_symmetry() {
    let o = AllOptions::default();
    for m in ["Lambertian()", "GGX()", "GGX(roughness = 0.5)"] {
        assert_passes("reciprocity", model(m).as_ref(), &o);
        assert_passes("adjoint", model(m).as_ref(), &o);
    }
    for k in [1e-2, 1e-6] {
        let b = broken("GGX()", Defect::Asymmetry(k));
        assert_fails("reciprocity", "reciprocity", b.as_ref(), &o);
        assert_fails("adjoint", "adjoint", b.as_ref(), &o);
        let b = broken("Lambertian()", Defect::Asymmetry(k));
        assert_fails("reciprocity", "reciprocity", b.as_ref(), &o);
    }
    // A model declared non-reciprocal is reported, not failed, with the measured size.
    let mut by_design = AllOptions::default();
    by_design.reciprocity.reciprocal = Some(false);
    by_design.adjoint.reciprocal = Some(false);
    let r = run(
        "reciprocity",
        broken("GGX()", Defect::Asymmetry(1e-2)).as_ref(),
        &by_design,
    );
    assert!(r.passed());
    assert_eq!(status(&r, "reciprocity"), Status::Info);
    assert!(r.criteria[0].measured.contains("non-reciprocal by design"));
    assert!(r.criteria[0].value.unwrap() > 1e-4);
}

#[test]
fn pdf_check_catches_mismatch_negative_and_below_horizon() {
    let mut o = AllOptions::default();
    o.pdf.check_below_horizon = true;
    for m in ["Lambertian()", "GGX()", "GGX(roughness = 0.8)"] {
        assert_passes("pdf", model(m).as_ref(), &o);
    }
    // sample().pdf 0.01% off pdf(): far beyond the 1e-6 tolerance.
    let r = assert_fails(
        "pdf",
        "sample pdf",
        broken("GGX()", Defect::SamplePdfScale(1.0001)).as_ref(),
        &o,
    );
    // BBM's maxError: the run stops after 10 failures.
    assert!(r.lines.iter().any(|l| l.contains("Stopped after")));
    // A negative sample pdf: the `values` criterion finds it and stops the check at that
    // batch (before the check's own `non-negative` count sees it).
    assert_fails(
        "pdf",
        "values",
        broken("Lambertian()", Defect::SamplePdfScale(-1.0)).as_ref(),
        &o,
    );
    // 1% of the samples below the horizon with their (non-zero) pdf.
    assert_fails(
        "pdf",
        "below horizon",
        broken("Lambertian()", Defect::BelowHorizon(0.01)).as_ref(),
        &o,
    );
    assert_fails(
        "pdf",
        "below horizon",
        broken("GGX()", Defect::BelowHorizon(0.01)).as_ref(),
        &o,
    );
}

#[test]
fn pdf_int_catches_a_pdf_that_integrates_above_one() {
    let o = AllOptions::default();
    for m in ["Lambertian()", "GGX(roughness = 0.5)"] {
        assert_passes("pdfInt", model(m).as_ref(), &o);
    }
    assert_fails(
        "pdfInt",
        "integral",
        broken("Lambertian()", Defect::PdfScale(1.02)).as_ref(),
        &o,
    );
    assert_fails(
        "pdfInt",
        "integral",
        broken("GGX(roughness = 0.5)", Defect::PdfScale(1.1)).as_ref(),
        &o,
    );
}

/// A sharp lobe that uniform Monte Carlo misses: the deterministic cubature still sees a 2%
/// pdf scale error, and passes the unbroken model.
#[test]
fn pdf_int_cubature_catches_a_scaled_pdf_on_a_sharp_lobe() {
    let o = AllOptions::default()
        .with_samples(Some(20_000))
        .with_trials(Some(3));
    let sharp = "GGX(roughness = 0.01)";
    assert_passes("pdfInt", model(sharp).as_ref(), &o);
    let r = assert_fails(
        "pdfInt",
        "cubature",
        broken(sharp, Defect::PdfScale(1.02)).as_ref(),
        &o,
    );
    // Monte Carlo alone does not see it at this strength.
    assert_eq!(status(&r, "integral"), Status::Pass, "{}", r.text());
}

/// A test-only Beckmann microfacet model (Walter et al. 2007: normalised Beckmann D, Smith G1,
/// sampling of D(m)·cos θm), to verify the chi-square method on a Beckmann lobe on branches
/// where the catalogue's Beckmann models are absent.
mod beckmann {
    use bbm::math::special::erf;
    use bbm::math::DVec3;
    use bbm::math::V3;
    use bbm::models::fresnel::cook::Cook;
    use bbm::models::masking::uncorrelated::Uncorrelated;
    use bbm::models::microfacet::{Microfacet, WALTER};
    use bbm::models::ndf::{Distribution, Ndf};
    use bbm::Spectrum;
    use std::f64::consts::PI;

    #[derive(Debug, Clone)]
    pub struct Beckmann(pub f64);

    impl Distribution<f64> for Beckmann {
        fn d_of(&self, m: V3<f64>) -> f64 {
            let m = DVec3::from(m);
            if m.z <= 0.0 {
                return 0.0;
            }
            let c2 = m.z * m.z;
            let t2 = (1.0 - c2).max(0.0) / c2;
            let a2 = self.0 * self.0;
            (-t2 / a2).exp() / (PI * a2 * c2 * c2)
        }

        fn g1_of(&self, v: V3<f64>, m: V3<f64>) -> f64 {
            let v = DVec3::from(v);
            let m = DVec3::from(m);
            if v.z <= 0.0 || v.dot(m) <= 0.0 {
                return 0.0;
            }
            let s = (1.0 - v.z * v.z).max(0.0).sqrt();
            if s == 0.0 {
                return 1.0;
            }
            let a = v.z / (self.0 * s);
            let lambda = 0.5 * (erf(a) - 1.0) + (-a * a).exp() / (2.0 * a * PI.sqrt());
            1.0 / (1.0 + lambda)
        }
        fn pdf_of(&self, _wo: V3<f64>, m: V3<f64>) -> f64 {
            let m = DVec3::from(m);
            self.d(m) * m.z.max(0.0)
        }
    }

    impl Ndf for Beckmann {
        fn sample(&self, _wo: DVec3, u: [f64; 2]) -> DVec3 {
            let t2 = -self.0 * self.0 * (1.0 - u[0]).max(1e-300).ln();
            let c = 1.0 / (1.0 + t2).sqrt();
            let s = (1.0 - c * c).max(0.0).sqrt();
            let (sp, cp) = (2.0 * PI * u[1]).sin_cos();
            DVec3::new(s * cp, s * sp, c)
        }
    }

    pub fn model(alpha: f64) -> Box<dyn bbm::Bsdf> {
        Box::new(Microfacet {
            name: "TestBeckmann",
            values: vec![],
            albedo: Spectrum::splat(1.0).into(),
            ndf: Beckmann(alpha),
            masking: Uncorrelated,
            fresnel: Cook { eta: 1.5 },
            normalization: WALTER,
        })
    }
}

/// The defects must fail at BBM's default strength and significance (0.01, Šidák over the 10
/// trials); the correct model must pass at the suite-wide level 1e-4 (at 0.01 a correct model
/// fails by chance for 1% of seeds: CookTorranceWalter(roughness = 0.2) with seed 0 has one
/// trial at p = 5e-4, while that direction gives p = 0.65 at 4,000,000 samples).
fn chi2_detects(
    name: &str,
    good: Box<dyn Bsdf>,
    scaled: Box<dyn Bsdf>,
    rough: Option<Box<dyn Bsdf>>,
) {
    let o = AllOptions::default();
    println!("== {name}");
    let strict = AllOptions::default().with_seed_and_significance(0, 1e-4);
    assert_passes("sample", good.as_ref(), &strict);
    let r = run("sample", scaled.as_ref(), &o);
    assert!(
        !r.passed(),
        "2% pdf scale on {name} not detected:\n{}",
        r.text()
    );
    if let Some(rough) = rough {
        let r = assert_fails("sample", "chi-square", rough.as_ref(), &o);
        assert!(r
            .criteria
            .iter()
            .any(|c| c.name == "chi-square" && c.value.is_some_and(|p| p < 1e-6)));
    }
}

#[test]
fn chi_square_detects_2pct_scale_and_5pct_roughness_on_ggx_and_lambertian() {
    chi2_detects(
        "GGX",
        model("GGX()"),
        broken("GGX()", Defect::PdfScale(1.02)),
        Some(broken(
            "GGX()",
            Defect::SampleFrom(model("GGX(roughness = 0.105)")),
        )),
    );
    chi2_detects(
        "GGX(roughness = 0.3)",
        model("GGX(roughness = 0.3)"),
        broken("GGX(roughness = 0.3)", Defect::PdfScale(1.02)),
        Some(broken(
            "GGX(roughness = 0.3)",
            Defect::SampleFrom(model("GGX(roughness = 0.315)")),
        )),
    );
    chi2_detects(
        "Lambertian",
        model("Lambertian()"),
        broken("Lambertian()", Defect::PdfScale(1.02)),
        None,
    );
}

#[test]
fn chi_square_detects_2pct_scale_and_5pct_roughness_on_a_beckmann_lobe() {
    let scaled: Box<dyn Bsdf> = Box::new(Broken::new(beckmann::model(0.2), Defect::PdfScale(1.02)));
    let rough: Box<dyn Bsdf> = Box::new(Broken::new(
        beckmann::model(0.2),
        Defect::SampleFrom(beckmann::model(0.21)),
    ));
    chi2_detects(
        "TestBeckmann(0.2)",
        beckmann::model(0.2),
        scaled,
        Some(rough),
    );
}

/// The catalogue's Beckmann models (they land from another branch; on a branch without them
/// this test fails to find them, which is expected until the merge).
#[test]
fn chi_square_detects_2pct_scale_and_5pct_roughness_on_catalogue_beckmann_models() {
    for (m, r) in [
        (
            "CookTorranceWalter(roughness = 0.2)",
            "CookTorranceWalter(roughness = 0.21)",
        ),
        (
            "CookTorranceHeitz(roughness = [0.2, 0.2])",
            "CookTorranceHeitz(roughness = [0.21, 0.21])",
        ),
    ] {
        chi2_detects(
            m,
            model(m),
            broken(m, Defect::PdfScale(1.02)),
            Some(broken(m, Defect::SampleFrom(model(r)))),
        );
    }
}

#[test]
fn chi_square_fails_samples_in_empty_bins() {
    let o = AllOptions::default();
    let r = assert_fails(
        "sample",
        "zero bins",
        broken("GGX(roughness = 0.3)", Defect::BelowHorizon(0.01)).as_ref(),
        &o,
    );
    println!("{}", r.text());
}

#[test]
fn chi_square_plot_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("chi2.png");
    let mut o = AllOptions::default().with_trials(Some(2));
    o.sample.plot = Some(path.clone());
    let b = broken("GGX()", Defect::SampleFrom(model("GGX(roughness = 0.12)")));
    let r = run("sample", b.as_ref(), &o);
    assert!(!r.passed());
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let b = model("GGX(roughness = 0.3)");
    let o = AllOptions::default()
        .with_seed_and_significance(7, 0.01)
        .with_samples(Some(20_000))
        .with_trials(Some(2));
    let run_with = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            bbm::tools::check::CHECKS
                .iter()
                .map(|c| run_check(c, b.as_ref(), &o).unwrap().json().to_string())
                .collect::<Vec<_>>()
        })
    };
    assert_eq!(run_with(1), run_with(3));
    // A different seed gives different figures.
    let o2 = o.clone().with_seed_and_significance(8, 0.01);
    assert_ne!(
        run_check("sample", b.as_ref(), &o)
            .unwrap()
            .json()
            .to_string(),
        run_check("sample", b.as_ref(), &o2)
            .unwrap()
            .json()
            .to_string()
    );
}

#[test]
fn wrappers_plant_only_their_defect() {
    // The broken wrappers keep what they do not break (guards the defect tests themselves).
    let g = model("GGX()");
    let wi = DVec3::new(0.3, 0.1, 0.9).normalize();
    let wo = DVec3::new(-0.2, 0.0, 0.97).normalize();
    let b = Broken::new(model("GGX()"), Defect::PdfScale(1.02));
    assert_eq!(
        b.eval(wi, wo, Component::ALL, TransportMode::Radiance),
        g.eval(wi, wo, Component::ALL, TransportMode::Radiance)
    );
    let p = g.pdf(wi, wo, Component::ALL, TransportMode::Radiance);
    assert!((b.pdf(wi, wo, Component::ALL, TransportMode::Radiance) - 1.02 * p).abs() < 1e-12 * p);
}

/// A BTDF (registry flag `transmission`): generalised reciprocity, the below-horizon samples
/// of refraction are no defect, and the reflectance check splits the scattered energy into
/// its reflected and transmitted parts, which add up to 1 for a nearly smooth dielectric
/// (the Fresnel reflectance 0.04 at normal incidence for η = 1.5).
#[test]
fn btdf_checks_use_generalised_reciprocity_and_split_the_energy() {
    let mut o = AllOptions::default().with_samples(Some(50_000));
    o.reflectance.directions = Some(2);
    let smooth = model("WalterDielectric(roughness = 0.02, eta = 1.5)");
    for check in ["reciprocity", "adjoint", "pdf", "pdfInt", "reflectance"] {
        assert_passes(check, smooth.as_ref(), &o);
    }
    let mut below = o.clone();
    below.pdf.check_below_horizon = true;
    assert_passes("pdf", smooth.as_ref(), &below);
    let r = run("reflectance", smooth.as_ref(), &o);
    let dirs = r.figures["directions"].as_array().unwrap();
    assert_eq!(dirs.len(), 4, "views above and below");
    let num = |v: &serde_json::Value| v[0].as_f64().unwrap();
    let normal = &dirs[0];
    let (all, t) = (
        num(&normal["cubature"]),
        num(&normal["transmitted"]["cubature"]),
    );
    assert!((all - 1.0).abs() < 5e-3, "R + T = {all}");
    assert!((all - t - 0.04).abs() < 2e-3, "R = {}", all - t);
    // From inside at normal incidence: the same split (Stokes), T in energy, not radiance.
    let inside = &dirs[2];
    assert!(num(&inside["out"]) == 0.0 && inside["out"][2].as_f64().unwrap() < 0.0);
    let t_in = num(&inside["transmitted"]["cubature"]);
    assert!((t_in - t).abs() < 5e-3, "{t_in} vs {t}");
    // Plain reciprocity f(i, o) = f(o, i) does not hold for refraction: the check compares
    // the generalised form; a planted asymmetry still fails it.
    let refr = (
        DVec3::new(0.3, 0.1, 0.9).normalize(),
        DVec3::new(-0.2, 0.0, -0.95).normalize(),
    );
    let a = smooth.eval(refr.0, refr.1, Component::ALL, TransportMode::Radiance)[0];
    let b = smooth.eval(refr.1, refr.0, Component::ALL, TransportMode::Radiance)[0];
    assert!(a > 0.0 && (a / b - 1.0).abs() > 0.5, "{a} {b}");
    let asym = broken("WalterDielectric(roughness = 0.3)", Defect::Asymmetry(1e-6));
    assert_fails("reciprocity", "reciprocity", asym.as_ref(), &o);
    let adj = broken(
        "WalterDielectric(roughness = 0.3)",
        Defect::RadianceForImportance,
    );
    assert_fails("adjoint", "adjoint", adj.as_ref(), &o);
}

/// Every check fails a model that is negative, or non-finite, in part of the sphere only, on
/// its `values` criterion with the offending query in the report (text and JSON); the
/// unbroken model passes it.
#[test]
fn every_check_fails_a_model_negative_or_non_finite_somewhere() {
    let o = AllOptions::default()
        .with_samples(Some(20_000))
        .with_trials(Some(2));
    for m in ["Lambertian()", "GGX(roughness = 0.3)"] {
        for check in bbm::tools::check::CHECKS {
            let clean = run(check, model(m).as_ref(), &o);
            assert_eq!(status(&clean, "values"), Status::Pass, "{}", clean.text());
            for (defect, what) in [
                (Defect::NegativeWhere(0.5), "negative"),
                (Defect::NonFiniteWhere(0.5), "non-finite"),
            ] {
                let b = broken(m, defect);
                let r = assert_fails(check, "values", b.as_ref(), &o);
                let line = r
                    .criteria
                    .iter()
                    .find(|c| c.name == "values")
                    .unwrap()
                    .line();
                assert!(line.contains("(at ") && line.contains("out = ["), "{line}");
                let j = &r.json()["figures"]["values"];
                let key = if what == "negative" {
                    "negative"
                } else {
                    "non_finite"
                };
                assert!(j[key].as_u64().unwrap() > 0, "{check} {what}: {j}");
                assert!(j["examples"][0]["out"].is_array(), "{j}");
            }
        }
    }
}

/// A model with the defect a check would have missed (negative where in.x > 0.5): only the
/// `values` criterion fails it; the others, judged on a stopped model, are not judged.
#[test]
fn without_the_values_criterion_a_negative_model_passes_reciprocity() {
    let o = AllOptions::default().with_samples(Some(20_000));
    let b = broken("Lambertian()", Defect::NegativeWhere(0.5));
    let r = run("reciprocity", b.as_ref(), &o);
    let others: Vec<_> = r.criteria.iter().filter(|c| c.name != "values").collect();
    assert!(
        !others.is_empty() && others.iter().all(|c| c.passed()),
        "{}",
        r.text()
    );
    assert!(r.failed());
}

/// Counts the batch calls a check makes.
#[derive(Debug)]
struct Calls {
    inner: Box<dyn Bsdf>,
    calls: std::sync::atomic::AtomicUsize,
}

impl Calls {
    fn count(&self) {
        self.calls
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    }
    fn n(&self) -> usize {
        self.calls.load(std::sync::atomic::Ordering::Relaxed)
    }
}

impl Bsdf for Calls {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn param_values(&self) -> Vec<bbm::params::ParamValue> {
        self.inner.param_values()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> bbm::Spectrum {
        self.count();
        self.inner.eval(wi, wo, c, u)
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        m: TransportMode,
    ) -> Option<bbm::BsdfSample> {
        self.count();
        self.inner.sample(wo, u, c, m)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> f64 {
        self.count();
        self.inner.pdf(wi, wo, c, u)
    }
    fn reflectance(&self, wo: DVec3, c: Component, u: TransportMode) -> bbm::Spectrum {
        self.count();
        self.inner.reflectance(wo, c, u)
    }
    fn eval_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [bbm::Spectrum],
    ) {
        self.count();
        for ((r, &i), &o) in out.iter_mut().zip(wi).zip(wo) {
            *r = self.inner.eval(i, o, c, u);
        }
    }
    fn pdf_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [f64],
    ) {
        self.count();
        for ((r, &i), &o) in out.iter_mut().zip(wi).zip(wo) {
            *r = self.inner.pdf(i, o, c, u);
        }
    }
    fn sample_batch(
        &self,
        wo: &[DVec3],
        u: &[[f64; 2]],
        c: Component,
        m: TransportMode,
        out: &mut [Option<bbm::BsdfSample>],
    ) {
        self.count();
        for ((r, &o), &u) in out.iter_mut().zip(wo).zip(u) {
            *r = self.inner.sample(o, u, c, m);
        }
    }
}

/// A check stops asking a model at its first invalid batch: the sample check of a model that
/// is NaN everywhere makes at most one batch call per thread (in flight when the first one
/// came back), where the run of a valid model makes dozens.
#[test]
fn a_check_stops_at_the_first_invalid_batch() {
    let o = AllOptions::default()
        .with_samples(Some(20_000))
        .with_trials(Some(4));
    let calls = |defect: Option<Defect>| {
        let inner = match defect {
            Some(d) => broken("GGX(roughness = 0.3)", d),
            None => model("GGX(roughness = 0.3)"),
        };
        let b = Calls {
            inner,
            calls: 0.into(),
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let r = pool.install(|| run_check("sample", &b, &o).unwrap());
        (b.n(), r)
    };
    let (valid, _) = calls(None);
    let (nan, r) = calls(Some(Defect::NonFiniteWhere(-2.0)));
    assert!(valid > 20, "{valid}");
    assert!(nan <= 2, "{nan} batch calls after the first invalid one");
    assert_eq!(status(&r, "values"), Status::Fail);
    assert!(r
        .criteria
        .iter()
        .filter(|c| c.name != "values")
        .all(|c| c.status != Status::Pass));
    assert!(r.json()["figures"]["values"]["stopped"].as_bool().unwrap());
}

/// Renders and plots count the negative and non-finite values of the model (the CLI warns
/// with them, `--strict` refuses; tests/cli_render.rs); a valid model gives none.
#[test]
fn renders_and_plots_count_invalid_values() {
    use bbm::tools::plot::{plot, PlotKind, PlotOptions};
    use bbm::tools::progress::Progress;
    use bbm::tools::render::{render_sphere, RenderOptions};
    use bbm::tools::watch::counted;
    let r = RenderOptions {
        width: 32,
        height: 32,
        light: DVec3::new(0.6, 0.0, 0.8),
    };
    let p = |kind| PlotOptions {
        kind,
        width: 32,
        height: 16,
        view: DVec3::new(0.6, 0.0, 0.8),
        samples: 1,
        scale: 1.0,
        mask_zero: false,
        seed: 1,
    };
    let hidden = Progress::hidden();
    let tallies = |b: &dyn Bsdf| {
        let mut t = vec![counted(b, |b| render_sphere(b, &r, &hidden)).1];
        for kind in [PlotKind::Eval, PlotKind::Pdf, PlotKind::Sample] {
            t.push(counted(b, |b| plot(b, &p(kind), &hidden)).1);
        }
        t
    };
    for t in tallies(model("GGX(roughness = 0.3)").as_ref()) {
        assert!(t.clean() && t.values > 0, "{t:?}");
    }
    let neg = tallies(broken("Lambertian()", Defect::NegativeWhere(0.3)).as_ref());
    let nan = tallies(broken("Lambertian()", Defect::NonFiniteWhere(0.3)).as_ref());
    // The render asks eval only, the plots eval, pdf, and samples (whose pdf NegativeWhere
    // leaves alone).
    for (k, t) in neg[..3].iter().enumerate() {
        assert!(t.negative > 0 && t.non_finite == 0, "{k}: {t:?}");
        assert!(t.warning("x").contains("(at "), "{}", t.warning("x"));
    }
    for (k, t) in nan.iter().enumerate() {
        assert!(t.non_finite > 0, "{k}: {t:?}");
    }
}
