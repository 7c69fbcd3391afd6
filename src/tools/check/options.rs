//! The options of each check: one plain struct per check, each field with one meaning, and
//! [`AllOptions`] composing them for `bbm check all` and for [`super::run_check`] by name.
//!
//! A count left `None` takes the check's default (BBM's). Every struct validates itself:
//! `check_values` refuses what is wrong on any machine (a significance outside (0, 1), a zero
//! count, an unknown plot format), `validate` adds the bounds and the memory estimate of
//! `limits.rs`. The front ends (the CLI's `cli/check.rs`, the Python binding) only translate
//! their arguments into these structs.

use super::limits::{self, Counts};
use crate::error::{Error, Result};
use std::path::PathBuf;

/// The significance of each statistical criterion when none is given.
pub const DEFAULT_SIGNIFICANCE: f64 = 0.01;

/// Out directions of the reflectance check in `all` runs (0°, 22.5°, 45°, 67.5°).
pub const ALL_THETA: usize = 4;

/// `reflectance`: the directional albedo against 1 at out directions.
#[derive(Clone, Debug, PartialEq)]
pub struct ReflectanceOptions {
    /// Samples per out direction (default 100000).
    pub samples: Option<usize>,
    /// Out directions (default 1; [`ALL_THETA`] in `all`). BBM's keyword `theta`.
    pub directions: Option<usize>,
    /// Print the BSDF-sampled estimate as BBM's `Estimate` (both are computed).
    pub importance_sampling: bool,
    pub significance: f64,
    pub seed: u64,
}

/// `reciprocity`: eval(a, b) against eval(b, a).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ReciprocityOptions {
    /// Direction pairs (default 100000).
    pub samples: Option<usize>,
    /// Override the registration's `reciprocal` flag (None: look it up).
    pub reciprocal: Option<bool>,
    pub seed: u64,
}

/// `adjoint`: radiance against importance queries (Veach's adjoint).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct AdjointOptions {
    /// Direction pairs (default 100000).
    pub samples: Option<usize>,
    /// Override the registration's `reciprocal` flag (None: look it up).
    pub reciprocal: Option<bool>,
    pub seed: u64,
}

/// `pdf`: pdf ≥ 0, sample().pdf = pdf(), nothing sampled below the horizon.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct PdfOptions {
    /// Samples (default 100000).
    pub samples: Option<usize>,
    /// Stop after this many failures (default 10).
    pub max_error: Option<usize>,
    /// Sampled directions below the horizon with non-zero pdf are failures.
    pub check_below_horizon: bool,
    /// Draw out directions over the sphere instead of the hemisphere.
    pub sample_sphere: bool,
    pub seed: u64,
}

/// `pdfInt`: the pdf integrates to at most 1 at random out directions.
#[derive(Clone, Debug, PartialEq)]
pub struct PdfIntOptions {
    /// Samples per trial (default 100000).
    pub samples: Option<usize>,
    /// Random out directions (default 10).
    pub trials: Option<usize>,
    /// Draw out directions over the sphere instead of the hemisphere.
    pub sample_sphere: bool,
    pub significance: f64,
    pub seed: u64,
}

/// `sample`: the chi-square test of sample() against pdf() at random out directions.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleOptions {
    /// Samples per trial (default 100000).
    pub samples: Option<usize>,
    /// θ bins of the histogram (default 10). BBM's keyword `theta`.
    pub theta_bins: Option<usize>,
    /// φ bins of the histogram (default 20). BBM's keyword `phi`.
    pub phi_bins: Option<usize>,
    /// Random out directions (default 10).
    pub trials: Option<usize>,
    /// pdf evaluations per bin of the initial cubature grid (default: enough for the bins).
    pub pdf_samples: Option<usize>,
    /// Draw out directions over the sphere instead of the hemisphere.
    pub sample_sphere: bool,
    /// Also histogram samples whose pdf is zero.
    pub include_zero_pdf_samples: bool,
    pub significance: f64,
    pub seed: u64,
    /// Write the worst trial's histograms here (.png, .pfm or .exr).
    pub plot: Option<PathBuf>,
}

/// Every check's options: what `bbm check all` runs with ([`AllOptions::for_all`] gives
/// `all`'s own defaults), and what [`super::run_check`] takes a check's options from.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct AllOptions {
    pub reflectance: ReflectanceOptions,
    pub reciprocity: ReciprocityOptions,
    pub adjoint: AdjointOptions,
    pub pdf: PdfOptions,
    pub pdf_int: PdfIntOptions,
    pub sample: SampleOptions,
}

impl Default for ReflectanceOptions {
    fn default() -> Self {
        ReflectanceOptions {
            samples: None,
            directions: None,
            importance_sampling: false,
            significance: DEFAULT_SIGNIFICANCE,
            seed: 0,
        }
    }
}

impl Default for PdfIntOptions {
    fn default() -> Self {
        PdfIntOptions {
            samples: None,
            trials: None,
            sample_sphere: false,
            significance: DEFAULT_SIGNIFICANCE,
            seed: 0,
        }
    }
}

impl Default for SampleOptions {
    fn default() -> Self {
        SampleOptions {
            samples: None,
            theta_bins: None,
            phi_bins: None,
            trials: None,
            pdf_samples: None,
            sample_sphere: false,
            include_zero_pdf_samples: false,
            significance: DEFAULT_SIGNIFICANCE,
            seed: 0,
            plot: None,
        }
    }
}

/// Refuse a significance level outside (0, 1).
pub fn check_significance(significance: f64) -> Result<()> {
    if !(significance > 0.0 && significance < 1.0) {
        return Err(Error::Usage(format!(
            "significance must lie in (0, 1), got {significance}"
        )));
    }
    Ok(())
}

/// Refuse zero counts, in the order given (`name` is BBM's keyword).
fn at_least_one(counts: &[(&str, Option<usize>)]) -> Result<()> {
    match counts.iter().find(|(_, v)| *v == Some(0)) {
        Some((name, _)) => Err(Error::Usage(format!("{name} must be at least 1"))),
        None => Ok(()),
    }
}

/// What the options of every check do: their checks without and with the machine's limits.
pub trait CheckOptions {
    /// The check's name (BBM's spelling).
    const CHECK: &'static str;
    /// Refuse what is wrong on any machine: significance, zero counts, the plot format.
    fn check_values(&self) -> Result<()>;
    /// The counts the bounds and the memory estimate are about.
    fn counts(&self) -> Counts;
    /// The bounds and the memory estimate (`limits.rs`).
    fn check_bounds(&self) -> Result<()> {
        limits::validate(Self::CHECK, &self.counts())
    }
    /// Everything: the values, then the bounds.
    fn validate(&self) -> Result<()> {
        self.check_values()?;
        self.check_bounds()
    }
}

impl CheckOptions for ReflectanceOptions {
    const CHECK: &'static str = "reflectance";
    fn check_values(&self) -> Result<()> {
        check_significance(self.significance)?;
        at_least_one(&[("samples", self.samples), ("theta", self.directions)])
    }
    fn counts(&self) -> Counts {
        Counts {
            samples: self.samples,
            directions: self.directions,
            ..Counts::default()
        }
    }
}

impl CheckOptions for ReciprocityOptions {
    const CHECK: &'static str = "reciprocity";
    fn check_values(&self) -> Result<()> {
        at_least_one(&[("samples", self.samples)])
    }
    fn counts(&self) -> Counts {
        Counts {
            samples: self.samples,
            ..Counts::default()
        }
    }
}

impl CheckOptions for AdjointOptions {
    const CHECK: &'static str = "adjoint";
    fn check_values(&self) -> Result<()> {
        at_least_one(&[("samples", self.samples)])
    }
    fn counts(&self) -> Counts {
        Counts {
            samples: self.samples,
            ..Counts::default()
        }
    }
}

impl CheckOptions for PdfOptions {
    const CHECK: &'static str = "pdf";
    fn check_values(&self) -> Result<()> {
        at_least_one(&[("samples", self.samples)])
    }
    fn counts(&self) -> Counts {
        Counts {
            samples: self.samples,
            max_error: self.max_error,
            ..Counts::default()
        }
    }
}

impl CheckOptions for PdfIntOptions {
    const CHECK: &'static str = "pdfInt";
    fn check_values(&self) -> Result<()> {
        check_significance(self.significance)?;
        at_least_one(&[("samples", self.samples), ("trials", self.trials)])
    }
    fn counts(&self) -> Counts {
        Counts {
            samples: self.samples,
            trials: self.trials,
            ..Counts::default()
        }
    }
}

impl CheckOptions for SampleOptions {
    const CHECK: &'static str = "sample";
    fn check_values(&self) -> Result<()> {
        check_significance(self.significance)?;
        at_least_one(&[
            ("samples", self.samples),
            ("theta", self.theta_bins),
            ("phi", self.phi_bins),
            ("trials", self.trials),
            ("pdfSamples", self.pdf_samples),
        ])?;
        if let Some(p) = &self.plot {
            super::plot::format_of(p)?;
        }
        Ok(())
    }
    fn counts(&self) -> Counts {
        Counts {
            samples: self.samples,
            trials: self.trials,
            pdf_samples: self.pdf_samples,
            bins: (self.theta_bins, self.phi_bins),
            ..Counts::default()
        }
    }
}

impl AllOptions {
    /// The same options with every check at `seed` and (the statistical ones) at
    /// `significance`.
    pub fn with_seed_and_significance(mut self, seed: u64, significance: f64) -> Self {
        self.reflectance.seed = seed;
        self.reciprocity.seed = seed;
        self.adjoint.seed = seed;
        self.pdf.seed = seed;
        self.pdf_int.seed = seed;
        self.sample.seed = seed;
        self.reflectance.significance = significance;
        self.pdf_int.significance = significance;
        self.sample.significance = significance;
        self
    }

    /// The same options with every check at `samples` (per direction, pair or trial).
    pub fn with_samples(mut self, samples: Option<usize>) -> Self {
        self.reflectance.samples = samples;
        self.reciprocity.samples = samples;
        self.adjoint.samples = samples;
        self.pdf.samples = samples;
        self.pdf_int.samples = samples;
        self.sample.samples = samples;
        self
    }

    /// The same options with pdfInt and sample at `trials` random out directions.
    pub fn with_trials(mut self, trials: Option<usize>) -> Self {
        self.pdf_int.trials = trials;
        self.sample.trials = trials;
        self
    }

    /// The options of `all` runs: these, except reflectance at [`ALL_THETA`] directions when
    /// none are given, and pdf with checkBelowHorizon.
    pub fn for_all(&self) -> AllOptions {
        let mut x = self.clone();
        x.reflectance.directions = Some(self.reflectance.directions.unwrap_or(ALL_THETA));
        x.pdf.check_below_horizon = true;
        x
    }

    /// Every check's values. The sample check takes every counted keyword in BBM's keyword
    /// order, so it goes first: the first bad keyword is the one reported.
    pub fn check_values(&self) -> Result<()> {
        self.sample.check_values()?;
        self.reflectance.check_values()?;
        self.reciprocity.check_values()?;
        self.adjoint.check_values()?;
        self.pdf.check_values()?;
        self.pdf_int.check_values()
    }

    /// One check's values and bounds (`check` is a canonical single test's name).
    pub fn validate_check(&self, check: &str) -> Result<()> {
        match check {
            "reflectance" => self.reflectance.validate(),
            "reciprocity" => self.reciprocity.validate(),
            "adjoint" => self.adjoint.validate(),
            "pdf" => self.pdf.validate(),
            "pdfInt" => self.pdf_int.validate(),
            _ => self.sample.validate(),
        }
    }

    /// Every check's bounds, in BBM's order.
    pub fn check_bounds(&self) -> Result<()> {
        self.reflectance.check_bounds()?;
        self.reciprocity.check_bounds()?;
        self.adjoint.check_bounds()?;
        self.pdf.check_bounds()?;
        self.pdf_int.check_bounds()?;
        self.sample.check_bounds()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_check_refuses_its_own_bad_values() {
        let zero = ReflectanceOptions {
            directions: Some(0),
            ..Default::default()
        };
        assert_eq!(
            zero.validate().unwrap_err().to_string(),
            "theta must be at least 1"
        );
        let plot = SampleOptions {
            plot: Some("x.jpg".into()),
            ..Default::default()
        };
        assert!(plot.validate().is_err());
        let odd = PdfIntOptions {
            significance: 1.5,
            ..Default::default()
        };
        assert!(odd.validate().unwrap_err().to_string().contains("(0, 1)"));
        // A θ-bin count means nothing to reflectance: 10^5 bins pass its bounds.
        let mut all = AllOptions::default();
        all.sample.theta_bins = Some(100_000);
        all.sample.phi_bins = Some(100_000);
        all.validate_check("reflectance").unwrap();
        assert!(all.validate_check("sample").is_err());
    }

    #[test]
    fn all_reports_the_first_bad_keyword_in_keyword_order() {
        let mut all = AllOptions::default();
        all.pdf_int.trials = Some(0);
        all.sample.trials = Some(0);
        all.sample.phi_bins = Some(0);
        let e = all.check_values().unwrap_err().to_string();
        assert_eq!(e, "phi must be at least 1");
    }

    #[test]
    fn all_has_its_own_defaults() {
        let all = AllOptions::default().for_all();
        assert_eq!(all.reflectance.directions, Some(ALL_THETA));
        assert!(all.pdf.check_below_horizon);
        let mut given = AllOptions::default();
        given.reflectance.directions = Some(2);
        assert_eq!(given.for_all().reflectance.directions, Some(2));
    }
}
