//! The `sample` check: a chi-square goodness-of-fit test of `sample()` against `pdf()`, built
//! on the methods of Mitsuba 3 (`mitsuba.chi2`) and pbrt-v4 (`ChiSquareTest`):
//!
//! * `theta` x `phi` bins over the whole sphere (θ ∈ [0, π], φ ∈ [0, 2π));
//! * the expected count of each bin is `samples` times the integral of pdf(·, out) over the bin,
//!   computed deterministically by adaptive Genz–Malik cubature in (θ, φ) with Jacobian sin θ
//!   and an error estimate (`quadrature.rs`), every bin of every trial at once; bins where many
//!   samples land but the integral is tiny are re-integrated on finer grids (a peak narrower
//!   than the first grid);
//! * one extra cell holds the samples not histogrammed (no sample, or zero pdf unless
//!   `includeZeroPdfSamples`), with expected count `samples` · (1 − ∫pdf): a pdf scaled by a
//!   constant fails even where the shape is right; ∫pdf > 1 fails outright;
//! * samples in cells of zero expected count fail beyond a tiny tolerance;
//! * cells of expected count < 5 are pooled in ascending order; dof = cells − 1;
//! * p = Q(dof/2, χ²/2) (regularised upper incomplete gamma). A trial with
//!   p < α₁ = 1 − (1 − α)^(1/trials) (Šidák) is suspect and is run again on fresh samples
//!   (same direction and expected counts); it fails only when the re-run also has p < α₁.

use super::common::{
    key, ordered, over_sphere, pdf_into, sample_into, stream, tag, trial_directions, unit_count,
    unit_range, with_scratch, Scratch, Stage,
};
use super::{CheckResult, Criterion, SampleOptions, Status};
use crate::bsdf::{to_bsdf_string, Bsdf, BsdfSample, TransportMode};
use crate::error::Result;
use crate::format::{fmt_g, fmt_vec3};
use crate::math::cubature::{integrate, Estimate, Integral, Point, Tolerance, POINTS};
use crate::math::stats::{chi2_sf, pearson, sidak};
use crate::math::{spherical, DVec3};
use serde_json::json;
use std::f64::consts::PI;

/// Expected count at or below which a cell counts as empty.
pub const ZERO_EXPECTED: f64 = 1e-8;
/// Samples tolerated in empty cells, as a fraction of all samples.
pub const ZERO_TOLERANCE: f64 = 1e-5;
/// Tolerated excess of ∫pdf over 1 (beyond the integration error estimate).
pub const MASS_TOLERANCE: f64 = 1e-4;
/// Minimum expected count per cell before pooling.
pub const MIN_EXPECTED: f64 = 5.0;
/// pdf evaluations per bin by default (BBM's pdfSamples), for up to [`DEFAULT_BINS`] bins;
/// with more bins the default shrinks so that the whole sphere keeps this resolution.
pub const DEFAULT_PDF_SAMPLES: usize = 4096;
pub const DEFAULT_BINS: usize = 200;

/// The θ x φ bins over the sphere.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bins {
    pub theta: usize,
    pub phi: usize,
}

impl Bins {
    pub fn count(&self) -> usize {
        self.theta * self.phi
    }
    /// Bin index of a direction (θ-major: t·phi + p).
    #[inline]
    pub fn of(&self, d: DVec3) -> usize {
        let t = ((spherical::theta(d) / PI * self.theta as f64) as usize).min(self.theta - 1);
        let p = ((spherical::phi(d) / (2.0 * PI) * self.phi as f64) as usize).min(self.phi - 1);
        t * self.phi + p
    }
    /// (θ range, φ range) of bin `k`.
    pub fn bounds(&self, k: usize) -> ([f64; 2], [f64; 2]) {
        let (t, p) = ((k / self.phi) as f64, (k % self.phi) as f64);
        let (dt, dp) = (PI / self.theta as f64, 2.0 * PI / self.phi as f64);
        ([t * dt, (t + 1.0) * dt], [p * dp, (p + 1.0) * dp])
    }
}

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

/// The largest initial cubature grid of a bin (also for the finer re-integrations).
pub const MAX_GRID: usize = 1024;

/// The initial cubature grid for a number of pdf evaluations per bin.
pub fn grid_for(pdf_samples: usize) -> usize {
    ((pdf_samples as f64 / POINTS as f64).sqrt().round() as usize).clamp(1, MAX_GRID)
}

/// The cubature settings of one bin: initial `grid`, absolute tolerance 0.01 expected samples
/// (of `n`), relative 1e-7, and a budget of 16 initial grids (at least `floor` evaluations).
fn bin_tolerance(grid: usize, n: f64, floor: usize) -> Tolerance {
    Tolerance {
        grid,
        abs: 0.01 / n,
        rel: 1e-7,
        max_evals: (grid * grid * POINTS * 16).max(floor),
    }
}

/// The evaluation floor per bin: 100,000 for the default 200 bins, the same total over more.
fn eval_floor(bins: usize) -> usize {
    (100_000 * DEFAULT_BINS / bins.max(1)).max(POINTS)
}

/// The last few (x, sin x, cos x): the 17 points of a cubature rule have 7 distinct θ and 7
/// distinct φ, so most sines are found here (the trigonometry was a third of pdfInt's time).
struct SinCos {
    keys: [u64; 8],
    values: [(f64, f64); 8],
    next: usize,
}

impl Default for SinCos {
    fn default() -> Self {
        // Empty slots: a NaN key whose value is NaN (a NaN argument gives NaN either way).
        SinCos {
            keys: [f64::NAN.to_bits(); 8],
            values: [(f64::NAN, f64::NAN); 8],
            next: 0,
        }
    }
}

impl SinCos {
    #[inline]
    fn of(&mut self, x: f64) -> (f64, f64) {
        let k = x.to_bits();
        if let Some(i) = self.keys.iter().position(|&c| c == k) {
            return self.values[i];
        }
        let v = x.sin_cos();
        self.keys[self.next] = k;
        self.values[self.next] = v;
        self.next = (self.next + 1) % 8;
        v
    }
}

/// Directions of cubature points (x = θ, y = φ).
#[derive(Default)]
pub struct Directions {
    theta: SinCos,
    phi: SinCos,
}

impl Directions {
    /// The direction of a point and the Jacobian sin θ.
    #[inline]
    pub fn of(&mut self, p: &Point) -> (DVec3, f64) {
        let (st, ct) = self.theta.of(p.x);
        let (sp, cp) = self.phi.of(p.y);
        (DVec3::new(cp * st, sp * st, ct), st)
    }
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

/// ∫ pdf(·, wo) over (θ, φ) rectangles: `wo_of(integral)` gives each integral's out
/// direction. One `pdf_batch` call per batch of points.
fn pdf_integrals(
    b: &dyn Bsdf,
    integrals: &[Integral],
    wo_of: &(dyn Fn(usize) -> DVec3 + Sync),
) -> Vec<Estimate> {
    let f = |pts: &[Point], out: &mut [[f64; 1]]| {
        with_scratch(|s| {
            cubature_queries(pts, wo_of, s);
            pdf_into(b, &s.wi, &s.wo, TransportMode::Radiance, &mut s.p);
            for ((o, v), sin) in out.iter_mut().zip(&s.p).zip(&s.p2) {
                o[0] = v * sin;
            }
        })
    };
    integrate(integrals, &f)
}

/// The integral of pdf(·, out) over every bin of every direction: `result[d][k]`.
pub fn bin_integrals(
    b: &dyn Bsdf,
    dirs: &[DVec3],
    bins: Bins,
    grid: usize,
    n: f64,
) -> Vec<Vec<Estimate>> {
    let nb = bins.count();
    let tol = bin_tolerance(grid, n, eval_floor(nb));
    let integrals: Vec<Integral> = (0..dirs.len() * nb)
        .map(|k| {
            let (x, y) = bins.bounds(k % nb);
            Integral { x, y, tol }
        })
        .collect();
    let est = pdf_integrals(b, &integrals, &|k| dirs[k / nb]);
    est.chunks(nb.max(1)).map(|c| c.to_vec()).collect()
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
            let below = est[nb_below(bins)..].iter().map(|e| e.value[0]).sum();
            (
                est.iter().map(|e| e.value[0]).sum(),
                est.iter().map(|e| e.error[0]).sum(),
                below,
            )
        })
        .collect()
}

fn nb_below(bins: Bins) -> usize {
    bins.theta.div_ceil(2) * bins.phi
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cached_directions_are_the_computed_ones() {
        let mut d = Directions::default();
        for (x, y) in [
            (0.0, 0.0),
            (0.3, 2.0),
            (0.0, 2.0),
            (0.3, 0.0),
            (3.0, 6.2),
            (0.0, 0.0),
        ] {
            let p = Point { integral: 0, x, y };
            let (v, s) = d.of(&p);
            assert_eq!(v, spherical::from_angles(y, x));
            assert_eq!(s, x.sin());
        }
        assert!(d
            .of(&Point {
                integral: 0,
                x: f64::NAN,
                y: 0.0
            })
            .0
            .is_nan());
    }
}

/// Sampled directions of one direction's histogram.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Histogram {
    pub counts: Vec<f64>,
    /// Samples not histogrammed: no sample, or zero pdf (unless zero-pdf samples are kept).
    pub missing: f64,
    /// Samples with a non-finite direction or a NaN pdf.
    pub invalid: f64,
}

const MISSING: u32 = u32::MAX;
const INVALID: u32 = u32::MAX - 1;

/// The cell code of one sample.
fn code(s: &Option<BsdfSample>, bins: Bins, include_zero: bool) -> u32 {
    match s {
        Some(s) if s.direction.is_finite() && !s.pdf.is_nan() => {
            if include_zero || s.pdf > 0.0 {
                bins.of(s.direction) as u32
            } else {
                MISSING
            }
        }
        Some(_) => INVALID,
        None => MISSING,
    }
}

/// Histograms of `samples` draws of `sample(dir)` for each direction, with the streams of
/// `tag` (trial t's unit u from `stream(seed, tag, key(trials[t], u))`): one `sample_batch`
/// per unit, units of every direction in parallel, counts merged as they come.
pub fn histograms(
    b: &dyn Bsdf,
    dirs: &[(usize, DVec3)],
    samples: usize,
    bins: Bins,
    include_zero: bool,
    seed: u64,
    tag: u64,
) -> Vec<Histogram> {
    let per = unit_count(samples);
    let mut out = vec![
        Histogram {
            counts: vec![0.0; bins.count()],
            ..Histogram::default()
        };
        dirs.len()
    ];
    let job = |k: usize| {
        let (d, u) = (k / per, k % per);
        let (trial, wo) = dirs[d];
        let n = unit_range(samples, u).len();
        with_scratch(|s| {
            s.uniforms(&mut stream(seed, tag, key(trial, u)), n);
            s.same_wo(wo, n);
            sample_into(b, &s.wo, &s.u, TransportMode::Radiance, &mut s.s);
            s.s.iter()
                .map(|d| code(d, bins, include_zero))
                .collect::<Vec<u32>>()
        })
    };
    ordered(dirs.len() * per, job, |k, codes| {
        let h = &mut out[k / per];
        for c in codes {
            match c {
                MISSING => h.missing += 1.0,
                INVALID => h.invalid += 1.0,
                c => h.counts[c as usize] += 1.0,
            }
        }
        true
    });
    out
}

/// Pearson's statistic of a histogram against the expected counts.
#[derive(Clone, Debug, PartialEq)]
pub struct Statistic {
    pub chi2: f64,
    pub dof: i64,
    /// None without a degree of freedom or with non-finite expectations.
    pub p: Option<f64>,
    pub pooled: usize,
    /// Samples in cells of (essentially) zero expectation.
    pub zero_cell_samples: f64,
}

/// The expected counts of one direction: per bin, the not-histogrammed cell, ∫pdf.
#[derive(Clone, Debug, PartialEq)]
pub struct Expected {
    pub counts: Vec<f64>,
    pub errors: Vec<f64>,
    pub missing: f64,
    pub integral: f64,
    pub integral_error: f64,
    pub converged: bool,
}

impl Expected {
    pub fn new(est: &[Estimate], n: f64) -> Expected {
        let integral: f64 = est.iter().map(|e| e.value[0]).sum();
        Expected {
            counts: est.iter().map(|e| e.value[0] * n).collect(),
            errors: est.iter().map(|e| e.error[0] * n).collect(),
            missing: (n * (1.0 - integral)).max(0.0),
            integral,
            integral_error: est.iter().map(|e| e.error[0]).sum(),
            converged: est.iter().all(|e| e.converged),
        }
    }
}

/// The chi-square statistic of `h` against `e`.
pub fn statistic(h: &Histogram, e: &Expected) -> Statistic {
    let mut cells: Vec<(f64, f64)> = h
        .counts
        .iter()
        .zip(&e.counts)
        .map(|(&o, &x)| (o, x.max(0.0)))
        .collect();
    cells.push((h.missing, e.missing));
    let valid = e.integral.is_finite() && e.counts.iter().all(|x| x.is_finite());
    let pe = pearson(&cells, MIN_EXPECTED, ZERO_EXPECTED);
    // Samples in empty histogram bins; the not-histogrammed cell counts only when the pdf
    // does not integrate above 1 (that case fails the mass criterion instead).
    let mut zero: f64 = cells[..cells.len() - 1]
        .iter()
        .filter(|c| c.1 <= ZERO_EXPECTED)
        .map(|c| c.0)
        .sum();
    if e.integral <= 1.0 + MASS_TOLERANCE && e.missing <= ZERO_EXPECTED {
        zero += h.missing;
    }
    Statistic {
        chi2: pe.chi2,
        dof: pe.dof,
        p: (valid && pe.dof >= 1).then(|| chi2_sf(pe.chi2, pe.dof as f64)),
        pooled: pe.pooled_cells,
        zero_cell_samples: zero,
    }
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

/// Bins whose samples say the integral missed a narrow peak (at least 5 samples, under a
/// quarter of them expected): (direction, bin).
fn suspicious_bins(hs: &[Histogram], est: &[Vec<Estimate>], n: f64) -> Vec<(usize, usize)> {
    let mut v = vec![];
    for (d, (h, e)) in hs.iter().zip(est).enumerate() {
        for (k, (&o, e)) in h.counts.iter().zip(e).enumerate() {
            let x = e.value[0] * n;
            if o >= 5.0 && (x.is_nan() || x < o / 4.0) {
                v.push((d, k));
            }
        }
    }
    v
}

/// The expected counts of every direction, with the suspicious bins re-integrated on 4x and
/// then 16x finer grids: (estimates per direction, bins re-integrated per direction).
fn expected_counts(
    b: &dyn Bsdf,
    dirs: &[DVec3],
    hs: &[Histogram],
    r: &Run,
) -> (Vec<Vec<Estimate>>, Vec<usize>) {
    let n = r.samples as f64;
    let mut est = bin_integrals(b, dirs, r.bins, r.grid, n);
    let mut refined = vec![0; dirs.len()];
    let floor = eval_floor(r.bins.count());
    let mut g = r.grid;
    for _ in 0..2 {
        g = (g * 4).min(MAX_GRID);
        let redo = suspicious_bins(hs, &est, n);
        if redo.is_empty() {
            break;
        }
        let tol = bin_tolerance(g, n, floor);
        let integrals: Vec<Integral> = redo
            .iter()
            .map(|&(_, k)| {
                let (x, y) = r.bins.bounds(k);
                Integral { x, y, tol }
            })
            .collect();
        let again = pdf_integrals(b, &integrals, &|i| dirs[redo[i].0]);
        for (&(d, k), e) in redo.iter().zip(again) {
            est[d][k] = e;
            refined[d] += 1;
        }
    }
    (est, refined)
}

/// Run the test for a set of trials (index, out direction): histograms, expected counts,
/// statistics, and the re-run of the suspect trials at level `alpha`. Each trial comes with
/// its observed counts.
fn run_trials(
    b: &dyn Bsdf,
    trials: &[(usize, DVec3)],
    r: &Run,
    alpha: f64,
) -> Vec<(Trial, Vec<f64>)> {
    let dirs: Vec<DVec3> = trials.iter().map(|t| t.1).collect();
    let hist = |list: &[(usize, DVec3)], tag: u64| {
        histograms(b, list, r.samples, r.bins, r.include_zero, r.seed, tag)
    };
    let hs = hist(trials, tag::SAMPLE);
    let (est, refined) = expected_counts(b, &dirs, &hs, r);
    let n = r.samples as f64;
    let expected: Vec<Expected> = est.iter().map(|e| Expected::new(e, n)).collect();
    let stats: Vec<Statistic> = hs
        .iter()
        .zip(&expected)
        .map(|(h, e)| statistic(h, e))
        .collect();
    // Suspects: re-run on fresh samples (the CONFIRM streams), all at once.
    let suspect: Vec<usize> = (0..trials.len())
        .filter(|&t| stats[t].p.is_some_and(|p| p < alpha))
        .collect();
    let again = hist(
        &suspect.iter().map(|&t| trials[t]).collect::<Vec<_>>(),
        tag::SAMPLE | tag::CONFIRM,
    );
    let mut p_confirm = vec![None; trials.len()];
    for (&t, h) in suspect.iter().zip(&again) {
        p_confirm[t] = statistic(h, &expected[t]).p;
    }
    let mut out = vec![];
    for (t, ((h, e), st)) in hs.into_iter().zip(expected).zip(stats).enumerate() {
        let first = st.p.is_some_and(|p| p < alpha);
        let verdict = Stage::of(first, || p_confirm[t].is_none_or(|p| p < alpha));
        let trial = Trial {
            out: trials[t].1,
            expected: e,
            stat: st,
            p_confirm: p_confirm[t],
            verdict,
            invalid: h.invalid,
            missing: h.missing,
            refined_bins: refined[t],
        };
        out.push((trial, h.counts));
    }
    out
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
