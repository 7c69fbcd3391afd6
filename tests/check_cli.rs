//! `bbm check` arguments: both styles (flags and BBM's keywords as translated to flags), the
//! exit codes, option validation per test, and the reports of `all`.

use bbm::cli::check::{run_cli, CheckArgs};
use bbm::importer::StringImporter;
use bbm::tools::Context;
use clap::Parser;

#[derive(Parser, Debug)]
struct Cli {
    #[command(flatten)]
    args: CheckArgs,
}

fn parse(v: &[&str]) -> CheckArgs {
    let mut all = vec!["check"];
    all.extend_from_slice(v);
    Cli::try_parse_from(all)
        .unwrap_or_else(|e| panic!("{v:?}: {e}"))
        .args
}

fn ctx() -> Context {
    Context {
        importer: &StringImporter,
        quiet: true,
        seed: 0,
    }
}

#[test]
fn both_argument_styles_parse() {
    let a = parse(&[
        "pdf",
        "Lambertian()",
        "--samples",
        "1000",
        "--check-below-horizon",
    ]);
    assert_eq!(a.test_name.as_deref(), Some("pdf"));
    assert_eq!(a.bsdf_arg.as_deref(), Some("Lambertian()"));
    assert_eq!(a.samples, Some(1000));
    assert_eq!(a.check_below_horizon, Some(true));
    // BBM keywords, translated generically: key=value -> --key value, bare key -> --key.
    let b = parse(&[
        "--test",
        "sample",
        "--bsdfmodel",
        "GGX()",
        "--pdfSamples",
        "100",
        "--includeZeroPdfSamples",
        "--sampleSphere",
        "0",
        "--maxError",
        "3",
    ]);
    assert_eq!(b.test.as_deref(), Some("sample"));
    assert_eq!(b.bsdfmodel.as_deref(), Some("GGX()"));
    assert_eq!(b.pdf_samples, Some(100));
    assert_eq!(b.include_zero_pdf_samples, Some(true));
    assert_eq!(b.sample_sphere, Some(false));
    assert_eq!(b.max_error, Some(3));
    let c = parse(&[
        "reflectance",
        "--importanceSampling",
        "--theta",
        "2",
        "--bsdf",
        "GGX()",
    ]);
    assert_eq!(c.importance_sampling, Some(true));
    assert_eq!(c.theta, Some(2));
    let d = parse(&["all", "--all-models", "--report", "x.md", "--json"]);
    assert!(d.all_models && d.json);
}

#[test]
fn exit_codes_and_errors() {
    let quick = ["--samples", "2000"];
    let mut v = vec!["reciprocity", "Lambertian()"];
    v.extend(quick);
    assert_eq!(run_cli(&parse(&v), &ctx()).unwrap(), 0);
    // An out-of-bounds albedo is accepted (with a warning) and breaks energy conservation.
    let mut v = vec!["reflectance", "Lambertian(albedo = 3)"];
    v.extend(quick);
    assert_eq!(run_cli(&parse(&v), &ctx()).unwrap(), 1);
    // Usage errors.
    let e = run_cli(&parse(&["reciprocity", "GGX()", "--theta", "3"]), &ctx()).unwrap_err();
    assert!(
        e.to_string()
            .contains("invalid options for test reciprocity: theta"),
        "{e}"
    );
    let e = run_cli(&parse(&[]), &ctx()).unwrap_err();
    assert!(e.to_string().contains("no test specified"), "{e}");
    let e = run_cli(&parse(&["sampel", "GGX()"]), &ctx()).unwrap_err();
    assert!(e.to_string().contains("did you mean `sample`"), "{e}");
    let e = run_cli(&parse(&["pdf"]), &ctx()).unwrap_err();
    assert!(e.to_string().contains("no BSDF"), "{e}");
    let e = run_cli(&parse(&["sample", "GGX()", "--plot", "x.jpg"]), &ctx()).unwrap_err();
    assert!(e.to_string().contains("unknown plot format"), "{e}");
    assert!(run_cli(&parse(&["pdf", "NoSuchModel()"]), &ctx()).is_err());
}

#[test]
fn all_writes_markdown_and_json_reports() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["md", "json"] {
        let path = dir.path().join(format!("report.{ext}"));
        let p = path.to_str().unwrap();
        let code = run_cli(
            &parse(&[
                "all",
                "GGX(roughness = 0.3)",
                "--samples",
                "5000",
                "--trials",
                "2",
                "--report",
                p,
            ]),
            &ctx(),
        )
        .unwrap();
        assert_eq!(code, 0);
        let text = std::fs::read_to_string(&path).unwrap();
        if ext == "md" {
            assert!(text.contains("| model | parameters | reflectance | reciprocity |"));
            assert!(text.contains("| GGX | given | PASS"));
        } else {
            let v: serde_json::Value = serde_json::from_str(&text).unwrap();
            assert_eq!(v["passed"], true);
            assert_eq!(v["results"][0]["checks"].as_array().unwrap().len(), 6);
        }
    }
}

#[path = "cli_support/mod.rs"]
mod cli_support;
use cli_support::{run_in, stderr, stdout, tempdir};

/// Run `bbm ARGS` in a fresh directory: (exit code, stdout, stderr, seconds).
fn bbm_in(dir: &std::path::Path, args: &[&str]) -> (i32, String, String, f64) {
    let t = std::time::Instant::now();
    let o = run_in(dir, args);
    let secs = t.elapsed().as_secs_f64();
    (o.status.code().unwrap_or(-1), stdout(&o), stderr(&o), secs)
}

#[test]
fn absurd_counts_are_refused_before_any_work() {
    let dir = tempdir();
    let max = u64::MAX.to_string();
    let mut cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "check",
                "sample",
                "GGX()",
                "--theta",
                "4294967296",
                "--phi",
                "4294967296",
            ],
            "overflows",
        ),
        (
            vec!["check", "sample", "GGX()", "--pdf-samples", "1000000000"],
            "pdfSamples must be at most",
        ),
        (
            vec![
                "check", "sample", "GGX()", "--theta", "100000", "--phi", "100000",
            ],
            "TB of memory",
        ),
        (
            vec!["check", "pdfInt", "GGX()", "--trials", "1000000"],
            "trials must be at most",
        ),
    ];
    for check in bbm::tools::check::CHECKS {
        cases.push((
            vec!["check", check, "GGX()", "--samples", &max],
            "samples must be at most",
        ));
    }
    for (args, want) in cases {
        let (code, _, err, secs) = bbm_in(dir.path(), &args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(secs < 5.0, "{args:?} took {secs} s");
    }
}

#[test]
fn catalogue_options_are_validated_before_any_work() {
    let dir = tempdir();
    for (args, want) in [
        (
            vec!["check", "all", "--all-models", "--report", "r.txt"],
            "unknown report format",
        ),
        (
            vec!["check", "all", "GGX()", "--merl", "x.binary"],
            "--merl applies to",
        ),
        (
            vec![
                "check",
                "all",
                "--all-models",
                "--merl",
                "/nonexistent/x.binary",
            ],
            "/nonexistent/x.binary",
        ),
        (
            vec![
                "check",
                "all",
                "--all-models",
                "--report",
                "no/such/dir/r.md",
            ],
            "does not exist",
        ),
    ] {
        let (code, _, err, secs) = bbm_in(dir.path(), &args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(secs < 5.0, "{args:?} took {secs} s");
    }
}

#[test]
fn a_report_onto_a_directory_leaves_nothing_behind() {
    let dir = tempdir();
    std::fs::create_dir(dir.path().join("r.md")).unwrap();
    let (code, _, err, _) = bbm_in(
        dir.path(),
        &[
            "check",
            "all",
            "Lambertian()",
            "--samples",
            "2000",
            "--trials",
            "1",
            "--report",
            "r.md",
        ],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("is a directory"), "{err}");
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("r.md")], "{names:?}");
}

#[test]
fn too_few_samples_are_inconclusive_with_exit_code_3() {
    let dir = tempdir();
    for args in [
        vec!["check", "reflectance", "GGX()", "--samples", "1"],
        vec![
            "check",
            "sample",
            "GGX()",
            "--samples",
            "1",
            "--trials",
            "2",
        ],
        vec![
            "check",
            "pdfInt",
            "Lambertian()",
            "--samples",
            "10",
            "--trials",
            "2",
        ],
    ] {
        let (code, out, err, _) = bbm_in(dir.path(), &args);
        assert_eq!(code, 3, "{args:?}\n{out}{err}");
        assert!(out.contains("INCONCLUSIVE"), "{out}");
        assert!(!out.contains("FAIL"), "{out}");
    }
    // A deterministic criterion still decides: an albedo of 3 fails on the cubature alone.
    let (code, out, _, _) = bbm_in(
        dir.path(),
        &[
            "check",
            "reflectance",
            "Lambertian(albedo = 3)",
            "--samples",
            "1",
        ],
    );
    assert_eq!(code, 1, "{out}");
}

/// 10^6 bins and 10^7 samples: memory stays bounded (histograms are merged as units finish).
#[test]
fn a_fine_histogram_with_many_samples_runs() {
    let dir = tempdir();
    let (code, out, err, secs) = bbm_in(
        dir.path(),
        &[
            "check",
            "sample",
            "GGX()",
            "--theta",
            "1000",
            "--phi",
            "1000",
            "--samples",
            "10000000",
            "--trials",
            "1",
        ],
    );
    println!("{out}{err}({secs:.1} s)");
    assert!(code == 0 || code == 1, "{err}");
    assert!(out.contains("(1000 x 1000) bins"), "{out}");
}
