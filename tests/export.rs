//! `bbm export` (issue 23): the exported files read back by bbm's own readers (`Rgl`, `Merl`)
//! within the tabulation's error, the error falling with resolution, the sampling of an
//! exported `.bsdf` passing bbm's chi-square and pdf-integral checks, and the command line
//! (formats, snippets, refusals, no partial files).

mod cli_support;

use bbm::math::{spherical, DVec3};
use bbm::models::merl::{decode, directions, Merl, ENTRIES};
use bbm::models::rgl::Rgl;
use bbm::tools::check::{run_check, AllOptions};
use bbm::tools::export::rgl::{tabulate, RglResolution};
use bbm::tools::export::{binary_bytes, bsdf_bytes, ExportConfig, ExportFormat};
use bbm::{parse_bsdf, Bsdf, Component, TransportMode};
use cli_support::{ok, run_in, stderr, tempdir};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

const R: TransportMode = TransportMode::Radiance;
const ALL: Component = Component::ALL;

/// Random direction pairs with both θ below `max_deg` (uniform on the cap).
fn pairs(n: usize, max_deg: f64, seed: u64) -> Vec<(DVec3, DVec3)> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let c = max_deg.to_radians().cos();
    let mut dir = || {
        let z = c + (1.0 - c) * rng.gen::<f64>();
        spherical::from_angles(2.0 * PI * rng.gen::<f64>(), z.acos())
    };
    (0..n).map(|_| (dir(), dir())).collect()
}

/// The tabulation's error: Σ |f_table − f| cos θi / Σ f cos θi over the luminance, on random
/// pairs below 80° (relative L1 of the reflected radiance).
fn relative_error(table: &dyn Bsdf, source: &dyn Bsdf) -> f64 {
    let (mut err, mut sum) = (0.0, 0.0);
    for (wi, wo) in pairs(20_000, 80.0, 5) {
        let a = table.eval(wi, wo, ALL, R).sum() * wi.z;
        let b = source.eval(wi, wo, ALL, R).sum() * wi.z;
        err += (a - b).abs();
        sum += b.abs();
    }
    err / sum
}

fn rgl_of(model: &dyn Bsdf, res: &RglResolution) -> Rgl {
    let bytes = tabulate(model, res, "test", || {}).encode();
    Rgl::from_bytes("export.bsdf", &bytes).unwrap()
}

fn res(theta_i: usize, n: usize) -> RglResolution {
    RglResolution {
        theta_i,
        phi_i: 1,
        ndf: n,
        vndf: n,
        luminance: n / 2,
    }
}

const SOURCES: [&str; 4] = [
    "Lambertian(albedo = [0.8, 0.5, 0.2])",
    "GGX(roughness = 0.3)",
    "CookTorrance(roughness = 0.2)",
    "Aggregate(Lambertian(albedo = 0.3), He())",
];

#[test]
fn an_exported_bsdf_reads_back_within_the_tabulation_error_which_falls_with_resolution() {
    for s in SOURCES {
        let m = parse_bsdf(s).unwrap();
        let coarse = relative_error(&rgl_of(m.as_ref(), &res(6, 16)), m.as_ref());
        let default = relative_error(&rgl_of(m.as_ref(), &RglResolution::default()), m.as_ref());
        eprintln!("{s}: relative error {coarse:.4} (coarse) {default:.4} (default)");
        assert!(default < 0.04, "{s}: {default}");
        assert!(default < coarse, "{s}: {default} vs {coarse}");
    }
}

#[test]
fn the_round_trip_comparison_catches_a_different_model() {
    // Planted defect: the table of GGX(0.3) compared with GGX(0.36) must show a large error.
    let m = parse_bsdf("GGX(roughness = 0.3)").unwrap();
    let other = parse_bsdf("GGX(roughness = 0.36)").unwrap();
    let table = rgl_of(m.as_ref(), &RglResolution::default());
    let e = relative_error(&table, other.as_ref());
    assert!(e > 0.05, "{e}");
}

#[test]
fn an_exported_bsdf_samples_its_own_density() {
    let m = parse_bsdf("Aggregate(Lambertian(albedo = 0.3), GGX(roughness = 0.25))").unwrap();
    let table = rgl_of(m.as_ref(), &RglResolution::default());
    let opts = AllOptions::default()
        .with_seed_and_significance(7, 0.01)
        .with_samples(Some(20_000))
        .with_trials(Some(3));
    for check in ["sample", "pdfInt", "pdf"] {
        let r = run_check(check, &table, &opts).unwrap();
        assert!(r.passed(), "{check}: {}", r.text());
    }
    // The albedo the file gives against the source's, for a view of 30°.
    let wo = spherical::from_angles(0.0, 30f64.to_radians());
    let (a, b) = (table.reflectance(wo, ALL, R), m.reflectance(wo, ALL, R));
    eprintln!("albedo {a:?} vs {b:?}");
}

#[test]
fn an_exported_binary_reads_back_through_merl() {
    let m = parse_bsdf("GGX(roughness = 0.3, albedo = [0.9, 0.6, 0.3])").unwrap();
    let merl = Merl::from_data(
        "x.binary",
        decode(&binary_bytes(m.as_ref()).unwrap(), "x").unwrap(),
    );
    // At the cells' corners the file holds the model's values (MERL's scaling undone).
    let mut worst: f64 = 0.0;
    for k in (0..ENTRIES).step_by(997) {
        let (wi, wo) = directions(k);
        if wi.z <= 0.01 || wo.z <= 0.01 || (k / 180) % 90 == 0 {
            continue;
        }
        let (a, b) = (merl.eval(wi, wo, ALL, R), m.eval(wi, wo, ALL, R));
        for c in 0..3 {
            worst = worst.max((a[c] - b[c]).abs() / b[c].abs().max(1e-12));
        }
    }
    assert!(worst < 1e-12, "{worst}");
    // Between the corners: the nearest-bin error of MERL's parameterisation.
    let e = relative_error(&merl, m.as_ref());
    eprintln!("MERL round trip: relative error {e:.4}");
    assert!(e < 0.15, "{e}");
}

#[test]
fn transmitting_models_are_refused_by_the_tabulated_formats() {
    let m = parse_bsdf("WalterDielectric()").unwrap();
    let config = ExportConfig {
        bsdf: String::new(),
        output: "x.bsdf".into(),
        format: ExportFormat::Bsdf,
        resolution: RglResolution::default(),
        phi_i_given: false,
    };
    let e = bsdf_bytes(m.as_ref(), &config, true)
        .unwrap_err()
        .to_string();
    assert!(e.contains("transmits light"), "{e}");
    let e = binary_bytes(m.as_ref()).unwrap_err().to_string();
    assert!(e.contains("MERL"), "{e}");
}

#[test]
fn the_command_line_writes_every_format() {
    let dir = tempdir();
    let d = dir.path();
    let small = [
        "--theta-i",
        "4",
        "--ndf-resolution",
        "16",
        "--vndf-resolution",
        "16",
        "--luminance-resolution",
        "8",
    ];
    let run = |args: &[&str]| run_in(d, &[&["export", "-q"], args, &small].concat());
    ok(run(&["GGX(roughness = 0.2)", "-o", "g.bsdf"]));
    let m = parse_bsdf(&format!("Rgl(\"{}\")", d.join("g.bsdf").display())).unwrap();
    assert_eq!(m.name(), "Rgl");
    ok(run(&["Lambertian()", "-o", "l.binary"]));
    assert_eq!(
        std::fs::metadata(d.join("l.binary")).unwrap().len(),
        12 + 3 * 8 * ENTRIES as u64
    );
    // Native equivalents: one file; the rest: the snippet and its table.
    ok(run(&["GGX(roughness = 0.2)", "-o", "g.xml"]));
    let xml = std::fs::read_to_string(d.join("g.xml")).unwrap();
    assert!(
        xml.contains("roughconductor") && xml.contains("exact"),
        "{xml}"
    );
    assert!(!d.join("g.bsdf.tmp").exists());
    ok(run(&[
        "CookTorrance()",
        "--format",
        "pbrt",
        "-o",
        "ct.pbrt",
    ]));
    let pbrt = std::fs::read_to_string(d.join("ct.pbrt")).unwrap();
    assert!(
        pbrt.contains("Material \"measured\" \"string filename\" \"ct.bsdf\""),
        "{pbrt}"
    );
    assert!(d.join("ct.bsdf").exists());
    ok(run(&["DisneyPrincipled()", "-o", "d.xml"]));
    let xml = std::fs::read_to_string(d.join("d.xml")).unwrap();
    assert!(
        xml.contains("APPROXIMATE") && xml.contains("principled"),
        "{xml}"
    );
}

#[test]
fn the_command_line_refuses_bad_exports_without_leaving_files() {
    let dir = tempdir();
    let d = dir.path();
    let refuse = |args: &[&str], what: &str| {
        let o = run_in(d, &[&["export", "-q"], args].concat());
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(what), "{args:?}: {}", stderr(&o));
    };
    refuse(&["WalterDielectric()", "-o", "w.bsdf"], "transmits light");
    refuse(&["GGX()", "-o", "g.txt"], "extension");
    refuse(&["GGX()", "-o", "missing/g.bsdf"], "does not exist");
    refuse(&["GGX()", "-o", "g.bsdf", "--theta-i", "1"], "--theta-i");
    refuse(&["GGX()", "-o", "g.bsdf", "--phi-i", "2"], "isotropic");
    let left: Vec<_> = std::fs::read_dir(d).unwrap().collect();
    assert!(left.is_empty(), "{left:?}");
}
