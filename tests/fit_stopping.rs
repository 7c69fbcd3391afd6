//! When fits stop (issue 22): a fit that starts at its minimum stops early instead of
//! running to the iteration cap (the tolerances were relative to the starting loss, which is
//! near zero there); random starts are drawn where the loss has a gradient, stalled ones are
//! restarted, and the report says how many starts reached the best loss.

use bbm::tools::fit::driver::{Ticker, MAX_DRAWS};
use bbm::tools::fit::{fit, target_for, DirectionChoice, FitReport, FitSettings, LossKind};
use bbm::{parse_bsdf, Bsdf};

fn run(model: &str, reference: &dyn Bsdf, s: &FitSettings) -> FitReport {
    let t = target_for(reference, s).unwrap();
    let m = parse_bsdf(model).unwrap();
    fit(m.as_ref(), &t, s, &Ticker::silent()).unwrap()
}

fn published(file: &str, material: &str) -> (String, Box<dyn Bsdf>) {
    let f = bbm::fits::open(file).unwrap();
    let string = f.bsdf_string(f.get(material).unwrap()).to_string();
    (
        string,
        bbm::fits::load_reference(file, material).unwrap().bsdf,
    )
}

#[test]
fn a_model_refitted_to_its_published_material_stops_early() {
    // Issue 22: LowCookTorrance against low_cooktorrance_E2:alum-bronze under E2 ran all 2,000
    // iterations (172 s); its loss stalls at ~5e-17 (rounding) after ~30.
    let (model, reference) = published("low_cooktorrance_E2", "alum-bronze");
    let mut s = FitSettings::new(LossKind::E2);
    s.starts = 1;
    let rep = run(&model, reference.as_ref(), &s);
    let it = rep.starts[0].outcome.iterations;
    assert!(
        it < s.options.max_iterations / 10,
        "{it} iterations of {}",
        s.options.max_iterations
    );
    // At the rounding level of the loss, as before the fix: 3.4e-17 after 146 iterations in
    // this tree (859 s on a loaded machine; the issue saw 2,000), 5.3e-17 after 49 now; the
    // 2e-17 between them is below what the loss's rounding resolves, and a tolerance that
    // waited for it would run as long as before.
    assert!(rep.loss <= 1e-16, "loss {} after {it} iterations", rep.loss);
}

#[test]
fn a_self_fit_stops_early_under_every_loss_and_optimizer() {
    let truth = "Aggregate(Lambertian(albedo = [0.2, 0.3, 0.1]), GGX(albedo = [0.6, 0.5, 0.4], roughness = 0.15, eta = 1.5))";
    let reference = parse_bsdf(truth).unwrap();
    for loss in [LossKind::L2, LossKind::E2, LossKind::Log] {
        for optimizer in [
            bbm::tools::fit::OptimizerKind::Lbfgs,
            bbm::tools::fit::OptimizerKind::NelderMead,
        ] {
            let mut s = FitSettings::new(loss);
            s.directions = DirectionChoice::Stratified;
            s.strata = 6;
            s.starts = 1;
            s.optimizer = optimizer;
            let rep = run(truth, reference.as_ref(), &s);
            let it = rep.starts[0].outcome.iterations;
            assert!(it < 400, "{loss:?} {optimizer:?}: {it} iterations");
            assert!(
                rep.loss < 1e-12,
                "{loss:?} {optimizer:?}: loss {}",
                rep.loss
            );
        }
    }
}

#[test]
fn random_starts_are_drawn_where_the_loss_has_a_gradient() {
    // Issue 22: a random NganCookTorrance start at roughness 1.3e-4 (drawn log-uniformly
    // down to the bound) is a lobe no direction pair sees: the loss is flat, the start stopped
    // after 0 iterations and its loss was reported as a result.
    let (model, reference) = published("ngan_cooktorrance", "alum-bronze");
    let mut s = FitSettings::new(LossKind::L2);
    s.directions = DirectionChoice::Stratified;
    s.strata = 8;
    s.starts = 8;
    s.options.max_iterations = 300;
    let rep = run(&model, reference.as_ref(), &s);
    let k = rep
        .names
        .iter()
        .position(|n| n == "NganCookTorrance.roughness")
        .unwrap();
    for r in &rep.starts {
        assert!(r.outcome.iterations > 0, "start {} did not move", r.index);
        assert!(
            r.draws <= 2 * MAX_DRAWS,
            "start {}: {} draws",
            r.index,
            r.draws
        );
        if r.index > 0 {
            let m = rep.moving.iter().position(|n| n == &rep.names[k]).unwrap();
            assert!(
                r.from[m] >= 1e-2,
                "start {} from roughness {}",
                r.index,
                r.from[m]
            );
        }
    }
    assert!(rep.reached_best >= 1 && rep.reached_best <= rep.starts.len());
    let json = rep.to_json();
    assert_eq!(json["starts_at_best"], rep.reached_best);
}

#[test]
fn the_low_fits_random_starts_reach_the_warm_starts_loss() {
    // Issue 22: random starts of the Löw fit stalled at losses 0.029-0.049 where the warm
    // start (start 0) reaches 7e-17; stalled starts are restarted from a new draw.
    let (model, reference) = published("low_cooktorrance_E2", "alum-bronze");
    let mut s = FitSettings::new(LossKind::E2);
    s.strata = 8;
    s.starts = 4;
    s.options.max_iterations = 500;
    let rep = run(&model, reference.as_ref(), &s);
    assert!(rep.loss < 1e-12, "loss {}", rep.loss);
    assert!(
        rep.reached_best >= 2,
        "{} of {} starts reached {:e}: {:?}",
        rep.reached_best,
        rep.starts.len(),
        rep.loss,
        rep.starts
            .iter()
            .map(|r| (r.outcome.loss, r.restarted))
            .collect::<Vec<_>>()
    );
    assert!(rep.starts.iter().any(|r| r.restarted) || rep.reached_best == 4);
}
