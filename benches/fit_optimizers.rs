//! `bbm fit`'s optimisers side by side on the fitting cases of `tests/fit_recovery.rs` and on
//! BBM's alum-bronze job (Aggregate(Lambertian, NganCookTorrance) fitted to the published
//! `ngan_cooktorrance:alum-bronze` material on MERL's grid): L-BFGS with exact gradients (the
//! default for differentiable models) against Nelder-Mead (the previous default) and against
//! BBM's compass search (`optimizer/compass.h`, re-implemented in bbm), in one run. It prints
//! each optimiser's loss and time and the time ratios; it asserts nothing (these machines are
//! shared: speed is read from ratios measured together).
//!
//! Run with `cargo bench --bench fit_optimizers` (BENCH_RUNS=n for the best of n; default 1).

use bbm::tools::fit::driver::Ticker;
use bbm::tools::fit::{fit, target_for, DirectionChoice, FitSettings, LossKind, OptimizerKind};
use bbm::{parse_bsdf, Bsdf};
use std::time::Instant;

struct Case {
    name: &'static str,
    reference: Box<dyn Bsdf>,
    start: &'static str,
    loss: LossKind,
    directions: DirectionChoice,
}

fn cases() -> Vec<Case> {
    let family = |name, truth: &str, start| Case {
        name,
        reference: parse_bsdf(truth).unwrap(),
        start,
        loss: LossKind::L2,
        directions: DirectionChoice::Stratified,
    };
    let alum = bbm::fits::load_reference("ngan_cooktorrance", "alum-bronze").unwrap();
    vec![
        family(
            "Lambertian+GGX",
            "Aggregate(Lambertian(albedo = [0.2, 0.3, 0.1]), GGX(albedo = [0.6, 0.5, 0.4], roughness = 0.15, eta = 1.5))",
            "Aggregate(Lambertian(albedo = 0.9), GGX(albedo = 0.05, roughness = 0.7, eta = 3.5))",
        ),
        family(
            "Lambertian+CookTorrance",
            "Aggregate(Lambertian(albedo = [0.1, 0.2, 0.3]), CookTorrance(albedo = [0.7, 0.6, 0.5], roughness = 0.25, eta = 1.8))",
            "Aggregate(Lambertian(albedo = 0.9), CookTorrance(albedo = 0.05, roughness = 0.8, eta = 1.05))",
        ),
        family(
            "Lambertian+Ward",
            "Aggregate(Lambertian(albedo = [0.3, 0.2, 0.1]), Ward(albedo = [0.4, 0.5, 0.6], roughness = [0.15, 0.35]))",
            "Aggregate(Lambertian(albedo = 0.9), Ward(albedo = 0.05, roughness = [0.6, 0.05]))",
        ),
        family(
            "Lambertian+Phong",
            "Aggregate(Lambertian(albedo = [0.25, 0.25, 0.2]), Phong(albedo = [0.5, 0.4, 0.3], sharpness = 40))",
            "Aggregate(Lambertian(albedo = 0.9), Phong(albedo = 0.05, sharpness = 3000))",
        ),
        Case {
            name: "alum-bronze (ngan, MERL grid)",
            reference: alum.bsdf,
            start: "Aggregate(Lambertian(albedo = 0.5), NganCookTorrance(albedo = 0.5, eta = 0.8, roughness = 0.4))",
            loss: LossKind::Ngan,
            directions: DirectionChoice::Merl,
        },
        Case {
            name: "Lambertian+GGX, log loss (no closed form)",
            reference: parse_bsdf("Aggregate(Lambertian(albedo = [0.2, 0.3, 0.1]), GGX(albedo = [0.6, 0.5, 0.4], roughness = 0.15, eta = 1.5))").unwrap(),
            start: "Aggregate(Lambertian(albedo = 0.9), GGX(albedo = 0.05, roughness = 0.7, eta = 3.5))",
            loss: LossKind::E2,
            directions: DirectionChoice::Stratified,
        },
    ]
}

fn settings(c: &Case, optimizer: OptimizerKind) -> FitSettings {
    let mut s = FitSettings::new(c.loss);
    s.directions = c.directions;
    s.strata = 8;
    s.merl_stride = [1, 3, 6];
    s.starts = 2;
    s.options.max_iterations = 1500;
    s.optimizer = optimizer;
    if optimizer == OptimizerKind::Compass {
        s.options.tolerance = f32::EPSILON as f64; // BBM's
        s.options.step = 1.0;
    }
    s
}

/// Best time of `runs`, the loss and what ran.
fn time(c: &Case, optimizer: OptimizerKind, runs: usize) -> (f64, f64, String) {
    let model = parse_bsdf(c.start).unwrap();
    let s = settings(c, optimizer);
    let t = target_for(c.reference.as_ref(), &s).unwrap();
    let mut best = f64::INFINITY;
    let mut out = (0.0, String::new());
    for _ in 0..runs {
        let clock = Instant::now();
        let rep = fit(model.as_ref(), &t, &s, &Ticker::silent()).unwrap();
        best = best.min(clock.elapsed().as_secs_f64());
        let evaluations: u64 = rep.starts.iter().map(|s| s.outcome.evaluations).sum();
        out = (
            rep.loss,
            format!(
                "{} ({}), {evaluations} evaluations",
                rep.optimizer.name(),
                rep.gradients
            ),
        );
    }
    (best, out.0, out.1)
}

fn main() {
    let runs: usize = std::env::var("BENCH_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    println!("## bbm fit: L-BFGS with exact gradients vs Nelder-Mead vs BBM's compass search, best of {runs}\n");
    println!("| case | L-BFGS s / loss | Nelder-Mead s / loss | compass s / loss | NM/L-BFGS time | compass/L-BFGS time |");
    println!("|---|---|---|---|---|---|");
    for c in cases() {
        let (tl, ll, what) = time(&c, OptimizerKind::Auto, runs);
        let (tn, ln, _) = time(&c, OptimizerKind::NelderMead, runs);
        let (tc, lc, _) = time(&c, OptimizerKind::Compass, runs);
        println!(
            "| {} | {tl:.3} / {ll:.3e} | {tn:.3} / {ln:.3e} | {tc:.3} / {lc:.3e} | {:.2} | {:.2} |",
            c.name,
            tn / tl,
            tc / tl
        );
        eprintln!("  {}: default ran {what}", c.name);
    }
}
