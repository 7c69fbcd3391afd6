//! `bbm check`: the clap arguments (BBM's flat keyword set: `theta` is the reflectance
//! check's out directions and the sample check's θ bins), their translation into each
//! check's own options ([`crate::tools::check::options`]), and the run with its output and
//! exit code (0 pass, 1 fail, 3 inconclusive; usage and input errors are returned as errors,
//! exit code 2). Everything that can be checked (options, bounds, output paths, data files)
//! is checked before any work.

use crate::bsdf::Bsdf;
use crate::error::{Error, Result};
use crate::tools::check::catalogue::{self, CatalogueOptions, CatalogueReport};
use crate::tools::check::{
    canonical_check, run_check, suite_json, suite_text, unknown_test, AdjointOptions, AllOptions,
    PdfIntOptions, PdfOptions, ReciprocityOptions, ReflectanceOptions, SampleOptions, CHECKS,
};
use crate::tools::check::{options::DEFAULT_SIGNIFICANCE, Outcome};
use std::path::PathBuf;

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

/// The keywords given on the command line, in BBM's order.
fn given_options(a: &CheckArgs) -> Vec<&'static str> {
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
    flags.into_iter().filter(|f| f.1).map(|f| f.0).collect()
}

/// Every check's options from the flat keywords: each check takes those it knows (`theta`
/// goes to the reflectance check's out directions and to the sample check's θ bins).
pub fn check_options(a: &CheckArgs, seed: u64) -> AllOptions {
    let significance = a.significance.unwrap_or(DEFAULT_SIGNIFICANCE);
    let sample_sphere = a.sample_sphere.unwrap_or(false);
    AllOptions {
        reflectance: ReflectanceOptions {
            samples: a.samples,
            directions: a.theta,
            importance_sampling: a.importance_sampling.unwrap_or(false),
            significance,
            seed,
        },
        reciprocity: ReciprocityOptions {
            samples: a.samples,
            reciprocal: None,
            seed,
        },
        adjoint: AdjointOptions {
            samples: a.samples,
            reciprocal: None,
            seed,
        },
        pdf: PdfOptions {
            samples: a.samples,
            max_error: a.max_error,
            check_below_horizon: a.check_below_horizon.unwrap_or(false),
            sample_sphere,
            seed,
        },
        pdf_int: PdfIntOptions {
            samples: a.samples,
            trials: a.trials,
            sample_sphere,
            significance,
            seed,
        },
        sample: SampleOptions {
            samples: a.samples,
            theta_bins: a.theta,
            phi_bins: a.phi,
            trials: a.trials,
            pdf_samples: a.pdf_samples,
            sample_sphere,
            include_zero_pdf_samples: a.include_zero_pdf_samples.unwrap_or(false),
            significance,
            seed,
            plot: a.plot.clone(),
        },
    }
}

/// The options of a validation report run from the keywords.
fn catalogue_options(a: &CheckArgs, checks: AllOptions, seed: u64) -> CatalogueOptions {
    CatalogueOptions {
        checks,
        seed,
        significance: a.significance.unwrap_or(DEFAULT_SIGNIFICANCE),
        data_file: a.merl.clone(),
    }
}

/// Run `bbm check` and return the process exit code (0 pass, 1 fail, 3 inconclusive); usage
/// and input errors are returned as errors (exit code 2). Everything that can be checked
/// (options, bounds, output paths, data files) is checked before any work.
pub fn run_cli(args: &CheckArgs, ctx: &crate::tools::Context) -> Result<i32> {
    let (check, bsdf_arg) = test_and_bsdf(args)?;
    validate_args(args, check)?;
    let opts = check_options(args, ctx.seed);
    opts.check_values()?;
    if args.all_models {
        if bsdf_arg.is_some() {
            return Err(Error::Usage(
                "--all-models takes no BSDF (it checks every registered model)".into(),
            ));
        }
        return run_catalogue_cli(args, catalogue_options(args, opts, ctx.seed), ctx);
    }
    let Some(bsdf_arg) = bsdf_arg else {
        return Err(Error::Usage(
            "no BSDF specified (give it as BSDF, --bsdfmodel or bsdfmodel=...)".into(),
        ));
    };
    if check == "all" {
        opts.for_all().check_bounds()?;
    } else {
        opts.validate_check(check)?;
    }
    let imported = ctx.load_bsdf(&bsdf_arg)?;
    let bsdf = imported.bsdf.as_ref();
    if check == "all" {
        return run_all_cli(args, bsdf, catalogue_options(args, opts, ctx.seed));
    }
    let result = run_check(check, bsdf, &opts)?;
    let text = if args.json {
        json_text(&result.json())
    } else {
        format!("Using BSDF: {}\n{}", result.bsdf, result.text())
    };
    emit(&text)?;
    Ok(result.outcome().exit_code())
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
fn run_all_cli(args: &CheckArgs, bsdf: &dyn Bsdf, opts: CatalogueOptions) -> Result<i32> {
    let name = crate::bsdf::to_bsdf_string(bsdf);
    let results = catalogue::run_model(bsdf, &opts.checks)?;
    let outcome = Outcome::of(results.iter().map(|r| r.outcome()));
    if let Some(path) = &args.report {
        let cat = CatalogueReport::single(&name, bsdf.name(), &opts, results.clone());
        catalogue::write_report(&cat, path)?;
    }
    let text = if args.json {
        json_text(&suite_json(&name, &results))
    } else {
        format!("Using BSDF: {name}\n{}", suite_text(&results))
    };
    emit(&text)?;
    Ok(outcome.exit_code())
}

/// `check all --all-models`: every test on every registered model.
fn run_catalogue_cli(
    args: &CheckArgs,
    opts: CatalogueOptions,
    ctx: &crate::tools::Context,
) -> Result<i32> {
    opts.validate()?;
    let quiet = ctx.quiet || args.json;
    let report = catalogue::run_catalogue(&opts, quiet)?;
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
    fn theta_goes_to_each_check_in_its_own_meaning() {
        let a = CheckArgs {
            theta: Some(3),
            samples: Some(7),
            ..CheckArgs::default()
        };
        let o = check_options(&a, 5);
        assert_eq!(o.reflectance.directions, Some(3));
        assert_eq!(o.sample.theta_bins, Some(3));
        assert_eq!((o.pdf.samples, o.pdf.seed), (Some(7), 5));
        assert_eq!(o.sample.significance, DEFAULT_SIGNIFICANCE);
    }
}
