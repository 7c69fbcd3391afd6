//! Merl through the real binary: render-sphere and plot of synthetic MERL files, checked
//! against the analytic models the files were written from.

mod cli_support;

use bbm::image::pfm;
use bbm::parse_bsdf;
use cli_support::*;
use std::path::{Path, PathBuf};

/// Write a MERL file tabulating `model` at every cell corner of the format.
fn tabulate(dir: &Path, name: &str, model: &str) -> PathBuf {
    let path = dir.join(name);
    bbm::models::merl::write(&path, parse_bsdf(model).unwrap().as_ref()).unwrap();
    path
}

fn render(dir: &Path, bsdf: &str, out: &str, light: &str) -> Vec<f32> {
    ok(run_in(
        dir,
        &[
            "render-sphere",
            "--bsdf",
            bsdf,
            "-o",
            out,
            "--width",
            "48",
            "--height",
            "48",
            "--light",
            light,
            "-q",
        ],
    ));
    pfm::read(&dir.join(out))
        .unwrap()
        .pixels()
        .iter()
        .flatten()
        .map(|&v| v as f32)
        .collect()
}

#[test]
fn a_tabulated_lambertian_renders_exactly_like_the_model() {
    let dir = tempdir();
    let model = "Lambertian(albedo = [0.3, 0.2, 0.1])";
    let file = tabulate(dir.path(), "lambert.binary", model);
    for light in ["0,0,1", "0.6,0.3,0.7"] {
        let ours = render(
            dir.path(),
            &format!("Merl(\"{}\")", file.display()),
            "merl.pfm",
            light,
        );
        let reference = render(dir.path(), model, "model.pfm", light);
        assert_eq!(ours.len(), reference.len());
        for (k, (a, b)) in ours.iter().zip(&reference).enumerate() {
            assert!(
                (a - b).abs() <= 1e-6 * b.abs(),
                "light {light}, value {k}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn a_tabulated_glossy_model_renders_within_the_binning_error() {
    let dir = tempdir();
    let model = "GGX(albedo = [0.8, 0.6, 0.4], roughness = 0.4, eta = 1.5)";
    let file = tabulate(dir.path(), "ggx.binary", model);
    let ours = render(
        dir.path(),
        &format!("Merl(\"{}\")", file.display()),
        "merl.pfm",
        "0.4,0.2,0.9",
    );
    let reference = render(dir.path(), model, "model.pfm", "0.4,0.2,0.9");
    let mut errs: Vec<f32> = ours
        .iter()
        .zip(&reference)
        .filter(|(_, b)| **b > 1e-4)
        .map(|(a, b)| (a - b).abs() / b)
        .collect();
    assert!(errs.len() > 1000, "lit pixels: {}", errs.len());
    errs.sort_by(f32::total_cmp);
    let median = errs[errs.len() / 2];
    // The lookup takes the lower corner of each cell, so a rough lobe agrees to a few percent.
    assert!(median < 0.05, "median relative error {median}");
    // A wrong index map (e.g. in and out swapped into the difference vector, or θ_h without
    // its square-root warp) is off by far more than that: check it would be caught.
    let shifted: Vec<f32> = reference.iter().skip(48 * 3).copied().collect();
    let mut bad: Vec<f32> = ours
        .iter()
        .zip(&shifted)
        .filter(|(_, b)| **b > 1e-4)
        .map(|(a, b)| (a - b).abs() / b)
        .collect();
    bad.sort_by(f32::total_cmp);
    eprintln!(
        "median relative error {median}; with a one-row misplacement {}",
        bad[bad.len() / 2]
    );
    assert!(
        bad[bad.len() / 2] > median * 1.5,
        "the comparison must be sensitive to misplacement"
    );
}

#[test]
fn plots_of_a_merl_file_are_finite_and_pdf_matches_sampling() {
    let dir = tempdir();
    let file = tabulate(dir.path(), "ggx.binary", "GGX(roughness = 0.3)");
    let bsdf = format!("Merl(\"{}\")", file.display());
    for kind in ["eval", "pdf", "sample"] {
        ok(run_in(
            dir.path(),
            &[
                "plot",
                "--plot",
                kind,
                "--bsdf",
                &bsdf,
                "-o",
                &format!("{kind}.pfm"),
                "--width",
                "64",
                "--height",
                "32",
                "--view",
                "0.5,0,0.85",
                "--samples",
                "8",
                "--mask-zero",
                "-q",
            ],
        ));
        let img = pfm::read(&dir.path().join(format!("{kind}.pfm"))).unwrap();
        assert!(
            img.pixels().iter().flatten().all(|v| v.is_finite()),
            "{kind}"
        );
    }
    let sum = |k: &str| -> f64 {
        pfm::read(&dir.path().join(format!("{k}.pfm")))
            .unwrap()
            .pixels()
            .iter()
            .map(|p| p[0])
            .sum()
    };
    let (p, s) = (sum("pdf"), sum("sample"));
    assert!(
        (p - s).abs() < 0.02 * p.max(s),
        "pdf mass {p} vs sampled mass {s}"
    );
}
