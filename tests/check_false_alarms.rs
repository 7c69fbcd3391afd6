//! False alarms and power of the chi-square `sample` check, measured over many seeds.
//!
//! False alarms: for correct models of every kind (glossy, rough, anisotropic, aggregate,
//! tabulated) at two fixed out directions, the expected counts are integrated once and the
//! histogram of BBM's default 100,000 samples is drawn for many independent seeds; each gives
//! the first-stage p-value of one trial. If the p-values are valid, the fraction below a level
//! is the level. The check's false-alarm rate follows: a trial fails only when its p-value and
//! that of a re-run on fresh samples are both below α₁ = 1 − (1 − α)^(1/trials), so a check of
//! `trials` trials fails a correct model with probability at most trials · r₁², with r₁ the
//! measured first-stage rate at α₁ (the two runs share only the expected counts, whose error
//! is below 0.01 samples per bin).
//!
//! Power: the planted defects of `check_defects.rs` at the default strength, and a defect near
//! the detection threshold, over many seeds, with the two-stage rule.
//!
//! Run with `--nocapture` for the figures (docs/checks.md quotes them).

use bbm::bsdf::Bsdf;
use bbm::math::stats::sidak;
use bbm::math::{warp, DVec3};
use bbm::tools::check::defects::{Broken, Defect};
use bbm::tools::check::sample::{bin_integrals, histograms, statistic, Bins, Expected};
use bbm::tools::check::{run_check, AllOptions};

const BINS: Bins = Bins { theta: 10, phi: 20 };

fn model(s: &str) -> Box<dyn Bsdf> {
    bbm::parse_bsdf(s).unwrap_or_else(|e| panic!("{s}: {e}"))
}

fn directions() -> [DVec3; 2] {
    [
        warp::uniform_hemisphere([0.35, 0.1]),
        warp::uniform_hemisphere([0.85, 0.6]),
    ]
}

/// First-stage p-values of `seeds` independent trials of `samples` samples at `out` (the
/// expected counts integrated once, with the check's default grid).
fn p_values(b: &dyn Bsdf, out: DVec3, samples: usize, seeds: usize, seed: u64) -> Vec<f64> {
    let n = samples as f64;
    let est = bin_integrals(b, &[out], BINS, 16, n);
    let expected = Expected::new(&est[0], n);
    let trials: Vec<(usize, DVec3)> = (0..seeds).map(|k| (k, out)).collect();
    histograms(b, &trials, samples, BINS, false, seed, 0xCA1)
        .iter()
        .map(|h| statistic(h, &expected).p.unwrap_or(1.0))
        .collect()
}

fn below(ps: &[f64], level: f64) -> usize {
    ps.iter().filter(|&&p| p < level).count()
}

/// An upper 99% confidence bound on a Poisson mean given `k` events (Wilson–Hilferty).
fn poisson_upper(k: usize) -> f64 {
    let z = 2.326;
    let k1 = k as f64 + 1.0;
    k1 * (1.0 - 1.0 / (9.0 * k1) + z / (3.0 * k1.sqrt())).powi(3)
}

#[test]
fn correct_models_fail_a_default_check_with_probability_below_1e_4() {
    let models = [
        "GGX()",
        "GGX(roughness = 0.5)",
        "AshikhminShirleyFull(sharpness = [10, 100])",
        "GGXHeitz(roughness = [0.05, 0.3])",
        "Aggregate(Lambertian(), GGX())",
        "HeWestin()",
    ];
    let seeds = 400;
    let alpha1 = sidak(0.01, 10);
    let mut all = vec![];
    for (i, m) in models.iter().enumerate() {
        let b = model(m);
        for (j, out) in directions().into_iter().enumerate() {
            let ps = p_values(b.as_ref(), out, 100_000, seeds, (10 * i + j) as u64);
            println!(
                "{m:<44} out {j}: p < 0.05 {:>3}, < 0.01 {:>2}, < α₁ {} of {seeds}",
                below(&ps, 0.05),
                below(&ps, 0.01),
                below(&ps, alpha1)
            );
            all.extend(ps);
        }
    }
    let n = all.len() as f64;
    let (k05, k01, k1) = (below(&all, 0.05), below(&all, 0.01), below(&all, alpha1));
    let r1 = poisson_upper(k1) / n;
    let check = 10.0 * r1 * r1;
    println!(
        "{n} trials: p < 0.05 in {:.4}, p < 0.01 in {:.4}, p < α₁ = {alpha1:.5} in {:.5} \
         (99% upper bound {r1:.5}); a default check (10 trials) fails a correct model with \
         probability <= 10 · r₁² = {check:.2e}",
        k05 as f64 / n,
        k01 as f64 / n,
        k1 as f64 / n
    );
    // Valid p-values: the fractions match the levels (a p-value twice too small fails).
    assert!(
        poisson_upper(k05) / n > 0.05 && (k05 as f64) < 0.05 * n * 1.25,
        "{k05}"
    );
    assert!((k01 as f64) < 0.01 * n * 1.6, "{k01}");
    assert!(check <= 1e-4, "{check}");
}

/// Per-trial power: the fraction of seeds where the trial is below α₁ (one stage), and where
/// both the trial and its re-run on fresh samples are (the two-stage rule).
fn trial_power(b: &dyn Bsdf, samples: usize, seeds: usize) -> (f64, f64) {
    let alpha1 = sidak(0.01, 10);
    let out = directions()[1];
    let first = p_values(b, out, samples, seeds, 7);
    let again = p_values(b, out, samples, seeds, 8);
    let one = below(&first, alpha1);
    let both = first
        .iter()
        .zip(&again)
        .filter(|(p, q)| **p < alpha1 && **q < alpha1)
        .count();
    (one as f64 / seeds as f64, both as f64 / seeds as f64)
}

#[test]
fn planted_defects_fail_with_the_two_stage_rule() {
    let rough = |r: f64| {
        Broken::new(
            model("GGX()"),
            Defect::SampleFrom(model(&format!("GGX(roughness = {r})"))),
        )
    };
    // 5% roughness error: every trial at the default strength; near the threshold at 20,000
    // samples the second stage costs some power per trial (a check has 10 trials).
    let (one, two) = trial_power(&rough(0.105), 100_000, 100);
    println!("GGX 5% roughness error, 100000 samples: per-trial power {one} (one stage), {two} (two stages)");
    assert_eq!(two, 1.0);
    let (one, two) = trial_power(&rough(0.105), 20_000, 200);
    println!("GGX 5% roughness error, 20000 samples: per-trial power {one} (one stage), {two} (two stages)");
    assert!(two > 0.3 && two <= one, "{one} {two}");
    // 2% pdf scale on Lambertian: the chi-square statistic alone (no sample is lost; every
    // expected count is 2% high). The deterministic mass criterion fails it at any count.
    let scaled = Broken::new(model("Lambertian()"), Defect::PdfScale(1.02));
    let (one, two) = trial_power(&scaled, 100_000, 100);
    println!("Lambertian 2% pdf scale, 100000 samples: per-trial power {one} (one stage), {two} (two stages; chi-square alone)");
    // Whole checks at the default strength and several seeds: every one fails.
    for seed in 1..=3 {
        let o = AllOptions::default().with_seed_and_significance(seed, 0.01);
        for b in [&rough(0.105) as &dyn Bsdf, &scaled] {
            let r = run_check("sample", b, &o).unwrap();
            assert!(r.failed(), "seed {seed}: {}", r.text());
        }
    }
}

/// The Monte Carlo criteria of reflectance (agreement of the estimators) and pdfInt (∫pdf ≤ 1)
/// at a high significance (0.2), where their first-stage rate is measurable in a few hundred
/// runs: the rate of suspect runs matches the level, and the re-run confirms few.
#[test]
fn monte_carlo_criteria_are_calibrated() {
    let level = 0.2;
    let runs = 100;
    for m in [
        "GGX()",
        "GGX(roughness = 0.5)",
        "Aggregate(Lambertian(), GGX())",
    ] {
        let b = model(m);
        let (mut suspect, mut failed) = ([0; 2], [0; 2]);
        for seed in 0..runs {
            let o = AllOptions::default()
                .with_seed_and_significance(seed, level)
                .with_trials(Some(1));
            for (k, (check, mark)) in [("reflectance", "suspect:"), ("pdfInt", "above 1:")]
                .into_iter()
                .enumerate()
            {
                let r = run_check(check, b.as_ref(), &o).unwrap();
                suspect[k] += usize::from(r.lines.iter().any(|l| l.contains(mark)));
                failed[k] += usize::from(r.failed());
            }
        }
        println!(
            "{m:<32} at level {level}: reflectance suspect in {} of {runs} runs, failed {}; pdfInt suspect in {}, failed {}",
            suspect[0], failed[0], suspect[1], failed[1]
        );
        // Nominal: at most `level` of the runs are suspect (fewer where the three channels or
        // the two units are one comparison); about `level` of those are confirmed.
        for k in 0..2 {
            assert!(
                (suspect[k] as f64) < 1.5 * level * runs as f64,
                "{m}: {suspect:?}"
            );
            assert!((failed[k] as f64) < 0.1 * runs as f64, "{m}: {failed:?}");
        }
    }
}
