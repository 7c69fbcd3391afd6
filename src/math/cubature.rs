//! Deterministic adaptive cubature of many integrals at once, with batched integrand calls:
//! the degree-7 Genz–Malik rule with its embedded degree-5 rule for the error estimate (A. C.
//! Genz, A. A. Malik 1980, "An adaptive algorithm for numerical integration over an
//! n-dimensional rectangular region", J. Comput. Appl. Math. 6(4)), globally adaptive as in
//! Berntsen, Espelid & Genz 1991 (`hcubature`): the region with the largest error estimate is
//! halved along its axis of largest fourth difference.
//!
//! The checks integrate hundreds of bins (per trial, per out direction) and the model may be
//! costly per call (a Python BSDF), so the integrand is asked for all the points of a round at
//! once, across every integral: first every initial grid, then rounds in which each integral
//! not yet within its tolerance splits the smallest set of its largest-error regions whose
//! removal would bring its error estimate within tolerance (Gladwell's vectorised rule, as in
//! S. G. Johnson's `cubature`). An integral's result is the sum over its final regions and its
//! error estimate the sum of their |degree-7 − degree-5| differences, exactly as for the
//! one-region-at-a-time algorithm; only the order of refinement differs. Everything is in a
//! fixed order (ties broken by position), so results do not depend on the thread count.

use rayon::prelude::*;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Evaluations of one rule application.
pub const POINTS: usize = 17;
/// Integrand points per call. Calls run in parallel; a model that pays a fixed price per call
/// pays it per this many points.
pub const CALL_POINTS: usize = 1 << 17;
/// Regions kept in memory at once in the worst case (every integral using its whole budget):
/// integrals are refined together in groups that fit (about 60 to 90 bytes a region).
pub const REGION_BUDGET: usize = 1 << 22;

/// A round splits the regions whose error is at least this fraction of the largest one's.
pub const SPLIT_RATIO: f64 = 0.5;

/// Integration settings of one integral.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Initial uniform grid: `grid` x `grid` regions.
    pub grid: usize,
    pub abs: f64,
    pub rel: f64,
    /// Evaluation budget (the initial grid is always evaluated).
    pub max_evals: usize,
}

/// One integral: ∫∫ over [x0, x1] x [y0, y1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Integral {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub tol: Tolerance,
}

/// A point the integrand is asked for: the index of its integral and its coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub integral: usize,
    pub x: f64,
    pub y: f64,
}

/// An integral estimate of a `C`-channel integrand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate<const C: usize = 1> {
    pub value: [f64; C],
    /// Estimated absolute error (|degree-7 − degree-5| summed over the final regions).
    pub error: [f64; C],
    /// Integrand evaluations used.
    pub evals: usize,
    /// Whether the tolerance was met within the evaluation budget.
    pub converged: bool,
}

impl<const C: usize> Estimate<C> {
    fn nan(evals: usize) -> Self {
        Estimate {
            value: [f64::NAN; C],
            error: [f64::NAN; C],
            evals,
            converged: false,
        }
    }
}

const L2: f64 = 0.358_568_582_800_318_1; // sqrt(9/70)
const L3: f64 = 0.948_683_298_050_513_8; // sqrt(9/10)
const L5: f64 = 0.688_247_201_611_685_3; // sqrt(9/19)
                                         // Degree-7 weights for n = 2 (sum of weights times point counts = 1).
const W1: f64 = -3816.0 / 19683.0;
const W2: f64 = 980.0 / 6561.0;
const W3: f64 = 1020.0 / 19683.0;
const W4: f64 = 200.0 / 19683.0;
const W5: f64 = 6859.0 / 19683.0 / 4.0;
// Embedded degree-5 weights.
const V1: f64 = -971.0 / 729.0;
const V2: f64 = 245.0 / 486.0;
const V3: f64 = 65.0 / 1458.0;
const V4: f64 = 25.0 / 729.0;

/// A region (centre c, half-widths h) with its rule results.
#[derive(Clone, Copy, Debug)]
struct Region<const C: usize> {
    c: [f64; 2],
    h: [f64; 2],
    value: [f64; C],
    error: [f64; C],
    split: u8,
}

impl<const C: usize> Region<C> {
    /// The key that orders regions for refinement: the largest channel error.
    fn priority(&self) -> f64 {
        self.error.iter().copied().fold(0.0, f64::max)
    }
    fn is_nan(&self) -> bool {
        self.error.iter().any(|e| e.is_nan())
    }
}

impl<const C: usize> PartialEq for Region<C> {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl<const C: usize> Eq for Region<C> {}
impl<const C: usize> PartialOrd for Region<C> {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl<const C: usize> Ord for Region<C> {
    fn cmp(&self, o: &Self) -> Ordering {
        self.priority()
            .total_cmp(&o.priority())
            .then(o.c[0].total_cmp(&self.c[0]))
            .then(o.c[1].total_cmp(&self.c[1]))
    }
}

/// The 17 rule points of a region of integral `k`, in the order [`rule`] reads them.
fn rule_points(k: usize, c: [f64; 2], h: [f64; 2], out: &mut Vec<Point>) {
    let mut push = |x: f64, y: f64| out.push(Point { integral: k, x, y });
    push(c[0], c[1]);
    for i in 0..2 {
        for l in [L2, -L2, L3, -L3] {
            let mut p = c;
            p[i] += l * h[i];
            push(p[0], p[1]);
        }
    }
    for l in [L3, L5] {
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                push(c[0] + sx * l * h[0], c[1] + sy * l * h[1]);
            }
        }
    }
}

thread_local! {
    /// The points of an integrand call, reused by the next call on the thread (a call is
    /// megabytes; fresh memory per call costs page faults).
    static POINT_BUFFER: std::cell::Cell<Vec<Point>> = const { std::cell::Cell::new(Vec::new()) };
}

/// The rule of one region from its 17 values (in [`rule_points`] order).
fn rule<const C: usize>(c: [f64; 2], h: [f64; 2], f: &[[f64; C]]) -> Region<C> {
    let vol = 4.0 * h[0] * h[1];
    let mut value = [0.0; C];
    let mut error = [0.0; C];
    let mut d = [0.0; 2];
    for ch in 0..C {
        let f0 = f[0][ch];
        let (mut s2, mut s3) = (0.0, 0.0);
        for (i, di) in d.iter_mut().enumerate() {
            let [a, b, a3, b3] = [1, 2, 3, 4].map(|k| f[4 * i + k][ch]);
            s2 += a + b;
            s3 += a3 + b3;
            // The fourth differences of every channel vote for the split axis.
            *di += (a + b - 2.0 * f0 - (a3 + b3 - 2.0 * f0) / 7.0).abs();
        }
        let s4: f64 = f[9..13].iter().map(|v| v[ch]).sum();
        let s5: f64 = f[13..17].iter().map(|v| v[ch]).sum();
        let i7 = vol * (W1 * f0 + W2 * s2 + W3 * s3 + W4 * s4 + W5 * s5);
        let i5 = vol * (V1 * f0 + V2 * s2 + V3 * s3 + V4 * s4);
        value[ch] = i7;
        error[ch] = if i7.is_finite() && i5.is_finite() {
            (i7 - i5).abs()
        } else {
            f64::NAN
        };
    }
    // Split the axis of the larger fourth difference; on a tie the wider one.
    let split = if (d[0] - d[1]).abs() <= 1e-12 * (d[0] + d[1]) {
        u8::from(h[1] > h[0])
    } else {
        u8::from(d[1] > d[0])
    };
    Region {
        c,
        h,
        value,
        error,
        split,
    }
}

/// A region to evaluate: (integral, centre, half-widths).
type Job = (usize, [f64; 2], [f64; 2]);

/// Apply the rule to every job, calling `f` with at most [`CALL_POINTS`] points at a time
/// (calls in parallel, results in job order).
fn apply_rules<const C: usize, F>(jobs: &[Job], f: &F) -> Vec<Region<C>>
where
    F: Fn(&[Point], &mut [[f64; C]]) + Sync,
{
    jobs.par_chunks(CALL_POINTS / POINTS)
        .flat_map_iter(|part| {
            let mut points = POINT_BUFFER.take();
            points.clear();
            for &(k, c, h) in part {
                rule_points(k, c, h, &mut points);
            }
            let mut values = vec![[0.0; C]; points.len()];
            f(&points, &mut values);
            POINT_BUFFER.set(points);
            part.iter()
                .zip(values.chunks_exact(POINTS))
                .map(|(&(_, c, h), v)| rule(c, h, v))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// An integral being refined.
struct Active<const C: usize> {
    index: usize,
    heap: BinaryHeap<Region<C>>,
    evals: usize,
}

impl<const C: usize> Active<C> {
    fn sums(&self) -> ([f64; C], [f64; C]) {
        let mut v = [0.0; C];
        let mut e = [0.0; C];
        for r in &self.heap {
            for ch in 0..C {
                v[ch] += r.value[ch];
                e[ch] += r.error[ch];
            }
        }
        (v, e)
    }

    /// Per channel max(abs, rel·|value|).
    fn tolerance(tol: &Tolerance, value: &[f64; C]) -> [f64; C] {
        value.map(|v| tol.abs.max(tol.rel * v.abs()))
    }

    /// The regions to split this round (Gladwell): the largest-error regions, until the error
    /// left in the others is within tolerance or the budget is spent. Empty when done.
    fn pop_round(&mut self, tol: &Tolerance) -> Vec<Region<C>> {
        let (value, mut left) = self.sums();
        let target = Self::tolerance(tol, &value);
        let mut popped: Vec<Region<C>> = vec![];
        while left.iter().zip(&target).any(|(e, t)| e > t)
            && self.evals + 2 * POINTS * (popped.len() + 1) <= tol.max_evals
        {
            // Only regions close to the largest: a tight budget goes where the error is.
            let floor = popped.first().map_or(0.0, |r| r.priority() * SPLIT_RATIO);
            match self.heap.peek() {
                Some(r) if r.priority() >= floor => {}
                _ => break,
            }
            let Some(r) = self.heap.pop() else { break };
            for (l, e) in left.iter_mut().zip(&r.error) {
                *l -= e;
            }
            popped.push(r);
        }
        self.evals += 2 * POINTS * popped.len();
        popped
    }

    fn finish(&self, tol: &Tolerance) -> Estimate<C> {
        let (value, error) = self.sums();
        let target = Self::tolerance(tol, &value);
        Estimate {
            value,
            error,
            evals: self.evals,
            converged: error.iter().zip(&target).all(|(e, t)| e <= t),
        }
    }
}

/// The two halves of a region along its split axis.
fn halves<const C: usize>(index: usize, r: &Region<C>) -> [Job; 2] {
    let s = r.split as usize;
    let mut h = r.h;
    h[s] *= 0.5;
    let (mut c1, mut c2) = (r.c, r.c);
    c1[s] -= h[s];
    c2[s] += h[s];
    [(index, c1, h), (index, c2, h)]
}

/// The worst-case number of regions an integral holds (its whole budget spent).
fn worst_regions(t: &Tolerance) -> usize {
    let g = t.grid.max(1);
    g * g + t.max_evals / (2 * POINTS) + 1
}

/// Integrate every integral; `f(points, values)` fills one `C`-channel value per point.
/// A non-finite integrand value gives NaN for that integral.
pub fn integrate<const C: usize, F>(integrals: &[Integral], f: &F) -> Vec<Estimate<C>>
where
    F: Fn(&[Point], &mut [[f64; C]]) + Sync,
{
    let mut out = Vec::with_capacity(integrals.len());
    let mut start = 0;
    while start < integrals.len() {
        // A group of integrals whose worst-case regions fit the budget (at least one).
        let mut end = start + 1;
        let mut regions = worst_regions(&integrals[start].tol);
        while end < integrals.len() {
            regions += worst_regions(&integrals[end].tol);
            if regions > REGION_BUDGET {
                break;
            }
            end += 1;
        }
        out.extend(integrate_group(&integrals[start..end], start, f));
        start = end;
    }
    out
}

/// The initial regions of an integral.
fn initial_jobs(index: usize, ig: &Integral, jobs: &mut Vec<Job>) {
    let g = ig.tol.grid.max(1);
    let h = [
        (ig.x[1] - ig.x[0]) / (2 * g) as f64,
        (ig.y[1] - ig.y[0]) / (2 * g) as f64,
    ];
    for i in 0..g {
        for j in 0..g {
            let c = [
                ig.x[0] + (2 * i + 1) as f64 * h[0],
                ig.y[0] + (2 * j + 1) as f64 * h[1],
            ];
            jobs.push((index, c, h));
        }
    }
}

fn integrate_group<const C: usize, F>(
    integrals: &[Integral],
    offset: usize,
    f: &F,
) -> Vec<Estimate<C>>
where
    F: Fn(&[Point], &mut [[f64; C]]) + Sync,
{
    let mut result: Vec<Option<Estimate<C>>> = vec![None; integrals.len()];
    let mut active: Vec<Active<C>> = integrals
        .iter()
        .enumerate()
        .map(|(k, ig)| {
            let cells = ig.tol.grid.max(1).pow(2);
            Active {
                index: k,
                heap: BinaryHeap::with_capacity(cells),
                evals: cells * POINTS,
            }
        })
        .collect();
    let mut jobs = vec![];
    for (k, ig) in integrals.iter().enumerate() {
        initial_jobs(offset + k, ig, &mut jobs);
    }
    // Rounds: evaluate every pending region of the group at once, then let each integral
    // that is not done pick the regions it splits next.
    while !jobs.is_empty() {
        let mut fresh = apply_rules(&jobs, f);
        file_sorted(&mut active, &jobs, &mut fresh, offset, &mut result);
        jobs.clear();
        for a in active.iter_mut() {
            let tol = &integrals[a.index].tol;
            let popped = a.pop_round(tol);
            if popped.is_empty() {
                result[a.index] = Some(a.finish(tol));
            }
            for r in &popped {
                jobs.extend(halves(offset + a.index, r));
            }
        }
        active.retain(|a| result[a.index].is_none());
    }
    result
        .into_iter()
        .map(|e| e.expect("every integral finishes"))
        .collect()
}

/// File the regions of a refinement round into their integrals' heaps (`active` sorted by
/// index); an integral that meets a NaN is finished with a NaN estimate.
fn file_sorted<const C: usize>(
    active: &mut Vec<Active<C>>,
    jobs: &[Job],
    fresh: &mut Vec<Region<C>>,
    offset: usize,
    result: &mut [Option<Estimate<C>>],
) {
    for ((index, ..), r) in jobs.iter().zip(fresh.drain(..)) {
        let k = index - offset;
        if let Ok(pos) = active.binary_search_by_key(&k, |a| a.index) {
            if r.is_nan() {
                result[k] = Some(Estimate::nan(active[pos].evals));
            } else {
                active[pos].heap.push(r);
            }
        }
    }
    active.retain(|a| result[a.index].is_none());
}

/// ∫∫ f(x, y) dx dy over [x0, x1] x [y0, y1] for a scalar `f` (one integral).
pub fn integrate_2d<F: Fn(f64, f64) -> f64 + Sync>(
    f: F,
    x: [f64; 2],
    y: [f64; 2],
    tol: Tolerance,
) -> Estimate {
    let batch = |p: &[Point], out: &mut [[f64; 1]]| {
        for (o, p) in out.iter_mut().zip(p) {
            o[0] = f(p.x, p.y);
        }
    };
    integrate(&[Integral { x, y, tol }], &batch)[0]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;
    use std::sync::atomic::{AtomicUsize, Ordering};

    const TOL: Tolerance = Tolerance {
        grid: 1,
        abs: 1e-12,
        rel: 1e-12,
        max_evals: 2_000_000,
    };

    #[test]
    fn rule_is_exact_for_degree_seven_polynomials() {
        let f = |x: f64, y: f64| x.powi(7) + x.powi(4) * y.powi(2) + 3.0 * y.powi(6) + x * y + 1.0;
        let e = integrate_2d(
            f,
            [0.0, 1.0],
            [0.0, 2.0],
            Tolerance {
                max_evals: POINTS,
                ..TOL
            },
        );
        // ∫0^1∫0^2: x^7 -> 2/8, x^4 y^2 -> (1/5)(8/3), 3y^6 -> 3·128/7, xy -> (1/2)·2, 1 -> 2.
        let exact = 0.25 + 8.0 / 15.0 + 384.0 / 7.0 + 1.0 + 2.0;
        assert!((e.value[0] - exact).abs() < 1e-12 * exact, "{:?}", e.value);
    }

    #[test]
    fn hemisphere_cosine_density_integrates_to_one() {
        // ∫ cosθ/π sinθ dθ dφ over the upper hemisphere.
        let e = integrate_2d(
            |t: f64, _p: f64| t.cos() * t.sin() / PI,
            [0.0, PI / 2.0],
            [0.0, 2.0 * PI],
            TOL,
        );
        assert!(e.converged && (e.value[0] - 1.0).abs() < 1e-11, "{e:?}");
    }

    fn gaussian(x: f64, y: f64) -> f64 {
        let s = 0.01;
        let (dx, dy) = (x - 0.3137, y - 0.5711);
        (-(dx * dx + dy * dy) / (2.0 * s * s)).exp()
    }

    const PEAK: Tolerance = Tolerance {
        grid: 4,
        abs: 1e-10,
        rel: 1e-9,
        max_evals: 1_000_000,
    };

    #[test]
    fn sharp_peak_is_resolved_with_a_correct_error_bound() {
        // A narrow Gaussian (σ = 0.01) off-centre: exact integral 2πσ² (fully inside).
        let exact = 2.0 * PI * 1e-4;
        let e = integrate_2d(gaussian, [0.0, 1.0], [0.0, 1.0], PEAK);
        assert!(e.converged, "{e:?}");
        assert!(
            (e.value[0] - exact).abs() < 1e-8 * exact,
            "{e:?} vs {exact}"
        );
        assert!((e.value[0] - exact).abs() <= 10.0 * e.error[0] + 1e-14);
    }

    #[test]
    fn many_integrals_are_refined_together_in_few_calls() {
        // 64 cells of the unit square, the peak in one of them: every integral meets its own
        // tolerance, the sum is the whole integral, and the integrand is called once per round.
        let calls = AtomicUsize::new(0);
        let f = |p: &[Point], out: &mut [[f64; 1]]| {
            calls.fetch_add(1, Ordering::Relaxed);
            for (o, p) in out.iter_mut().zip(p) {
                o[0] = gaussian(p.x, p.y);
            }
        };
        let cells: Vec<Integral> = (0..64)
            .map(|k| {
                let (i, j) = ((k / 8) as f64 / 8.0, (k % 8) as f64 / 8.0);
                Integral {
                    x: [i, i + 0.125],
                    y: [j, j + 0.125],
                    tol: PEAK,
                }
            })
            .collect();
        let est = integrate(&cells, &f);
        assert!(est.iter().all(|e| e.converged), "{est:?}");
        let total: f64 = est.iter().map(|e| e.value[0]).sum();
        let exact = 2.0 * PI * 1e-4;
        assert!((total - exact).abs() < 1e-8 * exact, "{total} vs {exact}");
        let rounds = calls.load(Ordering::Relaxed);
        assert!(rounds < 40, "{rounds} calls");
        // One cell alone gives the same value as within the group (no cross-talk).
        let alone = integrate(&cells[18..19], &f);
        assert_eq!(alone[0].value, est[18].value);
    }

    #[test]
    fn vector_integrands_meet_the_tolerance_in_every_channel() {
        let f = |p: &[Point], out: &mut [[f64; 3]]| {
            for (o, p) in out.iter_mut().zip(p) {
                *o = [gaussian(p.x, p.y), 1.0, p.x * p.y];
            }
        };
        let e = integrate(
            &[Integral {
                x: [0.0, 1.0],
                y: [0.0, 1.0],
                tol: PEAK,
            }],
            &f,
        )[0];
        assert!(e.converged);
        assert!((e.value[0] - 2.0 * PI * 1e-4).abs() < 1e-8 * 2.0 * PI * 1e-4);
        assert!((e.value[1] - 1.0).abs() < 1e-14 && (e.value[2] - 0.25).abs() < 1e-14);
    }

    #[test]
    fn non_finite_values_are_reported() {
        let e = integrate_2d(
            |x: f64, _| if x > 0.5 { f64::NAN } else { 1.0 },
            [0.0, 1.0],
            [0.0, 1.0],
            TOL,
        );
        assert!(e.value[0].is_nan());
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let cells: Vec<Integral> = (0..20)
            .map(|k| Integral {
                x: [k as f64 / 20.0, (k + 1) as f64 / 20.0],
                y: [0.0, 1.0],
                tol: PEAK,
            })
            .collect();
        let f = |p: &[Point], out: &mut [[f64; 1]]| {
            for (o, p) in out.iter_mut().zip(p) {
                o[0] = gaussian(p.x, p.y) + (p.x * 40.0).sin().abs();
            }
        };
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| integrate(&cells, &f))
        };
        assert_eq!(run(1), run(3));
    }
}
