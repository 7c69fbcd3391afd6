//! The chi-square goodness-of-fit test of a sampler against its density, in the shape of
//! Mitsuba 3's `mitsuba.chi2.ChiSquareTest(domain, sample_func, pdf_func, ...)` (and pbrt-v4's
//! `ChiSquareTest`): one engine for `bbm check sample` and for the model tests, which are
//! adapters over it.
//!
//! * A [`Domain`] splits a parameter rectangle into cells and maps its points to directions
//!   (with the Jacobian); [`SphericalDomain`] is θ x φ over the whole sphere.
//! * The sample function draws the directions of one work unit of one test ([`Batch`]); the
//!   histogram ([`tabulate`]) holds one count per cell plus the draws not histogrammed
//!   ([`Draw::Missing`]: no sample, or a zero density) and the invalid ones.
//! * The pdf function gives densities at directions; the expected count of a cell is the
//!   sample count times its integral over the cell, by deterministic adaptive cubature
//!   ([`crate::math::cubature`]) to 0.01 expected samples; cells where many samples land
//!   but little is expected are integrated again on finer grids (a peak narrower than the
//!   first grid) ([`expected_counts`]).
//! * One extra cell holds the draws not histogrammed, expecting n (1 − ∫pdf): a density
//!   scaled by a constant fails even where its shape is right.
//! * Cells expecting fewer than [`MIN_EXPECTED`] are pooled in ascending order (Pearson's
//!   statistic, [`crate::math::stats::pearson`]); dof = cells − 1; p = Q(dof/2, χ²/2).
//! * [`ChiSquareTest::run`]: a test with p < α₁ = 1 − (1 − α)^(1/tests) (Šidák) is suspect
//!   and is run again on fresh samples (same expected counts); it is rejected only when the
//!   re-run also has p < α₁.

use crate::math::cubature::{integrate, Estimate, Integral, Point, Tolerance, POINTS};
use crate::math::stats::{chi2_sf, pearson, sidak};
use crate::math::{spherical, DVec3};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Expected count at or below which a cell counts as empty.
pub const ZERO_EXPECTED: f64 = 1e-8;
/// Samples tolerated in empty cells, as a fraction of all samples.
pub const ZERO_TOLERANCE: f64 = 1e-5;
/// Tolerated excess of ∫pdf over 1 (beyond the integration error estimate).
pub const MASS_TOLERANCE: f64 = 1e-4;
/// Minimum expected count per cell before pooling.
pub const MIN_EXPECTED: f64 = 5.0;
/// The largest initial cubature grid of a cell (also for the finer re-integrations).
pub const MAX_GRID: usize = 1024;
/// pdf evaluations a cell may use at least, spread over the domain: 100,000 per cell for 200
/// cells, the same total over more.
pub const DOMAIN_EVAL_FLOOR: usize = 100_000 * 200;

/// The cells of a test and the map from their parameter rectangles to directions.
pub trait Domain: Sync {
    fn cells(&self) -> usize;
    /// The cell of a (finite) direction.
    fn cell_of(&self, d: DVec3) -> usize;
    /// (x range, y range) of cell `k` in parameter space.
    fn bounds(&self, k: usize) -> ([f64; 2], [f64; 2]);
    /// The directions of parameter points into `dirs` and their Jacobians (solid angle per
    /// parameter area) into `jacobians` (both cleared first).
    fn map(&self, pts: &[Point], dirs: &mut Vec<DVec3>, jacobians: &mut Vec<f64>);
}

/// θ x φ cells over the sphere (θ ∈ [0, π], φ ∈ [0, 2π)), θ-major; parameters (θ, φ).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SphericalDomain {
    pub theta: usize,
    pub phi: usize,
}

impl SphericalDomain {
    pub fn count(&self) -> usize {
        self.theta * self.phi
    }
    /// Cell index of a direction (θ-major: t·phi + p).
    #[inline]
    pub fn of(&self, d: DVec3) -> usize {
        let t = ((spherical::theta(d) / PI * self.theta as f64) as usize).min(self.theta - 1);
        let p = ((spherical::phi(d) / (2.0 * PI) * self.phi as f64) as usize).min(self.phi - 1);
        t * self.phi + p
    }
    /// (θ range, φ range) of cell `k`.
    pub fn bounds(&self, k: usize) -> ([f64; 2], [f64; 2]) {
        let (t, p) = ((k / self.phi) as f64, (k % self.phi) as f64);
        let (dt, dp) = (PI / self.theta as f64, 2.0 * PI / self.phi as f64);
        ([t * dt, (t + 1.0) * dt], [p * dp, (p + 1.0) * dp])
    }
    /// The cells of the lower hemisphere start here (exactly so for an even θ count).
    pub fn first_below(&self) -> usize {
        self.theta.div_ceil(2) * self.phi
    }
}

impl Domain for SphericalDomain {
    fn cells(&self) -> usize {
        self.count()
    }
    fn cell_of(&self, d: DVec3) -> usize {
        self.of(d)
    }
    fn bounds(&self, k: usize) -> ([f64; 2], [f64; 2]) {
        SphericalDomain::bounds(self, k)
    }
    fn map(&self, pts: &[Point], dirs: &mut Vec<DVec3>, jacobians: &mut Vec<f64>) {
        dirs.clear();
        jacobians.clear();
        let mut d = Directions::default();
        for p in pts {
            let (v, sin) = d.of(p);
            dirs.push(v);
            jacobians.push(sin);
        }
    }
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

/// One draw of the sample function.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Draw {
    /// A direction to histogram.
    At(DVec3),
    /// Not histogrammed: no sample, or a zero density.
    Missing,
    /// A non-finite direction or a NaN density.
    Invalid,
}

/// What the sample function is asked for: the `len` draws of work unit `unit` of test
/// `test`; `fresh` for the re-run of a suspect test (samples independent of the first run's).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Batch {
    pub test: usize,
    pub unit: usize,
    pub len: usize,
    pub fresh: bool,
}

/// The sample function: the draws of a batch, pushed onto the (empty) vector.
pub type SampleFn<'a> = dyn Fn(Batch, &mut Vec<Draw>) + Sync + 'a;
/// The pdf function: `out[i]` (zeroed) = density of test `tests[i]` at `dirs[i]`.
pub type PdfFn<'a> = dyn Fn(&[usize], &[DVec3], &mut [f64]) + Sync + 'a;

/// The vectors the engine fills per call, kept per thread (fresh vectors fault in megabytes
/// of memory per call). A call nested in another on the same thread gets fresh ones.
#[derive(Default)]
struct Buffers {
    draws: Vec<Draw>,
    dirs: Vec<DVec3>,
    jacobians: Vec<f64>,
    tests: Vec<usize>,
    pdf: Vec<f64>,
}

thread_local! {
    static BUFFERS: std::cell::Cell<Option<Box<Buffers>>> = const { std::cell::Cell::new(None) };
}

fn with_buffers<R>(job: impl FnOnce(&mut Buffers) -> R) -> R {
    let mut b = BUFFERS.take().unwrap_or_default();
    let r = job(&mut b);
    BUFFERS.set(Some(b));
    r
}

/// Observed counts of one test.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Histogram {
    pub counts: Vec<f64>,
    /// Draws not histogrammed: no sample, or zero pdf.
    pub missing: f64,
    /// Draws with a non-finite direction or a NaN pdf.
    pub invalid: f64,
}

const MISSING: u32 = u32::MAX;
const INVALID: u32 = u32::MAX - 1;

fn code(d: &Draw, domain: &dyn Domain) -> u32 {
    match d {
        Draw::At(v) => domain.cell_of(*v) as u32,
        Draw::Missing => MISSING,
        Draw::Invalid => INVALID,
    }
}

/// Histograms of `samples` draws for each test of `tests`, in work units of `unit` draws:
/// units of every test in parallel, counts merged in unit order (only a few units wait at a
/// time, so memory does not grow with the sample count).
pub fn tabulate(
    domain: &dyn Domain,
    tests: &[usize],
    samples: usize,
    unit: usize,
    fresh: bool,
    sample: &SampleFn,
) -> Vec<Histogram> {
    let per = samples.div_ceil(unit);
    let empty = Histogram {
        counts: vec![0.0; domain.cells()],
        ..Histogram::default()
    };
    let mut out = vec![empty; tests.len()];
    let job = |k: usize| {
        let (t, u) = (k / per, k % per);
        let len = ((u + 1) * unit).min(samples) - u * unit;
        let batch = Batch {
            test: tests[t],
            unit: u,
            len,
            fresh,
        };
        with_buffers(|b| {
            b.draws.clear();
            sample(batch, &mut b.draws);
            b.draws
                .iter()
                .map(|d| code(d, domain))
                .collect::<Vec<u32>>()
        })
    };
    let count = tests.len() * per;
    let block = 32 * rayon::current_num_threads().clamp(1, 64);
    for start in (0..count).step_by(block.max(1)) {
        let end = (start + block).min(count);
        let codes: Vec<Vec<u32>> = (start..end).into_par_iter().map(job).collect();
        for (k, codes) in (start..end).zip(codes) {
            let h = &mut out[k / per];
            for c in codes {
                match c {
                    MISSING => h.missing += 1.0,
                    INVALID => h.invalid += 1.0,
                    c => h.counts[c as usize] += 1.0,
                }
            }
        }
    }
    out
}

/// The cubature settings of one cell: initial `grid`, absolute tolerance 0.01 expected
/// samples (of `n`), relative 1e-7, and a budget of 16 initial grids (at least `floor`
/// evaluations).
fn cell_tolerance(grid: usize, n: f64, floor: usize) -> Tolerance {
    Tolerance {
        grid,
        abs: 0.01 / n,
        rel: 1e-7,
        max_evals: (grid * grid * POINTS * 16).max(floor),
    }
}

/// The evaluation floor per cell for a number of cells ([`DOMAIN_EVAL_FLOOR`] in all).
fn eval_floor(cells: usize) -> usize {
    (DOMAIN_EVAL_FLOOR / cells.max(1)).max(POINTS)
}

/// ∫ pdf over cells (test, cell) of `domain`, to the tolerance `tol`. One pdf call per batch
/// of cubature points.
fn integrate_cells(
    domain: &dyn Domain,
    cells: &[(usize, usize)],
    tol: Tolerance,
    pdf: &PdfFn,
) -> Vec<Estimate> {
    let integrals: Vec<Integral> = cells
        .iter()
        .map(|&(_, k)| {
            let (x, y) = domain.bounds(k);
            Integral { x, y, tol }
        })
        .collect();
    let f = |pts: &[Point], out: &mut [[f64; 1]]| {
        with_buffers(|b| {
            domain.map(pts, &mut b.dirs, &mut b.jacobians);
            b.tests.clear();
            b.tests.extend(pts.iter().map(|p| cells[p.integral].0));
            b.pdf.clear();
            b.pdf.resize(pts.len(), 0.0);
            pdf(&b.tests, &b.dirs, &mut b.pdf);
            for ((o, v), j) in out.iter_mut().zip(&b.pdf).zip(&b.jacobians) {
                o[0] = v * j;
            }
        })
    };
    integrate(&integrals, &f)
}

/// The integral of the pdf over every cell of tests 0..tests: `result[test][cell]`, from a
/// `grid` x `grid` start to 0.01 of `n` expected samples.
pub fn cell_integrals(
    domain: &dyn Domain,
    tests: usize,
    grid: usize,
    n: f64,
    pdf: &PdfFn,
) -> Vec<Vec<Estimate>> {
    let nc = domain.cells();
    let tol = cell_tolerance(grid, n, eval_floor(nc));
    let cells: Vec<(usize, usize)> = (0..tests * nc).map(|k| (k / nc, k % nc)).collect();
    let est = integrate_cells(domain, &cells, tol, pdf);
    est.chunks(nc.max(1)).map(|c| c.to_vec()).collect()
}

/// Cells whose samples say the integral missed a narrow peak (at least 5 samples, under a
/// quarter of them expected): (test, cell).
fn suspicious_cells(hs: &[Histogram], est: &[Vec<Estimate>], n: f64) -> Vec<(usize, usize)> {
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

/// The cell integrals of every test of `hs` (`n` samples each), with the suspicious cells
/// integrated again on 4x and then 16x finer grids: (estimates per test, cells integrated
/// again per test).
pub fn expected_counts(
    domain: &dyn Domain,
    hs: &[Histogram],
    grid: usize,
    n: f64,
    pdf: &PdfFn,
) -> (Vec<Vec<Estimate>>, Vec<usize>) {
    let mut est = cell_integrals(domain, hs.len(), grid, n, pdf);
    let mut refined = vec![0; hs.len()];
    let floor = eval_floor(domain.cells());
    let mut g = grid;
    for _ in 0..2 {
        g = (g * 4).min(MAX_GRID);
        let redo = suspicious_cells(hs, &est, n);
        if redo.is_empty() {
            break;
        }
        let again = integrate_cells(domain, &redo, cell_tolerance(g, n, floor), pdf);
        for (&(d, k), e) in redo.iter().zip(again) {
            est[d][k] = e;
            refined[d] += 1;
        }
    }
    (est, refined)
}

/// The expected counts of one test: per cell, the not-histogrammed cell, ∫pdf.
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
    // Samples in empty histogram cells; the not-histogrammed cell counts only when the pdf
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

/// The result of one test of a [`ChiSquareTest::run`].
#[derive(Clone, Debug)]
pub struct TestResult {
    pub histogram: Histogram,
    pub expected: Expected,
    pub stat: Statistic,
    /// The p-value of the re-run on fresh samples (suspect tests only).
    pub p_confirm: Option<f64>,
    /// p below the per-test level in the first run.
    pub suspect: bool,
    /// Suspect, and the re-run is below the level too (or has no p-value): rejected.
    pub confirmed: bool,
    /// Cells integrated again on finer grids.
    pub refined_cells: usize,
}

impl TestResult {
    /// Samples in empty cells, or invalid: more than a tolerance of them fails a sampler.
    pub fn stray_samples(&self) -> f64 {
        self.stat.zero_cell_samples + self.histogram.invalid
    }
}

/// A chi-square test of a sample function against a pdf function over a domain.
pub struct ChiSquareTest<'a> {
    pub domain: &'a dyn Domain,
    pub sample: &'a SampleFn<'a>,
    pub pdf: &'a PdfFn<'a>,
    /// Draws per test.
    pub sample_count: usize,
    /// Draws per call of the sample function.
    pub unit: usize,
    /// Initial cubature grid of a cell.
    pub grid: usize,
}

impl ChiSquareTest<'_> {
    /// The per-test level of `test_count` tests at overall level `significance` (Šidák).
    pub fn level(significance: f64, test_count: usize) -> f64 {
        sidak(significance, test_count)
    }

    /// Run tests 0..tests at the per-test level `alpha` ([`ChiSquareTest::level`]):
    /// histograms, expected counts, statistics, and the re-run of the suspect tests.
    pub fn run(&self, tests: usize, alpha: f64) -> Vec<TestResult> {
        let ids: Vec<usize> = (0..tests).collect();
        let hist = |ids: &[usize], fresh| {
            tabulate(
                self.domain,
                ids,
                self.sample_count,
                self.unit,
                fresh,
                self.sample,
            )
        };
        let hs = hist(&ids, false);
        let n = self.sample_count as f64;
        let (est, refined) = expected_counts(self.domain, &hs, self.grid, n, self.pdf);
        let expected: Vec<Expected> = est.iter().map(|e| Expected::new(e, n)).collect();
        let stats: Vec<Statistic> = hs
            .iter()
            .zip(&expected)
            .map(|(h, e)| statistic(h, e))
            .collect();
        let below = |p: Option<f64>| p.is_some_and(|p| p < alpha);
        // Suspects: re-run on fresh samples, all at once.
        let suspect: Vec<usize> = ids.iter().copied().filter(|&t| below(stats[t].p)).collect();
        let mut p_confirm = vec![None; tests];
        for (&t, h) in suspect.iter().zip(hist(&suspect, true)) {
            p_confirm[t] = statistic(&h, &expected[t]).p;
        }
        let parts = hs.into_iter().zip(expected).zip(stats).zip(refined);
        parts
            .zip(p_confirm)
            .map(
                |((((histogram, expected), stat), refined_cells), p_confirm)| {
                    let suspect = below(stat.p);
                    TestResult {
                        confirmed: suspect && p_confirm.is_none_or(|p| p < alpha),
                        histogram,
                        expected,
                        stat,
                        p_confirm,
                        suspect,
                        refined_cells,
                    }
                },
            )
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::warp;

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
        let nan = Point {
            integral: 0,
            x: f64::NAN,
            y: 0.0,
        };
        assert!(d.of(&nan).0.is_nan());
    }

    /// A test of `warp` drawn against `pdf` (one test, 100,000 draws, 10 x 20 cells).
    fn run(warp: fn([f64; 2]) -> DVec3, pdf: fn(DVec3) -> f64) -> TestResult {
        use rand::{Rng, SeedableRng};
        let sample = |b: Batch, out: &mut Vec<Draw>| {
            let seed = (b.unit as u64) << 1 | u64::from(b.fresh);
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
            out.extend((0..b.len).map(|_| Draw::At(warp([rng.gen(), rng.gen()]))));
        };
        let pdf = |_: &[usize], d: &[DVec3], out: &mut [f64]| {
            for (o, &d) in out.iter_mut().zip(d) {
                *o = pdf(d);
            }
        };
        let domain = SphericalDomain { theta: 10, phi: 20 };
        let test = ChiSquareTest {
            domain: &domain,
            sample: &sample,
            pdf: &pdf,
            sample_count: 100_000,
            unit: 1 << 14,
            grid: 4,
        };
        test.run(1, ChiSquareTest::level(0.01, 1)).remove(0)
    }

    #[test]
    fn a_sampler_passes_against_its_density_and_fails_against_another() {
        let good = run(warp::cosine_hemisphere, warp::cosine_hemisphere_pdf);
        assert!(!good.confirmed && good.stray_samples() == 0.0, "{good:?}");
        assert!((good.expected.integral - 1.0).abs() < 1e-6);
        let bad = run(warp::uniform_hemisphere, warp::cosine_hemisphere_pdf);
        assert!(bad.suspect && bad.confirmed, "{:?}", bad.stat);
        // A density of half the mass: the not-histogrammed cell expects half the samples.
        let hemisphere = |d: DVec3| f64::from(u8::from(d.z > 0.0)) * warp::UNIFORM_HEMISPHERE_PDF;
        let half = run(warp::uniform_sphere, hemisphere);
        assert!(half.stray_samples() > 40_000.0, "{half:?}");
    }
}
