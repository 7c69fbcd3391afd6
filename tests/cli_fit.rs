//! `bbm fit` through the real binary: the result goes into a fit file that works as
//! `FILE.fit:MATERIAL`, appended without clobbering, refused when the name exists; BBM's
//! `key=value` style; batches over lists and repeated arguments; the JSON report; and no fit
//! file at all when a fit fails. (The error messages of bad fits are snapshots in
//! cli_snapshots.rs, from tests/data/bad-cli/fit-*.args.)

mod cli_support;

use cli_support::*;
use std::path::Path;

/// Small, quick fits: few pairs, two starts.
const QUICK: &[&str] = &["--strata", "6", "--starts", "2", "--max-iterations", "400"];

fn fit(dir: &Path, args: &[&str]) -> std::process::Output {
    let mut all = vec!["fit"];
    all.extend_from_slice(args);
    all.extend_from_slice(QUICK);
    run_in(dir, &all)
}

fn eval(dir: &Path, bsdf: &str) -> Vec<f64> {
    let mut c = bbm();
    c.current_dir(dir).args(["eval", bsdf]);
    let o = ok(run_with(
        c,
        "0 0 1 0.6 0 0.8\n0.3 0.2 0.9327379053088815 -0.5 0 0.8660254037844386\n",
    ));
    stdout(&o)
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect()
}

const TRUTH: &str = "Aggregate(Lambertian(albedo = [0.2, 0.3, 0.1]), GGX(albedo = [0.6, 0.5, 0.4], roughness = 0.15, eta = 1.5))";
const START: &str = "Aggregate(Lambertian(), GGX(roughness = 0.5))";

#[test]
fn a_fit_is_added_to_a_fit_file_and_works_as_file_material() {
    let dir = tempdir();
    std::fs::write(
        dir.path().join("mine.fit"),
        "# my fits\nother = Lambertian(albedo = [0.1, 0.1, 0.1])\n",
    )
    .unwrap();
    let o = ok(fit(
        dir.path(),
        &[
            START,
            "--to",
            TRUTH,
            "-o",
            "mine.fit",
            "--name",
            "synthetic",
        ],
    ));
    let line = stdout(&o);
    assert!(
        line.starts_with("synthetic = Aggregate(Lambertian("),
        "{line}"
    );
    assert!(stderr(&o).contains("synthetic: l2 loss"), "{}", stderr(&o));
    let text = std::fs::read_to_string(dir.path().join("mine.fit")).unwrap();
    assert!(text.starts_with("# my fits\nother = Lambertian("), "{text}");
    assert!(text.contains("\nsynthetic = Aggregate("), "{text}");
    assert!(text.contains("# bbm fit: l2 loss"), "{text}");
    // The material evaluates like the reference it was fitted to.
    let (a, b) = (
        eval(dir.path(), "mine.fit:synthetic"),
        eval(dir.path(), TRUTH),
    );
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() <= 1e-4 * y.abs().max(1e-3), "{a:?} vs {b:?}");
    }
    // The name is taken: refused (file unchanged), then replaced on request.
    let o = fit(
        dir.path(),
        &[
            START,
            "--to",
            TRUTH,
            "-o",
            "mine.fit",
            "--name",
            "synthetic",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("already has a material `synthetic`"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("mine.fit")).unwrap(),
        text
    );
    let o = ok(fit(
        dir.path(),
        &[
            START,
            "--to",
            "Lambertian(albedo = 0.25)",
            "-o",
            "mine.fit",
            "--name",
            "synthetic",
            "--replace",
        ],
    ));
    assert!(o.status.success());
    let replaced = std::fs::read_to_string(dir.path().join("mine.fit")).unwrap();
    assert_eq!(replaced.lines().count(), 3, "{replaced}");
    assert!(replaced.lines().nth(1).unwrap().starts_with("other = "));
    let v = eval(dir.path(), "mine.fit:synthetic");
    assert!((v[0] - 0.25 / std::f64::consts::PI).abs() < 1e-6, "{v:?}");
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "no temporary file is left: {left:?}");
}

#[test]
fn bbm_style_keywords_work_too() {
    let dir = tempdir();
    let o = ok(run_in(
        dir.path(),
        &[
            "fit",
            "models=GGX(roughness = 0.5)",
            "reference=GGX(roughness = 0.2)",
            "filename=k.fit",
            "name=kw",
            "loss=log",
            "optimizer=compass",
            "starts=1",
            "strata=5",
            "maxIterations=200",
        ],
    ));
    assert!(stdout(&o).starts_with("kw = GGX("), "{}", stdout(&o));
    assert!(Path::new(&dir.path().join("k.fit")).exists());
}

#[test]
fn the_json_report_has_every_starts_history() {
    let dir = tempdir();
    let args = [
        "GGX(roughness = 0.5)",
        "--to",
        "GGX(roughness = 0.2, albedo = 0.3)",
        "--name",
        "j",
        "--json",
        "--loss",
        "e2",
    ];
    let o = ok(fit(dir.path(), &args));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let f = &v["fits"][0];
    assert_eq!(f["name"], "j");
    assert_eq!(f["loss"]["kind"], "e2");
    assert!(f["loss"]["value"].as_f64().unwrap() < f["loss"]["initial"].as_f64().unwrap());
    assert_eq!(f["starts"].as_array().unwrap().len(), 2);
    for s in f["starts"].as_array().unwrap() {
        let h: Vec<f64> = s["history"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!(!h.is_empty() && h.windows(2).all(|w| w[1] <= w[0]), "{h:?}");
    }
    assert!(f["parameters"]["GGX.roughness"].as_f64().unwrap() > 0.19);
    assert!(f["closed_form_note"]
        .as_str()
        .unwrap()
        .contains("not quadratic"));
    assert!(v["failed"].as_array().unwrap().is_empty());
    // Same seed, same result.
    let again = ok(fit(dir.path(), &[&args[..], &["--threads", "1"]].concat()));
    let w: serde_json::Value = serde_json::from_str(&stdout(&again)).unwrap();
    assert_eq!(w["fits"][0]["bsdf"], f["bsdf"]);
}

#[test]
fn many_references_and_models_in_one_run() {
    let dir = tempdir();
    for (name, model) in [
        ("red", "Lambertian(albedo = [0.5, 0.1, 0.1])"),
        ("blue", "Lambertian(albedo = [0.1, 0.1, 0.5])"),
    ] {
        bbm::models::merl::write(
            &dir.path().join(format!("{name}.binary")),
            bbm::parse_bsdf(model).unwrap().as_ref(),
        )
        .unwrap();
    }
    let o = ok(fit(
        dir.path(),
        &[
            "Lambertian()",
            "Aggregate(Lambertian(), GGX())",
            "--to",
            "Merl(\"red.binary\")",
            "--to",
            "Merl(\"blue.binary\")",
            "-o",
            "{model}.fit",
            "--merl-stride",
            "3,6,12",
            "--loss",
            "ngan",
        ],
    ));
    assert_eq!(stdout(&o).lines().count(), 4, "{}", stdout(&o));
    for file in ["Lambertian.fit", "Lambertian+GGX.fit"] {
        let f = bbm::fits::open(dir.path().join(file).to_str().unwrap()).unwrap();
        let names: Vec<_> = f.entries().iter().map(|e| e.material.clone()).collect();
        assert_eq!(names.len(), 2, "{file}: {names:?}");
        assert!(names.contains(&"red".to_string()) && names.contains(&"blue".to_string()));
    }
    let v = eval(
        dir.path(),
        &format!("{}:red", dir.path().join("Lambertian.fit").display()),
    );
    assert!(
        (v[0] - 0.5 / std::f64::consts::PI).abs() < 1e-6
            && (v[1] - 0.1 / std::f64::consts::PI).abs() < 1e-6,
        "{v:?}"
    );
    // A list file: one job a line, tab-separated, with its own output and name.
    std::fs::write(
        dir.path().join("jobs.tsv"),
        "# model\treference\toutput\tname\nLambertian()\tMerl(\"red.binary\")\tlist.fit\tr1\nLambertian()\tMerl(\"blue.binary\")\tlist.fit\n",
    )
    .unwrap();
    ok(fit(
        dir.path(),
        &["--list", "jobs.tsv", "--merl-stride", "3,6,12"],
    ));
    let f = bbm::fits::open(dir.path().join("list.fit").to_str().unwrap()).unwrap();
    let names: Vec<_> = f.entries().iter().map(|e| e.material.as_str()).collect();
    assert_eq!(names.len(), 2);
    assert!(
        names.contains(&"r1") && names.contains(&"blue"),
        "{names:?}"
    );
}

#[test]
fn a_failing_job_in_a_batch_leaves_the_others_written() {
    let dir = tempdir();
    bbm::models::merl::write(
        &dir.path().join("ok.binary"),
        bbm::parse_bsdf("Lambertian(albedo = 0.4)")
            .unwrap()
            .as_ref(),
    )
    .unwrap();
    let o = fit(
        dir.path(),
        &[
            "Lambertian()",
            "--to",
            "Merl(\"ok.binary\")",
            "--to",
            "Merl(\"gone.binary\")",
            "-o",
            "b.fit",
            "--merl-stride",
            "3,6,12",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("gone.binary"), "{}", stderr(&o));
    let f = bbm::fits::open(dir.path().join("b.fit").to_str().unwrap()).unwrap();
    assert_eq!(f.entries().len(), 1);
    assert_eq!(f.entries()[0].material, "ok");
}
