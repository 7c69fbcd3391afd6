//! Fitting recovers known parameters: for each model family, a reference made from the model at
//! known values (directly, and through a synthetic MERL file written at MERL's resolution) is
//! fitted from a start far away, and the parameters come back within a stated tolerance.
//! Cross-model fits (GGX to Beckmann and the reverse) reach a low loss, and a shipped fit's
//! own model fitted to it returns the published values.

use bbm::tools::fit::{fit, target_for, DirectionChoice, FitReport, FitSettings, LossKind};
use bbm::{parse_bsdf, Bsdf};

fn settings(loss: LossKind, directions: DirectionChoice) -> FitSettings {
    let mut s = FitSettings::new(loss);
    s.directions = directions;
    s.strata = 8; // 4,096 pairs
    s.merl_stride = [1, 3, 6]; // 90 × 30 × 30 cells, about half above the horizon
    s.starts = 2;
    s.options.max_iterations = 1500;
    s
}

fn run(model: &str, reference: &dyn Bsdf, s: &FitSettings) -> FitReport {
    let t = target_for(reference, s).unwrap();
    let m = parse_bsdf(model).unwrap();
    fit(
        m.as_ref(),
        &t,
        s,
        &bbm::tools::fit::driver::Ticker::silent(),
    )
    .unwrap()
}

/// Assert each named number within `tol` (relative, or absolute below 1) of `want`.
fn assert_recovered(rep: &FitReport, want: &[(&str, f64)], tol: f64, what: &str) {
    for (name, v) in want {
        let k = rep
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("{what}: no parameter {name} in {:?}", rep.names));
        let got = rep.values[k];
        assert!(
            (got - v).abs() <= tol * v.abs().max(1.0),
            "{what}: {name} = {got}, want {v} (±{tol}); fit {}",
            rep.bsdf
        );
    }
}

struct Family {
    /// MERL's table is isotropic: anisotropic families are fitted directly only.
    isotropic: bool,
    truth: &'static str,
    start: &'static str,
    want: &'static [(&'static str, f64)],
}

const FAMILIES: &[Family] = &[
    Family {
        isotropic: true,
        truth: "Aggregate(Lambertian(albedo = [0.2, 0.3, 0.1]), GGX(albedo = [0.6, 0.5, 0.4], roughness = 0.15, eta = 1.5))",
        start: "Aggregate(Lambertian(albedo = 0.9), GGX(albedo = 0.05, roughness = 0.7, eta = 3.5))",
        want: &[
            ("Lambertian.albedo[g]", 0.3),
            ("GGX.albedo[r]", 0.6),
            ("GGX.roughness", 0.15),
            ("GGX.eta", 1.5),
        ],
    },
    Family {
        isotropic: true,
        truth: "Aggregate(Lambertian(albedo = [0.1, 0.2, 0.3]), CookTorrance(albedo = [0.7, 0.6, 0.5], roughness = 0.25, eta = 1.8))",
        start: "Aggregate(Lambertian(albedo = 0.9), CookTorrance(albedo = 0.05, roughness = 0.8, eta = 1.05))",
        want: &[
            ("Lambertian.albedo[b]", 0.3),
            ("CookTorrance.albedo[g]", 0.6),
            ("CookTorrance.roughness", 0.25),
            ("CookTorrance.eta", 1.8),
        ],
    },
    Family {
        isotropic: false,
        truth: "Aggregate(Lambertian(albedo = [0.3, 0.2, 0.1]), Ward(albedo = [0.4, 0.5, 0.6], roughness = [0.15, 0.35]))",
        start: "Aggregate(Lambertian(albedo = 0.9), Ward(albedo = 0.05, roughness = [0.6, 0.05]))",
        want: &[
            ("Ward.albedo[b]", 0.6),
            ("Ward.roughness[0]", 0.15),
            ("Ward.roughness[1]", 0.35),
        ],
    },
    Family {
        isotropic: true,
        truth: "Aggregate(Lambertian(albedo = [0.3, 0.2, 0.1]), NganWard(albedo = [0.4, 0.5, 0.6], roughness = 0.2))",
        start: "Aggregate(Lambertian(albedo = 0.9), NganWard(albedo = 0.05, roughness = 0.7))",
        want: &[("NganWard.albedo[g]", 0.5), ("NganWard.roughness", 0.2)],
    },
    Family {
        isotropic: true,
        truth: "Aggregate(Lambertian(albedo = [0.25, 0.25, 0.2]), Phong(albedo = [0.5, 0.4, 0.3], sharpness = 40))",
        start: "Aggregate(Lambertian(albedo = 0.9), Phong(albedo = 0.05, sharpness = 3000))",
        want: &[("Phong.albedo[r]", 0.5), ("Phong.sharpness", 40.0)],
    },
];

#[test]
fn each_family_is_recovered_from_a_far_start() {
    for f in FAMILIES {
        let truth = parse_bsdf(f.truth).unwrap();
        for loss in [LossKind::L2, LossKind::E2] {
            let s = settings(loss, DirectionChoice::Stratified);
            let rep = run(f.start, truth.as_ref(), &s);
            eprintln!("{loss:?}: {} ({:.2} s)", rep.bsdf, rep.seconds);
            assert!(
                rep.loss < 1e-8 * rep.initial_loss,
                "{}: {}",
                f.truth,
                rep.loss
            );
            assert_recovered(&rep, f.want, 1e-4, f.truth);
        }
    }
}

#[test]
fn each_family_is_recovered_through_a_synthetic_merl_file() {
    let dir = tempfile::tempdir().unwrap();
    for (k, f) in FAMILIES.iter().enumerate().filter(|(_, f)| f.isotropic) {
        let path = dir.path().join(format!("f{k}.binary"));
        bbm::models::merl::write(&path, parse_bsdf(f.truth).unwrap().as_ref()).unwrap();
        let merl = parse_bsdf(&format!("Merl(\"{}\")", path.display())).unwrap();
        let s = settings(LossKind::Ngan, DirectionChoice::Auto);
        let rep = run(f.start, merl.as_ref(), &s);
        eprintln!("MERL {}: {} ({:.2} s)", k, rep.bsdf, rep.seconds);
        assert!(rep.directions.contains("MERL"), "{}", rep.directions);
        // The table stores each cell's corner value, which the grid samples: exact up to
        // the per-channel scaling's rounding.
        assert!(
            rep.loss < 1e-6 * rep.initial_loss,
            "{}: {} from {}",
            f.truth,
            rep.loss,
            rep.initial_loss
        );
        assert_recovered(&rep, f.want, 1e-3, f.truth);
    }
}

#[test]
fn a_planted_offset_is_caught_by_the_recovery_check() {
    // The check must fail for a reference made at other values than the ones it expects.
    let f = &FAMILIES[0];
    let shifted = parse_bsdf(&f.truth.replace("roughness = 0.15", "roughness = 0.16")).unwrap();
    let rep = run(
        f.start,
        shifted.as_ref(),
        &settings(LossKind::L2, DirectionChoice::Stratified),
    );
    let caught = std::panic::catch_unwind(|| assert_recovered(&rep, f.want, 1e-4, "planted"));
    assert!(caught.is_err());
}

#[test]
fn ggx_and_beckmann_fit_each_other_closely() {
    // The two lobes differ in shape (GGX's sharper peak and longer tail), so neither fits the
    // other exactly. Expected: the fit beats the other model at the reference's own values by
    // far, leaves a relative RMS error (the ngan loss over the reference's own) of a few
    // tens of percent at most, and finds a roughness near the reference's.
    let pairs = [("GGX", "CookTorranceWalter"), ("CookTorranceWalter", "GGX")];
    for (model, reference) in pairs {
        let values = "albedo = [0.5, 0.4, 0.3], roughness = 0.2, eta = 1.5";
        let r = parse_bsdf(&format!("{reference}({values})")).unwrap();
        let s = settings(LossKind::Ngan, DirectionChoice::Merl);
        let t = target_for(r.as_ref(), &s).unwrap();
        let energy = t.loss_of(parse_bsdf("Lambertian(albedo = 0)").unwrap().as_ref());
        let naive = t.loss_of(parse_bsdf(&format!("{model}({values})")).unwrap().as_ref());
        let rep = run(
            &format!("{model}(albedo = 0.1, roughness = 0.6, eta = 3)"),
            r.as_ref(),
            &s,
        );
        let k = rep
            .names
            .iter()
            .position(|n| n.ends_with(".roughness"))
            .unwrap();
        eprintln!(
            "{model} -> {reference}: loss {} (naive {naive}, energy {energy}): {}",
            rep.loss, rep.bsdf
        );
        assert!(
            rep.loss < 0.5 * naive,
            "{}: {} vs naive {naive}",
            rep.bsdf,
            rep.loss
        );
        assert!(
            rep.loss < 0.25 * energy,
            "{}: {} vs {energy}",
            rep.bsdf,
            rep.loss
        );
        assert!((rep.values[k] - 0.2).abs() < 0.05, "{}", rep.bsdf);
    }
}

#[test]
fn a_shipped_fit_is_returned_by_fitting_its_own_model_to_it() {
    let reference = bbm::fits::load_reference("ngan_cooktorrance", "alum-bronze").unwrap();
    let s = settings(LossKind::Ngan, DirectionChoice::Merl);
    let rep = run(
        "Aggregate(Lambertian(albedo = 0.5), NganCookTorrance(albedo = 0.5, eta = 0.8, roughness = 0.4))",
        reference.bsdf.as_ref(),
        &s,
    );
    eprintln!("{} ({:.2} s)", rep.bsdf, rep.seconds);
    // alum-bronze = Aggregate(Lambertian(albedo = [0.0886, 0.0602, 0.0299]),
    //   NganCookTorrance(albedo = [0.118, 0.0698, 0.0371], eta = 0.203, roughness = 0.0367))
    assert_recovered(
        &rep,
        &[
            ("Lambertian.albedo[r]", 0.0886),
            ("Lambertian.albedo[b]", 0.0299),
            ("NganCookTorrance.albedo[r]", 0.118),
            ("NganCookTorrance.albedo[g]", 0.0698),
            ("NganCookTorrance.eta", 0.203),
            ("NganCookTorrance.roughness", 0.0367),
        ],
        1e-4,
        "ngan_cooktorrance:alum-bronze",
    );
}

#[test]
fn exact_gradients_reach_the_loss_of_the_previous_default() {
    // The default optimiser for differentiable models (L-BFGS with exact gradients) against
    // Nelder-Mead (the default before derivatives): the same or a lower loss on each fitting
    // case, "the same" meaning within 1e-6 relative or both at the recovery floor (below 1e-12
    // of the starting loss, where the remaining loss is rounding).
    let alum = bbm::fits::load_reference("ngan_cooktorrance", "alum-bronze").unwrap();
    let mut cases: Vec<(&str, &dyn Bsdf, FitSettings)> = vec![];
    let truths: Vec<Box<dyn Bsdf>> = FAMILIES
        .iter()
        .map(|f| parse_bsdf(f.truth).unwrap())
        .collect();
    for (f, t) in FAMILIES.iter().zip(&truths) {
        cases.push((
            f.start,
            t.as_ref(),
            settings(LossKind::L2, DirectionChoice::Stratified),
        ));
    }
    cases.push((
        "Aggregate(Lambertian(albedo = 0.5), NganCookTorrance(albedo = 0.5, eta = 0.8, roughness = 0.4))",
        alum.bsdf.as_ref(),
        settings(LossKind::Ngan, DirectionChoice::Merl),
    ));
    for (start, reference, s) in cases {
        let auto = run(start, reference, &s);
        assert_eq!(auto.gradients, "exact", "{start}");
        let nm = run(
            start,
            reference,
            &FitSettings {
                optimizer: bbm::tools::fit::OptimizerKind::NelderMead,
                ..s.clone()
            },
        );
        eprintln!(
            "{start}: L-BFGS {} in {:.2} s, Nelder-Mead {} in {:.2} s",
            auto.loss, auto.seconds, nm.loss, nm.seconds
        );
        let floor = 1e-12 * auto.initial_loss;
        assert!(
            auto.loss <= nm.loss * (1.0 + 1e-6) || (auto.loss < floor && nm.loss < floor),
            "{start}: L-BFGS {} vs Nelder-Mead {}",
            auto.loss,
            nm.loss
        );
    }
}
