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
pub mod options;
pub mod pdf;
pub mod pdf_int;
pub mod plot;
pub mod reciprocity;
pub mod reflectance;
pub mod sample;
mod symmetry;
pub mod values;
pub mod verdict;

pub use symmetry::RECIPROCITY_TOLERANCE;
pub use verdict::{summary_table, CheckResult, Criterion, Outcome, Status, EXIT_INCONCLUSIVE};

/// The command line of `bbm check` lives in `cli/check.rs`; these names stay here for the
/// code that reached them here before the options were split from the clap arguments.
pub use options::{
    AdjointOptions, AllOptions, CheckOptions, PdfIntOptions, PdfOptions, ReciprocityOptions,
    ReflectanceOptions, SampleOptions,
};

use crate::bsdf::Bsdf;
use crate::error::{Error, Result};

/// The tests, in BBM's order.
pub const CHECKS: [&str; 6] = [
    "reflectance",
    "reciprocity",
    "adjoint",
    "pdf",
    "pdfInt",
    "sample",
];

/// Canonical test name (BBM's spelling) for a user's spelling.
pub fn canonical_check(name: &str) -> Option<&'static str> {
    let n = name.to_ascii_lowercase().replace(['-', '_'], "");
    CHECKS
        .iter()
        .copied()
        .chain(std::iter::once("all"))
        .find(|c| c.to_ascii_lowercase() == n)
}

/// Run one check by name with its options from `opts`. They are checked first (values,
/// bounds, memory; see `options.rs` and `limits.rs`). The model runs under a watch that
/// adds the `values` criterion (`values.rs`).
pub fn run_check(name: &str, bsdf: &dyn Bsdf, opts: &AllOptions) -> Result<CheckResult> {
    let check = canonical_check(name).ok_or_else(|| unknown_test(name))?;
    if check == "all" {
        return Err(Error::Usage("`all` is not a single test".into()));
    }
    opts.validate_check(check)?;
    values::watched(bsdf, |bsdf| {
        Ok(match check {
            "reflectance" => reflectance::reflectance(bsdf, &opts.reflectance),
            "reciprocity" => reciprocity::reciprocity(bsdf, &opts.reciprocity),
            "adjoint" => adjoint::adjoint(bsdf, &opts.adjoint),
            "pdf" => pdf::pdf(bsdf, &opts.pdf),
            "pdfInt" => pdf_int::pdf_int(bsdf, &opts.pdf_int),
            _ => sample::sample(bsdf, &opts.sample)?,
        })
    })
}

/// The JSON of `check all BSDF --json`: the model, the verdict and every check's JSON.
pub fn suite_json(bsdf: &str, results: &[CheckResult]) -> serde_json::Value {
    let outcome = Outcome::of(results.iter().map(|r| r.outcome()));
    serde_json::json!({
        "bsdf": bsdf,
        "passed": outcome == Outcome::Pass,
        "outcome": outcome,
        "checks": results.iter().map(|r| r.json()).collect::<Vec<_>>(),
    })
}

/// The text of `check all BSDF` after its `Using BSDF` line: every check's text under its
/// name, then the summary table.
pub fn suite_text(results: &[CheckResult]) -> String {
    let mut s = String::new();
    for r in results {
        s.push_str(&format!("== {} ==\n{}", r.check, r.text()));
    }
    s + "\n" + &summary_table(results)
}

/// The error for a test name that is none of the tests, with a suggestion.
pub fn unknown_test(name: &str) -> Error {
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
