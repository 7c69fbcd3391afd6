//! `bbm check <test>`: BBM's checkBsdf tests (reflectance, reciprocity, adjoint, pdf, pdfInt,
//! sample), each with a verdict, plus `all` (every test on one model) and `all --all-models`
//! (every test on every registered model, with a Markdown / JSON report).
//!
//! Every test prints the figures BBM prints, then one line per criterion:
//! `PASS|FAIL|INFO <criterion>: <rule>; measured <value>`. `--json` prints the same as JSON.
//! Exit code 0 when every criterion passes, 1 when one fails; usage and input errors are
//! returned as errors (exit code 2). How each check works: `docs/checks.md`.

pub mod catalogue;
pub mod checks;
pub mod chi2;
pub mod defects;
pub mod plot;
pub mod quadrature;
pub mod stats;

use crate::bsdf::Bsdf;
use crate::error::{Error, Result};
use crate::math::DVec3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde::Serialize;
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

/// Outcome of one criterion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Pass,
    Fail,
    /// Reported, not judged.
    Info,
}

impl Status {
    pub fn label(self) -> &'static str {
        match self {
            Status::Pass => "PASS",
            Status::Fail => "FAIL",
            Status::Info => "INFO",
        }
    }
}

/// One judged (or reported) criterion of a check.
#[derive(Clone, Debug, Serialize)]
pub struct Criterion {
    /// Short name, e.g. `energy`.
    pub name: String,
    pub status: Status,
    /// The rule, e.g. `albedo <= 1 + 3.1 standard errors`.
    pub rule: String,
    /// The measured value in words.
    pub measured: String,
    /// The key measured number, when there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
}

impl Criterion {
    pub fn new(
        name: &str,
        pass: bool,
        rule: impl Into<String>,
        measured: impl Into<String>,
        value: Option<f64>,
    ) -> Self {
        Criterion {
            name: name.into(),
            status: if pass { Status::Pass } else { Status::Fail },
            rule: rule.into(),
            measured: measured.into(),
            value,
        }
    }
    pub fn info(name: &str, rule: impl Into<String>, measured: impl Into<String>) -> Self {
        Criterion {
            name: name.into(),
            status: Status::Info,
            rule: rule.into(),
            measured: measured.into(),
            value: None,
        }
    }
    pub fn line(&self) -> String {
        format!(
            "{} {}: {}; measured {}",
            self.status.label(),
            self.name,
            self.rule,
            self.measured
        )
    }
}

/// The result of one check on one model.
#[derive(Clone, Debug, Serialize)]
pub struct CheckReport {
    pub check: &'static str,
    pub bsdf: String,
    /// The figures, in BBM's wording.
    pub lines: Vec<String>,
    pub criteria: Vec<Criterion>,
    /// A short figure for tables.
    pub summary: String,
    /// Machine-readable figures.
    pub figures: serde_json::Value,
}

impl CheckReport {
    pub fn passed(&self) -> bool {
        self.criteria.iter().all(|c| c.status != Status::Fail)
    }
    /// The criteria that failed.
    pub fn failures(&self) -> impl Iterator<Item = &Criterion> {
        self.criteria.iter().filter(|c| c.status == Status::Fail)
    }
    /// The full text: figures then verdict lines.
    pub fn text(&self) -> String {
        let mut s = String::new();
        for l in &self.lines {
            s.push_str(l);
            s.push('\n');
        }
        for c in &self.criteria {
            s.push_str(&c.line());
            s.push('\n');
        }
        s.push_str(&format!(
            "{} {}\n",
            if self.passed() { "PASS" } else { "FAIL" },
            self.check
        ));
        s
    }
    pub fn json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).expect("serialisable");
        v["passed"] = self.passed().into();
        v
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

/// Run one check by name.
pub fn run_check(name: &str, bsdf: &dyn Bsdf, opts: &Options) -> Result<CheckReport> {
    let check = canonical_check(name).ok_or_else(|| unknown_test(name))?;
    Ok(match check {
        "reflectance" => checks::reflectance(bsdf, opts),
        "reciprocity" => checks::reciprocity(bsdf, opts),
        "adjoint" => checks::adjoint(bsdf, opts),
        "pdf" => checks::pdf(bsdf, opts),
        "pdfInt" => checks::pdf_int(bsdf, opts),
        "sample" => chi2::sample(bsdf, opts)?,
        _ => return Err(Error::Usage("`all` is not a single test".into())),
    })
}

/// Every check on one model, in BBM's order.
pub fn run_all(bsdf: &dyn Bsdf, opts: &Options) -> Result<Vec<CheckReport>> {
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

/// Run `bbm check` and return the process exit code (0 pass, 1 fail); usage and input errors
/// are returned as errors (exit code 2).
pub fn run_cli(args: &CheckArgs, ctx: &crate::tools::Context) -> Result<i32> {
    // TEST and BSDF: positionals, or --test / --bsdfmodel (BBM's keywords).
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
    let opts = Options::from_args(args, ctx.seed)?;

    if args.all_models {
        if bsdf_arg.is_some() {
            return Err(Error::Usage(
                "--all-models takes no BSDF (it checks every registered model)".into(),
            ));
        }
        let report = catalogue::run_catalogue(&opts, args.merl.as_deref(), ctx.quiet || args.json)?;
        if let Some(path) = &args.report {
            catalogue::write_report(&report, path)?;
        }
        let mut out = crate::console::Stdout::new();
        if args.json {
            out.line(serde_json::to_string_pretty(&report.json()).expect("json"))?;
        } else {
            out.print(&report.table())?;
        }
        out.finish()?;
        return Ok(if report.passed() { 0 } else { 1 });
    }

    let Some(bsdf_arg) = bsdf_arg else {
        return Err(Error::Usage(
            "no BSDF specified (give it as BSDF, --bsdfmodel or bsdfmodel=...)".into(),
        ));
    };
    let imported = ctx.load_bsdf(&bsdf_arg)?;
    let bsdf = imported.bsdf.as_ref();
    let name = crate::bsdf::to_bsdf_string(bsdf);
    if check == "all" {
        let reports = catalogue::run_model(bsdf, &opts)?;
        let passed = reports.iter().all(|r| r.passed());
        if let Some(path) = &args.report {
            let cat = catalogue::Catalogue::single(&name, bsdf.name(), &opts, reports.clone());
            catalogue::write_report(&cat, path)?;
        }
        let mut out = crate::console::Stdout::new();
        if args.json {
            let v = serde_json::json!({
                "bsdf": name,
                "passed": passed,
                "checks": reports.iter().map(|r| r.json()).collect::<Vec<_>>(),
            });
            out.line(serde_json::to_string_pretty(&v).expect("json"))?;
        } else {
            out.line(format_args!("Using BSDF: {name}"))?;
            for r in &reports {
                out.line(format_args!("== {} ==", r.check))?;
                out.print(&r.text())?;
            }
            out.line("")?;
            out.print(&summary_table(&reports))?;
        }
        out.finish()?;
        return Ok(if passed { 0 } else { 1 });
    }
    let report = run_check(check, bsdf, &opts)?;
    let mut out = crate::console::Stdout::new();
    if args.json {
        out.line(serde_json::to_string_pretty(&report.json()).expect("json"))?;
    } else {
        out.line(format_args!("Using BSDF: {name}"))?;
        out.print(&report.text())?;
    }
    out.finish()?;
    Ok(if report.passed() { 0 } else { 1 })
}

/// A plain-text table: one row per check with its verdict and key figure.
pub fn summary_table(reports: &[CheckReport]) -> String {
    let mut s = format!("{:<12} {:<6} {}\n", "test", "result", "figure");
    for r in reports {
        s.push_str(&format!(
            "{:<12} {:<6} {}\n",
            r.check,
            if r.passed() { "PASS" } else { "FAIL" },
            r.summary
        ));
    }
    s
}

// ---------------------------------------------------------------------------------------------
// Shared helpers: random streams, chunked parallel loops, number formatting.

/// Samples per work unit of the parallel loops (fixed: results do not depend on threads).
pub(crate) const CHUNK: usize = 4096;

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The random stream of one work unit: (base seed, what it is for, which one).
pub(crate) fn stream(seed: u64, tag: u64, index: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(splitmix(seed ^ splitmix(tag ^ splitmix(index))))
}

/// Stream tags (one per use).
pub(crate) mod tag {
    pub const REFLECTANCE_COS: u64 = 0x100;
    pub const REFLECTANCE_IMP: u64 = 0x200;
    pub const RECIPROCITY: u64 = 0x300;
    pub const ADJOINT: u64 = 0x400;
    pub const PDF: u64 = 0x500;
    pub const PDF_INT_DIR: u64 = 0x600;
    pub const PDF_INT: u64 = 0x700;
    pub const PDF_INT_LOSS: u64 = 0x800;
    pub const SAMPLE_DIR: u64 = 0x900;
    pub const SAMPLE: u64 = 0xA00;
}

#[inline]
pub(crate) fn u2(rng: &mut Xoshiro256PlusPlus) -> [f64; 2] {
    [rng.gen::<f64>(), rng.gen::<f64>()]
}

/// Run `f` over `n` items in fixed chunks of [`CHUNK`], each with its own stream
/// `stream(seed, tag, chunk)`, in parallel; results in chunk order.
pub(crate) fn chunked<T, F>(n: usize, seed: u64, tag: u64, f: F) -> Vec<T>
where
    T: Send,
    F: Fn(std::ops::Range<usize>, &mut Xoshiro256PlusPlus) -> T + Sync,
{
    (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut rng = stream(seed, tag, c as u64);
            f(c * CHUNK..((c + 1) * CHUNK).min(n), &mut rng)
        })
        .collect()
}

/// A number as C++ streams print it (6 significant digits, %g).
pub fn g6(x: f64) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if x == 0.0 {
        return "0".into();
    }
    let s = format!("{:.5e}", x);
    let (mant, exp) = s.split_once('e').expect("exponent");
    let exp: i32 = exp.parse().expect("exponent");
    let trim = |m: &str| -> String {
        if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            m.to_string()
        }
    };
    if !(-5..6).contains(&exp) {
        format!(
            "{}e{}{:02}",
            trim(mant),
            if exp < 0 { '-' } else { '+' },
            exp.abs()
        )
    } else {
        let decimals = (5 - exp).max(0) as usize;
        trim(&format!("{:.*}", decimals, x))
    }
}

/// `[a, b, c]` with [`g6`] numbers.
pub fn gv(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| g6(x)).collect();
    format!("[{}]", parts.join(", "))
}

pub(crate) fn gd(v: DVec3) -> String {
    gv(&[v.x, v.y, v.z])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_like_cpp_streams() {
        assert_eq!(g6(0.500794), "0.500794");
        assert_eq!(g6(0.5), "0.5");
        assert_eq!(g6(1.0), "1");
        assert_eq!(g6(123456789.0), "1.23457e+08");
        assert_eq!(g6(1.5e-7), "1.5e-07");
        assert_eq!(g6(-0.000123456), "-0.000123456");
        assert_eq!(gv(&[0.0, 0.0, 1.0]), "[0, 0, 1]");
    }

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

    #[test]
    fn streams_differ_per_unit_and_repeat() {
        let a: [f64; 2] = u2(&mut stream(1, 2, 3));
        let b: [f64; 2] = u2(&mut stream(1, 2, 3));
        let c: [f64; 2] = u2(&mut stream(1, 2, 4));
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
