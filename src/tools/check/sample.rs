//! The `sample` check: a chi-square goodness-of-fit test of `sample()` against `pdf()`, an
//! adapter over the chi-square engine [`crate::math::chi2`] (the methods of Mitsuba 3's
//! `mitsuba.chi2` and pbrt-v4's `ChiSquareTest`):
//!
//! * the domain is `theta` x `phi` bins over the whole sphere (θ ∈ [0, π], φ ∈ [0, 2π));
//! * the sample function draws `sample_batch` per work unit of a trial from the check's
//!   streams (the re-run from the CONFIRM streams), samples of zero pdf not histogrammed
//!   unless `includeZeroPdfSamples`;
//! * the pdf function is `pdf_batch` of the trial's out direction;
//! * the engine integrates the expected counts by adaptive cubature, pools, and applies the
//!   two-stage Šidák rule at α₁ = 1 − (1 − α)^(1/trials): a trial fails only when its re-run
//!   on fresh samples also has p < α₁.
//!
//! This file adds the check's options, its criteria (mass, samples in empty bins,
//! chi-square, integration) and its report.

use super::common::{
    over_sphere, sample_into, tag, trial_directions, with_scratch, Scratch, Stage,
};
use super::{CheckResult, Criterion, SampleOptions, Status};
use crate::bsdf::{to_bsdf_string, Bsdf, BsdfSample, Component, TransportMode};
use crate::error::Result;
use crate::format::{fmt_g, fmt_vec3};
use crate::math::chi2::{self, Batch, ChiSquareTest, Directions, Draw};
use crate::math::cubature::{Estimate, Point, POINTS};
use crate::math::stats::sidak;
use crate::math::DVec3;
use crate::stream::{for_check, unit_key, CHECK_UNIT};
use serde_json::json;

/// The θ x φ bins over the sphere.
pub use crate::math::chi2::SphericalDomain as Bins;
pub use crate::math::chi2::{
    statistic, Expected, Histogram, Statistic, MASS_TOLERANCE, MAX_GRID, MIN_EXPECTED,
    ZERO_EXPECTED, ZERO_TOLERANCE,
};

/// pdf evaluations per bin by default (BBM's pdfSamples), for up to [`DEFAULT_BINS`] bins;
/// with more bins the default shrinks so that the whole sphere keeps this resolution.
pub const DEFAULT_PDF_SAMPLES: usize = 4096;
pub const DEFAULT_BINS: usize = 200;

/// The default pdf evaluations per bin for a bin count.
pub fn default_pdf_samples(bins: usize) -> usize {
    if bins <= DEFAULT_BINS {
        DEFAULT_PDF_SAMPLES
    } else {
        (DEFAULT_PDF_SAMPLES * DEFAULT_BINS / bins).max(POINTS)
    }
}

/// Chi-square cells (bins times trials) held at once; trials run in passes that fit.
pub const CELLS_PER_PASS: usize = 1 << 21;

/// The initial cubature grid for a number of pdf evaluations per bin.
pub fn grid_for(pdf_samples: usize) -> usize {
    ((pdf_samples as f64 / POINTS as f64).sqrt().round() as usize).clamp(1, MAX_GRID)
}

/// The queries of cubature points (x = θ, y = φ): directions into `s.wi`, each point's out
/// direction `wo_of(integral)` into `s.wo` and the Jacobian sin θ into `s.p2`.
pub(crate) fn cubature_queries(
    pts: &[Point],
    wo_of: &(dyn Fn(usize) -> DVec3 + Sync),
    s: &mut Scratch,
) {
    s.wi.clear();
    s.p2.clear();
    let mut dirs = Directions::default();
    for p in pts {
        let (d, sin) = dirs.of(p);
        s.wi.push(d);
        s.p2.push(sin);
    }
    s.wo.clear();
    s.wo.extend(pts.iter().map(|p| wo_of(p.integral)));
}

/// The engine's pdf function of a model: pdf(·, `wo_of(test)`), one `pdf_batch` per call.
fn pdf_function<'a>(
    b: &'a dyn Bsdf,
    wo_of: impl Fn(usize) -> DVec3 + Sync + 'a,
) -> impl Fn(&[usize], &[DVec3], &mut [f64]) + Sync + 'a {
    move |tests, wi, out| {
        with_scratch(|s| {
            s.wo.clear();
            s.wo.extend(tests.iter().map(|&t| wo_of(t)));
            b.pdf_batch(wi, &s.wo, Component::ALL, TransportMode::Radiance, out);
        })
    }
}

/// The engine's draw of one sample: not histogrammed without a sample or (unless
/// `include_zero`) with a zero pdf; invalid with a non-finite direction or a NaN pdf.
fn draw(s: &Option<BsdfSample>, include_zero: bool) -> Draw {
    match s {
        Some(s) if s.direction.is_finite() && !s.pdf.is_nan() => {
            if include_zero || s.pdf > 0.0 {
                Draw::At(s.direction)
            } else {
                Draw::Missing
            }
        }
        Some(_) => Draw::Invalid,
        None => Draw::Missing,
    }
}

/// The engine's sample function of a model for the trials (index, out direction): trial t's
/// unit u from `for_check(seed, tag, unit_key(trials[t].0, u))` (the fresh re-run with
/// [`tag::CONFIRM`]), one `sample_batch` per unit.
fn sample_function<'a>(
    b: &'a dyn Bsdf,
    trials: &'a [(usize, DVec3)],
    include_zero: bool,
    seed: u64,
    tag: u64,
) -> impl Fn(Batch, &mut Vec<Draw>) + Sync + 'a {
    move |batch, out| {
        let (trial, wo) = trials[batch.test];
        let tag = if batch.fresh { tag | tag::CONFIRM } else { tag };
        with_scratch(|s| {
            s.uniforms(
                &mut for_check(seed, tag, unit_key(trial, batch.unit)),
                batch.len,
            );
            s.same_wo(wo, batch.len);
            sample_into(b, &s.wo, &s.u, TransportMode::Radiance, &mut s.s);
            out.extend(s.s.iter().map(|d| draw(d, include_zero)));
        })
    }
}

/// The integral of pdf(·, out) over every bin of every direction: `result[d][k]`.
pub fn bin_integrals(
    b: &dyn Bsdf,
    dirs: &[DVec3],
    bins: Bins,
    grid: usize,
    n: f64,
) -> Vec<Vec<Estimate>> {
    let pdf = pdf_function(b, |t| dirs[t]);
    chi2::cell_integrals(&bins, dirs.len(), grid, n, &pdf)
}

/// ∫ pdf(·, out) over the whole sphere and over the lower hemisphere for each direction, by
/// the same cubature as the expected counts (`nt` x `np` bins, each from a `grid` x `grid`
/// start, absolute tolerance 0.01/`n` per bin): (integral, error bound, part below).
pub fn sphere_integrals(
    b: &dyn Bsdf,
    dirs: &[DVec3],
    nt: usize,
    np: usize,
    grid: usize,
    n: f64,
) -> Vec<(f64, f64, f64)> {
    let bins = Bins { theta: nt, phi: np };
    bin_integrals(b, dirs, bins, grid, n)
        .iter()
        .map(|est| {
            // With an even θ count the lower half of the bins is exactly the lower hemisphere.
            let below = est[bins.first_below()..].iter().map(|e| e.value[0]).sum();
            (
                est.iter().map(|e| e.value[0]).sum(),
                est.iter().map(|e| e.error[0]).sum(),
                below,
            )
        })
        .collect()
}

/// Histograms of `samples` draws of `sample(dir)` for each direction, with the streams of
/// `tag` (trial t's unit u from `for_check(seed, tag, unit_key(trials[t], u))`): one `sample_batch`
/// per unit, units of every direction in parallel, counts merged in unit order.
pub fn histograms(
    b: &dyn Bsdf,
    dirs: &[(usize, DVec3)],
    samples: usize,
    bins: Bins,
    include_zero: bool,
    seed: u64,
    tag: u64,
) -> Vec<Histogram> {
    let sample = sample_function(b, dirs, include_zero, seed, tag);
    let tests: Vec<usize> = (0..dirs.len()).collect();
    chi2::tabulate(&bins, &tests, samples, CHECK_UNIT, false, &sample)
}

/// One trial (one out direction).
#[derive(Clone, Debug)]
pub struct Trial {
    pub out: DVec3,
    pub expected: Expected,
    pub stat: Statistic,
    /// The p-value of the re-run on fresh samples (suspect trials only).
    pub p_confirm: Option<f64>,
    pub verdict: Stage,
    pub invalid: f64,
    pub missing: f64,
    pub refined_bins: usize,
}

/// Settings of one run of the test.
struct Run {
    samples: usize,
    bins: Bins,
    grid: usize,
    include_zero: bool,
    seed: u64,
}

/// Run the engine for a set of trials (index, out direction) at the per-trial level
/// `alpha`. Each trial comes with its observed counts.
fn run_trials(
    b: &dyn Bsdf,
    trials: &[(usize, DVec3)],
    r: &Run,
    alpha: f64,
) -> Vec<(Trial, Vec<f64>)> {
    let sample = sample_function(b, trials, r.include_zero, r.seed, tag::SAMPLE);
    let pdf = pdf_function(b, |t| trials[t].1);
    let test = ChiSquareTest {
        domain: &r.bins,
        sample: &sample,
        pdf: &pdf,
        sample_count: r.samples,
        unit: CHECK_UNIT,
        grid: r.grid,
    };
    let trial = |(res, &(_, out)): (chi2::TestResult, &(usize, DVec3))| {
        let trial = Trial {
            out,
            verdict: Stage::of(res.suspect, || res.confirmed),
            expected: res.expected,
            stat: res.stat,
            p_confirm: res.p_confirm,
            invalid: res.histogram.invalid,
            missing: res.histogram.missing,
            refined_bins: res.refined_cells,
        };
        (trial, res.histogram.counts)
    };
    let results = test.run(trials.len(), alpha);
    results.into_iter().zip(trials).map(trial).collect()
}

/// The `sample` check.
pub fn sample(b: &dyn Bsdf, o: &SampleOptions) -> Result<CheckResult> {
    let bins = Bins {
        theta: o.theta_bins.unwrap_or(10),
        phi: o.phi_bins.unwrap_or(20),
    };
    let pdf_samples = o
        .pdf_samples
        .unwrap_or_else(|| default_pdf_samples(bins.count()));
    let samples = o.samples.unwrap_or(100_000);
    let trials = o.trials.unwrap_or(10);
    let run = Run {
        samples,
        bins,
        grid: grid_for(pdf_samples),
        include_zero: o.include_zero_pdf_samples,
        seed: o.seed,
    };
    let alpha = sidak(o.significance, trials);
    let dirs = trial_directions(
        o.seed,
        tag::SAMPLE_DIR,
        trials,
        over_sphere(b, o.sample_sphere),
    );
    let mut lines = vec![format!(
        "Testing if sample and pdf match: {pdf_samples} PDF evaluations per bin ({g} x {g} adaptive cubature cells), and {samples} direction samples, with ({} x {}) bins over {trials} trials{}.",
        bins.phi, bins.theta,
        if o.include_zero_pdf_samples { ", including zero pdf samples" } else { "" },
        g = run.grid,
    )];
    let mut summary = Summary::default();
    let mut worst: Option<(Trial, Vec<f64>)> = None;
    // Trials in passes small enough to hold every bin of every trial of the pass.
    let pass = (CELLS_PER_PASS / bins.count().max(1)).max(1);
    let indexed: Vec<(usize, DVec3)> = dirs.into_iter().enumerate().collect();
    for part in indexed.chunks(pass) {
        for (tr, observed) in run_trials(b, part, &run, alpha) {
            lines.extend(trial_lines(&tr, alpha, o.significance, trials));
            summary.add(&tr);
            if o.plot.is_some() && worse(&tr, worst.as_ref().map(|w| &w.0)) {
                worst = Some((tr, observed));
            }
        }
    }
    let criteria = summary.criteria(alpha, o.significance, trials, samples as f64);
    let failed = criteria.iter().any(|c| c.status == Status::Fail);
    if let (Some(path), Some((w, h))) = (&o.plot, &worst) {
        super::plot::write_histograms(path, bins.theta, bins.phi, h, &w.expected.counts)?;
        lines.push(format!(
            " Wrote observed | expected | observed − expected for out = {} to {}{}.",
            fmt_vec3(w.out),
            path.display(),
            if failed { " (the worst trial)" } else { "" }
        ));
    }
    Ok(CheckResult {
        check: "sample",
        bsdf: to_bsdf_string(b),
        lines,
        summary: summary.short(),
        criteria,
        figures: json!({
            "samples": samples, "theta": bins.theta, "phi": bins.phi, "pdf_samples": pdf_samples,
            "alpha_per_trial": alpha, "trials": summary.trials,
        }),
    })
}

/// The trial to plot: samples in empty bins first, then the lowest p.
fn worse(a: &Trial, than: Option<&Trial>) -> bool {
    let k = |t: &Trial| {
        (
            t.stat.zero_cell_samples + t.invalid,
            -t.stat.p.unwrap_or(1.0),
        )
    };
    than.is_none_or(|b| k(a).partial_cmp(&k(b)) == Some(std::cmp::Ordering::Greater))
}

fn trial_lines(tr: &Trial, alpha: f64, significance: f64, trials: usize) -> Vec<String> {
    let st = &tr.stat;
    let e = &tr.expected;
    let mut lines = vec![format!(
        " Chi2 for {} = {} (with {} degrees of freedom).",
        fmt_vec3(tr.out),
        fmt_g(st.chi2),
        st.dof
    )];
    lines.push(match st.p {
        Some(p) => format!(
            "  P = {} (reject if lower than {} = 1 − (1 − {})^(1/{trials})).",
            fmt_g(p),
            fmt_g(alpha),
            fmt_g(significance)
        ),
        None => "  No degrees of freedom; need at least 1 to compute P.".to_string(),
    });
    if tr.verdict != Stage::Pass {
        lines.push(format!(
            "  Re-run on fresh samples: P = {} ({}).",
            tr.p_confirm.map_or("-".into(), fmt_g),
            if tr.verdict.fails() {
                "confirmed"
            } else {
                "not confirmed: a chance fluctuation"
            }
        ));
    }
    lines.push(format!(
        "  ∫pdf = {} ± {}; not histogrammed {} (expected {}); {} cells pooled; {} samples in zero-expected bins; {} invalid{}{}",
        fmt_g(e.integral),
        fmt_g(e.integral_error),
        tr.missing,
        fmt_g(e.missing),
        st.pooled,
        st.zero_cell_samples,
        tr.invalid,
        if tr.refined_bins > 0 { format!("; {} bins re-integrated finer", tr.refined_bins) } else { String::new() },
        if e.converged { "" } else { "; integration tolerance not reached in some bins" },
    ));
    lines
}

/// What the criteria need from the trials.
#[derive(Default)]
struct Summary {
    worst_mass: f64,
    max_integral: f64,
    worst_zero: f64,
    tested: usize,
    min_p: f64,
    /// The first-run p and the re-run p of the worst confirmed (else not confirmed) trial.
    worst_stage: Option<(Stage, f64, Option<f64>)>,
    nan: bool,
    unconverged: bool,
    worst_error: f64,
    trials: Vec<serde_json::Value>,
}

impl Summary {
    fn add(&mut self, t: &Trial) {
        let e = &t.expected;
        if self.trials.is_empty() {
            self.worst_mass = f64::NEG_INFINITY;
            self.max_integral = f64::NEG_INFINITY;
            self.min_p = f64::INFINITY;
        }
        self.worst_mass = self
            .worst_mass
            .max(e.integral - 1.0 - 3.0 * e.integral_error);
        self.max_integral = self.max_integral.max(e.integral);
        self.worst_zero = self.worst_zero.max(t.stat.zero_cell_samples + t.invalid);
        self.nan |= !e.integral.is_finite();
        if !e.converged {
            self.unconverged = true;
            self.worst_error = e.errors.iter().copied().fold(self.worst_error, f64::max);
        }
        if let Some(p) = t.stat.p {
            self.tested += 1;
            self.min_p = self.min_p.min(p);
            if t.verdict != Stage::Pass {
                let rank = |s: &Stage| u8::from(s.fails());
                if self
                    .worst_stage
                    .is_none_or(|(s, q, _)| (rank(&t.verdict), -p) > (rank(&s), -q))
                {
                    self.worst_stage = Some((t.verdict, p, t.p_confirm));
                }
            }
        }
        self.trials.push(json!({
            "out": [t.out.x, t.out.y, t.out.z],
            "chi2": t.stat.chi2, "dof": t.stat.dof, "p": t.stat.p, "p_confirm": t.p_confirm,
            "integral": e.integral, "integral_error": e.integral_error,
            "not_histogrammed": t.missing, "not_histogrammed_expected": e.missing,
            "pooled_cells": t.stat.pooled, "zero_bin_samples": t.stat.zero_cell_samples,
            "invalid": t.invalid, "refined_bins": t.refined_bins, "converged": e.converged,
        }));
    }

    fn criteria(&self, alpha: f64, significance: f64, trials: usize, n: f64) -> Vec<Criterion> {
        let mut c = vec![];
        if self.nan {
            c.push(Criterion::new(
                "finite",
                false,
                "pdf is finite",
                "NaN or infinite pdf met while integrating",
                None,
            ));
        }
        c.push(Criterion::new(
            "mass",
            self.worst_mass <= MASS_TOLERANCE,
            format!("∫pdf over the sphere <= 1 + {MASS_TOLERANCE:e} + 3 · integration error"),
            format!("max ∫pdf {}", fmt_g(self.max_integral)),
            Some(self.max_integral),
        ));
        let zero_tol = (ZERO_TOLERANCE * n).floor();
        c.push(Criterion::new(
            "zero bins",
            self.worst_zero <= zero_tol,
            format!(
                "samples in bins of zero expected count (or invalid) <= {zero_tol} per trial ({ZERO_TOLERANCE:e} of samples)"
            ),
            format!("worst trial {}", self.worst_zero),
            Some(self.worst_zero),
        ));
        c.push(self.chi_square(alpha, significance, trials));
        if self.unconverged {
            c.push(Criterion::info(
                "integration",
                "bin integrals within 0.01 expected samples",
                format!(
                    "worst bin error estimate {} samples",
                    fmt_g(self.worst_error)
                ),
            ));
        }
        c
    }

    fn chi_square(&self, alpha: f64, significance: f64, trials: usize) -> Criterion {
        let rule = format!(
            "p >= {} in every trial (α = {} Šidák-corrected over {trials}); a trial below is run again on fresh samples and fails only if the re-run is below too",
            fmt_g(alpha),
            fmt_g(significance)
        );
        if self.tested == 0 {
            return Criterion::inconclusive(
                "chi-square",
                format!("{rule}; needs at least 1 degree of freedom (more samples or bins)"),
                "no trial had a degree of freedom",
            );
        }
        let mut measured = format!("min p {} over {} trials", fmt_g(self.min_p), self.tested);
        let mut fails = false;
        if let Some((stage, p, q)) = self.worst_stage {
            fails = stage.fails();
            measured = format!(
                "{measured}; p {} re-run on fresh samples: p {} ({})",
                fmt_g(p),
                q.map_or("-".into(), fmt_g),
                if fails { "confirmed" } else { "not confirmed" }
            );
        }
        Criterion::new("chi-square", !fails, rule, measured, Some(self.min_p))
    }

    fn short(&self) -> String {
        format!(
            "min p {}{}{}",
            if self.min_p.is_finite() {
                fmt_g(self.min_p)
            } else {
                "-".into()
            },
            match self.worst_stage {
                Some((s, _, Some(q))) if !s.fails() => format!(" (re-run {})", fmt_g(q)),
                _ => String::new(),
            },
            if self.worst_zero > 0.0 {
                format!(", {} in empty bins", self.worst_zero)
            } else {
                String::new()
            }
        )
    }
}
