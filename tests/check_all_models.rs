//! Every check on every registered model (looping over the registry, so new models are covered
//! automatically), at the parameter sets `bbm check all --all-models` uses, at a reduced but
//! still defect-catching strength, with fixed seeds.
//!
//! Overall significance: 0.01 for the whole suite, split by Šidák over every statistical
//! criterion (reflectance, pdfInt and sample of every model configuration), so the suite fails
//! by chance with probability below 1% — and, the seeds being fixed, never flakes. A model that
//! fails here is printed with the failing criteria and its figures: the failure is real at
//! this significance (decide whether the model or the check is wrong; nothing is skipped except
//! models that need a data file, i.e. Merl).

use bbm::math::stats::sidak;
use bbm::tools::check::catalogue::{
    configs, known_failure, CatalogueOptions, KNOWN_FAILURES, STATISTICAL,
};
use bbm::tools::check::defects::{Broken, Defect};
use bbm::tools::check::{run_check, AllOptions, CHECKS};
use bbm::Registry;

/// The suite's strength: 20,000 samples for the Monte Carlo checks (2 out directions for
/// reflectance, 3 trials for pdfInt) and 50,000 samples x 3 trials, 10 x 20 bins, ~600 pdf
/// evaluations per bin for the chi-square test.
fn suite_options(significance: f64) -> AllOptions {
    let mut o = AllOptions::default()
        .with_seed_and_significance(2026, significance)
        .with_samples(Some(20_000))
        .with_trials(Some(3));
    o.reflectance.directions = Some(2);
    // The chi-square test at its own sample count and BBM's bins.
    o.sample.samples = Some(50_000);
    o.sample.pdf_samples = Some(612);
    o
}

#[test]
fn every_check_passes_on_every_registered_model() {
    let registry = Registry::global().unwrap();
    let (cfgs, skipped) = configs(registry, None).unwrap();
    assert!(!cfgs.is_empty());
    let per = sidak(0.01, STATISTICAL.len() * cfgs.len());
    let o = suite_options(per);
    println!(
        "{} configurations; per-criterion significance {per:e}",
        cfgs.len()
    );
    let mut failures = vec![];
    let mut known_seen: Vec<(String, String)> = vec![];
    for c in &cfgs {
        let reports: Vec<_> = CHECKS
            .iter()
            .map(|&name| run_check(name, c.bsdf.as_ref(), &o.for_all()).unwrap())
            .collect();
        let line: Vec<String> = reports
            .iter()
            .map(|r| format!("{} {}", r.check, if r.passed() { "ok" } else { "FAIL" }))
            .collect();
        println!("{:<24} {:<12} {}", c.model, c.label, line.join(", "));
        for r in reports.iter().filter(|r| !r.passed()) {
            // A failure the model's own definition explains (see KNOWN_FAILURES) is expected.
            if known_failure(c.model, &c.label).is_some_and(|k| k.check == r.check) {
                known_seen.push((c.model.to_string(), c.label.to_string()));
                continue;
            }
            failures.push(format!("{} ({}):\n{}", c.model, c.label, r.text()));
        }
    }
    for s in &skipped {
        println!("skipped {} ({}): {}", s.model, s.label, s.reason);
        assert!(
            s.reason.contains("data file"),
            "{} cannot be built: {}",
            s.model,
            s.reason
        );
    }
    // Every listed known failure must still fail, so the list cannot go stale.
    for k in KNOWN_FAILURES {
        assert!(
            known_seen.iter().any(|(m, l)| m == k.model && l == k.label),
            "{} ({}) is listed as a known {} failure but passes: remove it from KNOWN_FAILURES",
            k.model,
            k.label,
            k.check
        );
    }
    assert!(
        failures.is_empty(),
        "{} failing checks:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The suite's strength still catches the planted defects on GGX (glossy and rough) and on
/// the rough dielectric (a BTDF: generalised reciprocity, the sphere, the adjoint).
#[test]
fn suite_strength_catches_planted_defects() {
    let registry = Registry::global().unwrap();
    let (cfgs, _) = configs(registry, None).unwrap();
    let per = sidak(0.01, STATISTICAL.len() * cfgs.len().max(1));
    let o = suite_options(per);
    let so = &o;
    let m = |s: &str| bbm::parse_bsdf(s).unwrap();
    for (base, other) in [
        ("GGX()", "GGX(roughness = 0.105)"),
        ("GGX(roughness = 0.5)", "GGX(roughness = 0.525)"),
        ("WalterDielectric()", "WalterDielectric(roughness = 0.105)"),
        (
            "WalterDielectric(roughness = 0.5, eta = 1.33)",
            "WalterDielectric(roughness = 0.525, eta = 1.33)",
        ),
    ] {
        let scaled = Broken::new(m(base), Defect::PdfScale(1.02));
        let r = run_check("sample", &scaled, so).unwrap();
        assert!(!r.passed(), "{}", r.text());
        let rough = Broken::new(m(base), Defect::SampleFrom(m(other)));
        let r = run_check("sample", &rough, so).unwrap();
        assert!(!r.passed(), "{}", r.text());
        let asym = Broken::new(m(base), Defect::Asymmetry(1e-6));
        assert!(!run_check("reciprocity", &asym, &o).unwrap().passed());
        let mis = Broken::new(m(base), Defect::SamplePdfScale(1.0001));
        assert!(!run_check("pdf", &mis, &o).unwrap().passed());
        let below = Broken::new(m(base), Defect::BelowHorizon(0.01));
        let mut po = o.clone();
        po.pdf.check_below_horizon = true;
        assert!(!run_check("pdf", &below, &po).unwrap().passed());
        // A dielectric scatters nearly all the energy it receives: 10% more is a gain.
        if base.starts_with("WalterDielectric") {
            let gain = Broken::new(m(base), Defect::EvalScale(1.1));
            assert!(!run_check("reflectance", &gain, &o).unwrap().passed());
        }
    }
    // Veach's adjoint: the dielectric answering importance queries with radiance.
    let adj = Broken::new(m("WalterDielectric()"), Defect::RadianceForImportance);
    assert!(!run_check("adjoint", &adj, &o).unwrap().passed());
    let fine = Broken::new(m("GGX()"), Defect::RadianceForImportance);
    assert!(run_check("adjoint", &fine, &o).unwrap().passed());
    let lamb = Broken::new(m("Lambertian()"), Defect::PdfScale(1.02));
    assert!(!run_check("sample", &lamb, so).unwrap().passed());
    assert!(!run_check("reflectance", &lamb, &o).unwrap().passed());
    let gain = Broken::new(m("Lambertian()"), Defect::EvalScale(3.0));
    assert!(!run_check("reflectance", &gain, &o).unwrap().passed());
}

/// Writes docs/validation.md (and docs/validation.json) exactly as
/// `bbm check all --all-models --report docs/validation.md` does, for when the CLI is not at
/// hand: `cargo test --release --test check_all_models -- --ignored write_validation_report`.
#[test]
#[ignore]
fn write_validation_report() {
    use bbm::tools::check::catalogue::{run_catalogue, write_report};
    let o = CatalogueOptions {
        significance: 0.01,
        data_file: std::env::var("BBM_MERL_FILE").ok(),
        ..CatalogueOptions::default()
    };
    let cat = run_catalogue(&o, false).unwrap();
    let docs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs");
    write_report(&cat, &docs.join("validation.md")).unwrap();
    write_report(&cat, &docs.join("validation.json")).unwrap();
    print!("{}", cat.table());
}
