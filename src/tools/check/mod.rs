//! `bbm check <test>`: BBM's checkBsdf tests (reflectance, reciprocity, adjoint, pdf, pdfInt,
//! sample), each with a verdict, plus `all` (every test on one model) and `all --all-models`
//! (every test on every registered model, with a Markdown / JSON report).
//!
//! Every test prints the figures BBM prints, then one line per criterion:
//! `PASS|FAIL|INFO|INCONCLUSIVE <criterion>: <rule>; measured <value>`. `--json` prints the
//! same as JSON. Exit code 0 when every criterion passes, 1 when one fails, 3 when none fails
//! but one had too few samples to judge (INCONCLUSIVE); usage and input errors are returned as
//! errors (exit code 2). Each check lives in the file of its name; what they share is in
//! `common.rs`. How each check works: `docs/checks.md`.

pub mod adjoint;
pub mod catalogue;
pub mod common;
pub mod defects;
pub mod limits;
pub mod pdf;
pub mod pdf_int;
pub mod plot;
pub mod reciprocity;
pub mod reflectance;
pub mod sample;
mod symmetry;
pub mod verdict;

pub use common::{declared_reciprocal, declared_samples_eval, declared_transmission};
pub use symmetry::RECIPROCITY_TOLERANCE;
pub use verdict::{summary_table, CheckResult, Criterion, Outcome, Status, EXIT_INCONCLUSIVE};

use crate::bsdf::Bsdf;
use crate::error::{Error, Result};
use std::path::PathBuf;

/// The tests, in BBM's order.
pub const CHECKS: [&str; 6] = [
    "reflectance",
    "reciprocity",
    "adjoint",
    "pdf",
    "pdfInt",
    "sample",
];

/// Options of `bbm check` (BBM's keywords are accepted as aliases: `samples=10`,
/// `importanceSampling`, `test=pdf` become `--samples 10`, `--importance-sampling`,
/// `--test pdf`).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct CheckArgs {
    /// The test: reflectance, reciprocity, adjoint, pdf, pdfInt, sample, or all.
    #[arg(value_name = "TEST")]
    pub test_name: Option<String>,
    /// The BSDF: a string, @FILE or FILE.fit:MATERIAL.
    #[arg(value_name = "BSDF")]
    pub bsdf_arg: Option<String>,
    /// The test (BBM's `test=NAME`), instead of the positional TEST.
    #[arg(long = "test", value_name = "TEST")]
    pub test: Option<String>,
    /// The BSDF (BBM's `bsdfmodel=...`), instead of the positional BSDF.
    #[arg(long = "bsdfmodel", visible_alias = "bsdf", value_name = "BSDF")]
    pub bsdfmodel: Option<String>,
    /// Number of samples (per direction or trial). Defaults: reflectance, reciprocity, adjoint,
    /// pdf, pdfInt, sample: 100000.
    #[arg(long, value_name = "N")]
    pub samples: Option<usize>,
    /// reflectance: number of out directions (default 1); sample: θ bins (default 10).
    #[arg(long, value_name = "N")]
    pub theta: Option<usize>,
    /// sample: φ bins (default 20).
    #[arg(long, value_name = "N")]
    pub phi: Option<usize>,
    /// pdfInt and sample: number of random out directions (default 10).
    #[arg(long, value_name = "N")]
    pub trials: Option<usize>,
    /// sample: pdf evaluations per bin for the deterministic bin integration (default 4096;
    /// sets the initial cubature grid, which then refines adaptively).
    #[arg(long = "pdf-samples", alias = "pdfSamples", value_name = "N")]
    pub pdf_samples: Option<usize>,
    /// pdf: stop after this many failures (default 10).
    #[arg(long = "max-error", alias = "maxError", value_name = "N")]
    pub max_error: Option<usize>,
    /// reflectance: print the BSDF-sampled estimate as BBM's `Estimate` (both are computed).
    #[arg(long = "importance-sampling", alias = "importanceSampling", num_args = 0..=1,
          default_missing_value = "true", value_parser = clap::builder::BoolishValueParser::new(),
          value_name = "BOOL")]
    pub importance_sampling: Option<bool>,
    /// pdf: check for sampled directions below the horizon (with non-zero pdf: a failure).
    #[arg(long = "check-below-horizon", alias = "checkBelowHorizon", num_args = 0..=1,
          default_missing_value = "true", value_parser = clap::builder::BoolishValueParser::new(),
          value_name = "BOOL")]
    pub check_below_horizon: Option<bool>,
    /// pdf, pdfInt, sample: draw out directions over the sphere instead of the hemisphere.
    #[arg(long = "sample-sphere", alias = "sampleSphere", num_args = 0..=1,
          default_missing_value = "true", value_parser = clap::builder::BoolishValueParser::new(),
          value_name = "BOOL")]
    pub sample_sphere: Option<bool>,
    /// sample: also histogram samples whose pdf is zero.
    #[arg(long = "include-zero-pdf-samples", alias = "includeZeroPdfSamples", num_args = 0..=1,
          default_missing_value = "true", value_parser = clap::builder::BoolishValueParser::new(),
          value_name = "BOOL")]
    pub include_zero_pdf_samples: Option<bool>,
    /// Significance level of each statistical test (Šidák-corrected over its trials and
    /// directions; with --all-models over the whole catalogue).
    #[arg(long, value_name = "ALPHA")]
    pub significance: Option<f64>,
    /// sample: write observed, expected and signed difference histograms of the worst trial
    /// (.png, .pfm or .exr).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Print the results as JSON.
    #[arg(long)]
    pub json: bool,
    /// all: write a report (.md Markdown, .json JSON).
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// all: run every test on every registered model (defaults and derived parameter sets).
    #[arg(long = "all-models", alias = "allModels")]
    pub all_models: bool,
    /// all --all-models: data file for models that need one (Merl); without it they are skipped.
    #[arg(long = "merl", alias = "merlFile", value_name = "FILE")]
    pub merl: Option<String>,
}

/// Resolved options of one run (the library interface; tests build it directly).
#[derive(Clone, Debug)]
pub struct Options {
    pub samples: Option<usize>,
    pub theta: Option<usize>,
    pub phi: Option<usize>,
    pub trials: Option<usize>,
    pub pdf_samples: Option<usize>,
    pub max_error: Option<usize>,
    pub importance_sampling: bool,
    pub check_below_horizon: bool,
    pub sample_sphere: bool,
    pub include_zero_pdf_samples: bool,
    /// Significance of each statistical criterion (before the corrections within a check).
    pub significance: f64,
    pub seed: u64,
    pub plot: Option<PathBuf>,
    /// Override the registration's `reciprocal` flag (None: look it up).
    pub reciprocal: Option<bool>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            samples: None,
            theta: None,
            phi: None,
            trials: None,
            pdf_samples: None,
            max_error: None,
            importance_sampling: false,
            check_below_horizon: false,
            sample_sphere: false,
            include_zero_pdf_samples: false,
            significance: 0.01,
            seed: 0,
            plot: None,
            reciprocal: None,
        }
    }
}

/// Canonical test name (BBM's spelling) for a user's spelling.
pub fn canonical_check(name: &str) -> Option<&'static str> {
    let n = name.to_ascii_lowercase().replace(['-', '_'], "");
    CHECKS
        .iter()
        .copied()
        .chain(std::iter::once("all"))
        .find(|c| c.to_ascii_lowercase() == n)
}

/// Run one check by name. Its options are checked first (bounds, memory; see `limits.rs`).
pub fn run_check(name: &str, bsdf: &dyn Bsdf, opts: &Options) -> Result<CheckResult> {
    let check = canonical_check(name).ok_or_else(|| unknown_test(name))?;
    if check == "all" {
        return Err(Error::Usage("`all` is not a single test".into()));
    }
    limits::validate(check, opts)?;
    Ok(match check {
        "reflectance" => reflectance::reflectance(bsdf, opts),
        "reciprocity" => reciprocity::reciprocity(bsdf, opts),
        "adjoint" => adjoint::adjoint(bsdf, opts),
        "pdf" => pdf::pdf(bsdf, opts),
        "pdfInt" => pdf_int::pdf_int(bsdf, opts),
        _ => sample::sample(bsdf, opts)?,
    })
}

/// Every check on one model, in BBM's order.
pub fn run_all(bsdf: &dyn Bsdf, opts: &Options) -> Result<Vec<CheckResult>> {
    CHECKS.iter().map(|c| run_check(c, bsdf, opts)).collect()
}

fn unknown_test(name: &str) -> Error {
    let names: Vec<&str> = CHECKS.iter().copied().chain(["all"]).collect();
    let s = crate::registry::suggest(name, names.iter().copied());
    let hint = s
        .first()
        .map(|s| format!(" (did you mean `{s}`?)"))
        .unwrap_or_default();
    Error::Usage(format!(
        "unrecognised test `{name}`{hint}; the tests are {}",
        names.join(", ")
    ))
}

/// Options each test accepts (BBM rejects the others as invalid keywords).
fn allowed(check: &str) -> &'static [&'static str] {
    match check {
        "reflectance" => &["samples", "theta", "importanceSampling"],
        "reciprocity" | "adjoint" => &["samples"],
        "pdf" => &["samples", "maxError", "checkBelowHorizon", "sampleSphere"],
        "pdfInt" => &["samples", "trials", "sampleSphere"],
        "sample" => &[
            "pdfSamples",
            "samples",
            "theta",
            "phi",
            "trials",
            "sampleSphere",
            "includeZeroPdfSamples",
            "plot",
        ],
        _ => &[
            "samples",
            "theta",
            "phi",
            "trials",
            "pdfSamples",
            "maxError",
            "importanceSampling",
            "checkBelowHorizon",
            "sampleSphere",
            "includeZeroPdfSamples",
            "plot",
        ],
    }
}

fn given_options(a: &CheckArgs) -> Vec<&'static str> {
    let mut v = vec![];
    let flags: [(&'static str, bool); 11] = [
        ("samples", a.samples.is_some()),
        ("theta", a.theta.is_some()),
        ("phi", a.phi.is_some()),
        ("trials", a.trials.is_some()),
        ("pdfSamples", a.pdf_samples.is_some()),
        ("maxError", a.max_error.is_some()),
        ("importanceSampling", a.importance_sampling.is_some()),
        ("checkBelowHorizon", a.check_below_horizon.is_some()),
        ("sampleSphere", a.sample_sphere.is_some()),
        (
            "includeZeroPdfSamples",
            a.include_zero_pdf_samples.is_some(),
        ),
        ("plot", a.plot.is_some()),
    ];
    for (n, g) in flags {
        if g {
            v.push(n);
        }
    }
    v
}

impl Options {
    /// Options from the command line.
    pub fn from_args(a: &CheckArgs, seed: u64) -> Result<Options> {
        let significance = a.significance.unwrap_or(0.01);
        if !(significance > 0.0 && significance < 1.0) {
            return Err(Error::Usage(format!(
                "significance must lie in (0, 1), got {significance}"
            )));
        }
        for (n, v) in [
            ("samples", a.samples),
            ("theta", a.theta),
            ("phi", a.phi),
            ("trials", a.trials),
            ("pdfSamples", a.pdf_samples),
        ] {
            if v == Some(0) {
                return Err(Error::Usage(format!("{n} must be at least 1")));
            }
        }
        if let Some(p) = &a.plot {
            plot::format_of(p)?;
        }
        Ok(Options {
            samples: a.samples,
            theta: a.theta,
            phi: a.phi,
            trials: a.trials,
            pdf_samples: a.pdf_samples,
            max_error: a.max_error,
            importance_sampling: a.importance_sampling.unwrap_or(false),
            check_below_horizon: a.check_below_horizon.unwrap_or(false),
            sample_sphere: a.sample_sphere.unwrap_or(false),
            include_zero_pdf_samples: a.include_zero_pdf_samples.unwrap_or(false),
            significance,
            seed,
            plot: a.plot.clone(),
            reciprocal: None,
        })
    }
}

/// Run `bbm check` and return the process exit code (0 pass, 1 fail, 3 inconclusive); usage
/// and input errors are returned as errors (exit code 2). Everything that can be checked
/// (options, bounds, output paths, data files) is checked before any work.
pub fn run_cli(args: &CheckArgs, ctx: &crate::tools::Context) -> Result<i32> {
    let (check, bsdf_arg) = test_and_bsdf(args)?;
    validate_args(args, check)?;
    let opts = Options::from_args(args, ctx.seed)?;
    if args.all_models {
        if bsdf_arg.is_some() {
            return Err(Error::Usage(
                "--all-models takes no BSDF (it checks every registered model)".into(),
            ));
        }
        return run_catalogue_cli(args, &opts, ctx);
    }
    let Some(bsdf_arg) = bsdf_arg else {
        return Err(Error::Usage(
            "no BSDF specified (give it as BSDF, --bsdfmodel or bsdfmodel=...)".into(),
        ));
    };
    if check == "all" {
        for c in CHECKS {
            limits::validate(c, &catalogue::options_for(c, &opts))?;
        }
    } else {
        limits::validate(check, &opts)?;
    }
    let imported = ctx.load_bsdf(&bsdf_arg)?;
    let bsdf = imported.bsdf.as_ref();
    if check == "all" {
        return run_all_cli(args, bsdf, &opts);
    }
    let report = run_check(check, bsdf, &opts)?;
    let text = if args.json {
        json_text(&report.json())
    } else {
        format!("Using BSDF: {}\n{}", report.bsdf, report.text())
    };
    emit(&text)?;
    Ok(report.outcome().exit_code())
}

/// The test and the BSDF argument: positionals, or --test / --bsdfmodel (BBM's keywords).
fn test_and_bsdf(args: &CheckArgs) -> Result<(&'static str, Option<String>)> {
    let mut positionals: Vec<&str> = [args.test_name.as_deref(), args.bsdf_arg.as_deref()]
        .into_iter()
        .flatten()
        .collect();
    let test = match &args.test {
        Some(t) => t.clone(),
        None if !positionals.is_empty() => positionals.remove(0).to_string(),
        None => {
            return Err(Error::Usage(format!(
                "no test specified; the tests are {}, all",
                CHECKS.join(", ")
            )))
        }
    };
    let bsdf_arg = match (&args.bsdfmodel, positionals.as_slice()) {
        (Some(_), [p, ..]) => {
            return Err(Error::Usage(format!(
                "unexpected argument `{p}` (the BSDF is already given with --bsdfmodel)"
            )))
        }
        (Some(b), []) => Some(b.clone()),
        (None, [b]) => Some(b.to_string()),
        (None, [_, extra, ..]) => {
            return Err(Error::Usage(format!("unexpected argument `{extra}`")))
        }
        (None, []) => None,
    };
    let check = canonical_check(&test).ok_or_else(|| unknown_test(&test))?;
    Ok((check, bsdf_arg))
}

/// Options that the test does not take, and options that apply to `all` only.
fn validate_args(args: &CheckArgs, check: &str) -> Result<()> {
    let invalid: Vec<&str> = given_options(args)
        .into_iter()
        .filter(|o| !allowed(check).contains(o))
        .collect();
    if !invalid.is_empty() {
        return Err(Error::Usage(format!(
            "invalid options for test {check}: {} (it takes: {})",
            invalid.join(", "),
            allowed(check).join(", ")
        )));
    }
    if args.report.is_some() && check != "all" {
        return Err(Error::Usage("--report applies to `all` only".into()));
    }
    if args.all_models && check != "all" {
        return Err(Error::Usage("--all-models applies to `all` only".into()));
    }
    if args.merl.is_some() && !args.all_models {
        return Err(Error::Usage(
            "--merl applies to `all --all-models` only (give a Merl model its file in the BSDF string)"
                .into(),
        ));
    }
    if let Some(path) = &args.report {
        catalogue::check_report_path(path)?;
    }
    if let Some(file) = &args.merl {
        catalogue::check_data_file(file)?;
    }
    Ok(())
}

/// Write a result to standard output (a failed write is an error; see `console.rs`).
fn emit(text: &str) -> Result<()> {
    let mut out = crate::console::Stdout::new();
    out.print(text)?;
    out.finish()
}

fn json_text(v: &serde_json::Value) -> String {
    serde_json::to_string_pretty(v).expect("json") + "\n"
}

/// `check all BSDF`: every test, then a table (or one JSON object).
fn run_all_cli(args: &CheckArgs, bsdf: &dyn Bsdf, opts: &Options) -> Result<i32> {
    let name = crate::bsdf::to_bsdf_string(bsdf);
    let reports = catalogue::run_model(bsdf, opts)?;
    let outcome = Outcome::of(reports.iter().map(|r| r.outcome()));
    if let Some(path) = &args.report {
        let cat = catalogue::CatalogueReport::single(&name, bsdf.name(), opts, reports.clone());
        catalogue::write_report(&cat, path)?;
    }
    let text = if args.json {
        json_text(&serde_json::json!({
            "bsdf": name,
            "passed": outcome == Outcome::Pass,
            "outcome": outcome,
            "checks": reports.iter().map(|r| r.json()).collect::<Vec<_>>(),
        }))
    } else {
        let mut s = format!("Using BSDF: {name}\n");
        for r in &reports {
            s.push_str(&format!("== {} ==\n{}", r.check, r.text()));
        }
        s + "\n" + &summary_table(&reports)
    };
    emit(&text)?;
    Ok(outcome.exit_code())
}

/// `check all --all-models`: every test on every registered model.
fn run_catalogue_cli(args: &CheckArgs, opts: &Options, ctx: &crate::tools::Context) -> Result<i32> {
    catalogue::validate_catalogue(opts)?;
    let quiet = ctx.quiet || args.json;
    let report = catalogue::run_catalogue(opts, args.merl.as_deref(), quiet)?;
    if let Some(path) = &args.report {
        catalogue::write_report(&report, path)?;
    }
    let text = if args.json {
        json_text(&report.json())
    } else {
        report.table()
    };
    emit(&text)?;
    Ok(report.outcome().exit_code())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn test_names_are_canonicalised() {
        assert_eq!(canonical_check("pdfint"), Some("pdfInt"));
        assert_eq!(canonical_check("pdf-int"), Some("pdfInt"));
        assert_eq!(canonical_check("sample"), Some("sample"));
        assert_eq!(canonical_check("ALL"), Some("all"));
        assert!(canonical_check("chi2").is_none());
        let e = unknown_test("reciprocty").to_string();
        assert!(e.contains("did you mean `reciprocity`"), "{e}");
    }
}
