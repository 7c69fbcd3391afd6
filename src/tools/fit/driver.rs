//! One fit: build the target, run the optimiser from several starts in parallel, pick the best,
//! and check that the written model reproduces its loss.
//!
//! Start 0 is the model as given (clamped into the bounds); start s ≥ 1 draws every moving
//! number uniformly from its typical range (log-uniformly for a positive range spanning more
//! than 50×, and for a roughness-like number, flagged `ROUGHNESS`, log-uniformly over the top
//! two decades of its range, where the loss of a sampled grid still sees the lobe) from a
//! stream seeded by (seed, s). A drawn point where the loss is flat (no gradient: a lobe too
//! narrow for any direction pair) is drawn again, up to [`MAX_DRAWS`] times; a random start
//! that stops at once or ends short of the best start's loss is restarted once from a new
//! draw, keeping the better run. The report says how many starts reached the best loss.
//! Starts run in parallel and each loss sums over fixed work units, so the result depends on
//! the seed, never on the thread count. Ties go to the lower start index.

use super::directions::{DirectionSet, Samples};
use super::loss::{LossKind, Target};
use super::optimizer::{self, OnIteration, OptOptions, OptimizerKind, Outcome, PENALTY};
use super::problem::Problem;
use super::space::{ModelTree, ParamSpace};
use crate::bsdf::{to_bsdf_string, Bsdf};
use crate::error::{Error, Result};
use crate::importer::{BsdfImporter, StringImporter};
use rand::Rng;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Which direction pairs a loss sums over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DirectionChoice {
    /// BBM's grid for BBM's losses; MERL's grid for a Merl reference, else stratified
    Auto,
    /// BBM's spherical grid (--bbm-in, --bbm-out)
    Bbm,
    /// MERL's half/difference-angle grid (--merl-stride)
    Merl,
    /// Jittered strata uniform in solid angle (--strata)
    Stratified,
}

/// The default absolute tolerance on the loss: far below any loss a real fit reaches (the
/// relative tolerance decides there), above the rounding noise of a fit that starts at its
/// minimum (a model refitted to its own published material: 1e-26 under l2).
pub const DEFAULT_ABS_TOLERANCE: f64 = 1e-20;

/// Everything that defines a fit besides the model and the reference.
#[derive(Clone, Debug, PartialEq)]
pub struct FitSettings {
    pub loss: LossKind,
    pub directions: DirectionChoice,
    pub bbm_in: [usize; 2],
    pub bbm_out: [usize; 2],
    pub merl_stride: [usize; 3],
    pub strata: usize,
    /// Pairs with θi or θo above this (degrees) are left out; `None`: 80° for the published
    /// metrics (as Ngan et al.), no limit for BBM's losses.
    pub max_theta: Option<f64>,
    pub optimizer: OptimizerKind,
    pub starts: usize,
    pub options: OptOptions,
    pub closed_form: bool,
    pub fixed: Vec<String>,
    pub seed: u64,
}

impl FitSettings {
    /// Defaults (as the command line's).
    pub fn new(loss: LossKind) -> FitSettings {
        FitSettings {
            loss,
            directions: DirectionChoice::Auto,
            bbm_in: [90, 30],
            bbm_out: [1, 9],
            merl_stride: [1, 1, 1],
            strata: 16,
            max_theta: None,
            optimizer: OptimizerKind::Auto,
            starts: 4,
            options: OptOptions {
                max_iterations: 2000,
                tolerance: 1e-10,
                abs_tolerance: DEFAULT_ABS_TOLERANCE,
                x_tolerance: f64::EPSILON,
                step: 0.5,
            },
            closed_form: true,
            fixed: vec![],
            seed: 0,
        }
    }

    /// The direction set for a reference (`is_merl`: a measured MERL table).
    pub fn direction_set(&self, is_merl: bool) -> DirectionSet {
        let choice = match self.directions {
            DirectionChoice::Auto if self.loss.is_bbm() => DirectionChoice::Bbm,
            DirectionChoice::Auto if is_merl => DirectionChoice::Merl,
            DirectionChoice::Auto => DirectionChoice::Stratified,
            c => c,
        };
        match choice {
            DirectionChoice::Bbm => DirectionSet::Bbm {
                inc: self.bbm_in,
                out: self.bbm_out,
            },
            DirectionChoice::Merl => DirectionSet::Merl {
                stride: self.merl_stride,
            },
            _ => DirectionSet::Stratified {
                n: self.strata,
                seed: self.seed,
            },
        }
    }

    /// The angle limit in degrees (90: none).
    pub fn max_theta(&self) -> f64 {
        self.max_theta
            .unwrap_or(if self.loss.is_bbm() { 90.0 } else { 80.0 })
    }
}

/// The target for a reference under these settings. For a Merl reference, pairs where the
/// table holds no measurement (0 in every channel: the reader turns MERL's negative "missing"
/// marks into 0) are left out.
pub fn target_for(reference: &dyn Bsdf, s: &FitSettings) -> Result<Target> {
    let is_merl = reference.name() == "Merl";
    let set = s.direction_set(is_merl);
    let mut samples: Samples = set.samples();
    let limit = s.max_theta();
    if limit < 90.0 {
        let c = limit.to_radians().cos() - 1e-12;
        samples.retain(|wi, wo| wi.z >= c && wo.z >= c);
    }
    let mut t = Target::new(reference, samples, s.loss)?;
    t.description = set.describe();
    if is_merl {
        t = t.without_missing()?;
    }
    Ok(t)
}

/// Most points a random start draws looking for one where the loss has a gradient.
pub const MAX_DRAWS: usize = 16;

/// A start reached the best loss when its loss is within this (relative) of it, or within
/// [`REACH_ABSOLUTE`].
pub const REACH_TOLERANCE: f64 = 1e-3;

/// Losses this close are the same result: a fit at its minimum ends at the rounding level of
/// the loss (E2 4e-17 and 5e-17 for two starts of one Löw fit).
pub const REACH_ABSOLUTE: f64 = 1e-15;

/// How one start went.
#[derive(Clone, Debug)]
pub struct StartReport {
    pub index: usize,
    /// Points drawn (the flat ones redrawn) for its last run; 1 for start 0.
    pub draws: usize,
    /// Whether it was restarted from a new draw after it stalled.
    pub restarted: bool,
    /// The moving numbers it started from.
    pub from: Vec<f64>,
    pub initial_loss: f64,
    pub outcome: Outcome,
    /// The full free vector at its best point (scales solved).
    pub x: Vec<f64>,
}

/// The result of a fit.
#[derive(Clone, Debug)]
pub struct FitReport {
    /// The fitted model in BBM's string form (what goes into the fit file).
    pub bsdf: String,
    /// The loss of the fitted model as written (re-read from its string).
    pub loss: f64,
    pub loss_kind: LossKind,
    pub initial_loss: f64,
    pub names: Vec<String>,
    pub values: Vec<f64>,
    pub moving: Vec<String>,
    pub closed_form: Vec<String>,
    pub closed_form_note: Option<String>,
    pub starts: Vec<StartReport>,
    pub best_start: usize,
    /// How many starts reached the best loss (within [`REACH_TOLERANCE`]).
    pub reached_best: usize,
    pub samples: usize,
    pub directions: String,
    /// The optimiser that ran (`Auto` resolved).
    pub optimizer: OptimizerKind,
    /// How the optimiser got its gradients: "exact", "central differences" or "none".
    pub gradients: &'static str,
    pub seconds: f64,
}

/// Progress of a fit: one tick per iteration, and the best loss seen.
#[derive(Clone)]
pub struct Ticker {
    pub on_tick: Arc<dyn Fn(u64, f64) + Send + Sync>,
}

impl Ticker {
    pub fn silent() -> Ticker {
        Ticker {
            on_tick: Arc::new(|_, _| {}),
        }
    }
}

/// Fit `model` (its values are start 0) to `target`.
pub fn fit(
    model: &dyn Bsdf,
    target: &Target,
    s: &FitSettings,
    ticker: &Ticker,
) -> Result<FitReport> {
    let clock = std::time::Instant::now();
    let space = ParamSpace::new(ModelTree::from_bsdf(model)?, &s.fixed)?;
    let initial_loss = target.loss_of(space.build(&space.start())?.as_ref());
    let mut problem = Problem::new(space, target, s.closed_form);
    let settings = FitSettings {
        optimizer: s.optimizer.resolve(problem.has_gradient()),
        ..s.clone()
    };
    let s = &settings;
    if let Some(x) = warm_start(&problem, s, ticker, None) {
        problem.base = x;
    }
    let best_seen = Arc::new(AtomicU64::new(f64::INFINITY.to_bits()));
    let mut starts: Vec<StartReport> = (0..s.starts.max(1))
        .into_par_iter()
        .map(|k| run_start(&problem, s, k, 0, ticker, &best_seen))
        .collect();
    restart_stalled(&problem, s, &mut starts, ticker, &best_seen);
    let best = starts
        .iter()
        .filter(|r| r.outcome.loss.is_finite() && r.outcome.loss < PENALTY)
        .min_by(|a, b| {
            a.outcome
                .loss
                .total_cmp(&b.outcome.loss)
                .then(a.index.cmp(&b.index))
        })
        .ok_or_else(|| non_finite_error(&problem))?;
    let fitted = problem.space.build(&best.x)?;
    let bsdf = to_bsdf_string(fitted.as_ref());
    let reread = StringImporter.import(&bsdf)?.bsdf;
    let loss = target.loss_of(reread.as_ref());
    if !loss.is_finite() {
        return Err(non_finite_error(&problem));
    }
    let free = &problem.space.free;
    let solved = problem
        .scales
        .as_ref()
        .map_or(vec![], |sc| sc.columns.clone());
    Ok(FitReport {
        bsdf,
        loss,
        loss_kind: s.loss,
        initial_loss,
        names: free.iter().map(|f| f.name.clone()).collect(),
        values: best.x.clone(),
        moving: problem
            .moving
            .iter()
            .map(|&i| free[i].name.clone())
            .collect(),
        closed_form: solved.iter().map(|&i| free[i].name.clone()).collect(),
        closed_form_note: problem.scales_note.clone(),
        best_start: best.index,
        reached_best: starts
            .iter()
            .filter(|r| reached(r.outcome.loss, best.outcome.loss, &s.options))
            .count(),
        starts,
        samples: target.len(),
        directions: target.description.clone(),
        optimizer: s.optimizer,
        gradients: match (s.optimizer, problem.has_gradient()) {
            (OptimizerKind::Lbfgs, true) => "exact",
            (OptimizerKind::Lbfgs, false) => "central differences",
            _ => "none",
        },
        seconds: clock.elapsed().as_secs_f64(),
    })
}

/// For a log loss, the model's values after a closed-form fit under the L2-type loss with the
/// same weights (its scales solved exactly, its shape parameters by Nelder-Mead): a start
/// close to the log loss's minimum, which an optimiser moving every parameter of the log loss
/// at once often misses from the model's own values.
///
/// Random starts get the same warm start from their drawn point: without it the Löw fit's
/// random starts stalled at E2 losses of 0.03-0.06 where the warm start 0 reaches 4e-17.
fn warm_start(
    problem: &Problem,
    s: &FitSettings,
    ticker: &Ticker,
    from: Option<&[f64]>,
) -> Option<Vec<f64>> {
    let paired = s.loss.paired_l2()?;
    if !s.closed_form {
        return None;
    }
    let l2 = problem.target.with_loss(paired);
    let mut warm = Problem::new(problem.space.clone(), &l2, true);
    warm.scales.as_ref()?;
    // Start 0 from the warm problem's own start (its scales solved under L2), as before.
    if let Some(x) = from {
        warm.base = x.to_vec();
    }
    let mut ws = s.clone();
    // Exact gradients make L-BFGS the quicker warm start where the user's fit uses them.
    ws.optimizer = match (s.optimizer, warm.has_gradient()) {
        (OptimizerKind::Lbfgs, true) => OptimizerKind::Lbfgs,
        _ => OptimizerKind::NelderMead,
    };
    ws.options.step = 0.5;
    let seen = Arc::new(AtomicU64::new(f64::INFINITY.to_bits()));
    let r = run_start(&warm, &ws, 0, 0, ticker, &seen);
    r.outcome.loss.is_finite().then_some(r.x)
}

fn non_finite_error(problem: &Problem) -> Error {
    let at = problem
        .space
        .build(&problem.base)
        .ok()
        .and_then(|m| problem.target.first_non_finite(m.as_ref()));
    Error::Input(match at {
        Some(why) => format!(
            "the loss is not a number at the start ({why}), and no start found a point where it is"
        ),
        None => "the loss is not a number at any point the optimiser tried".into(),
    })
}

/// Whether `loss` counts as reaching `best`.
fn reached(loss: f64, best: f64, o: &OptOptions) -> bool {
    loss.is_finite()
        && loss <= best + REACH_TOLERANCE * best.abs() + REACH_ABSOLUTE.max(o.abs_tolerance)
}

/// Restart, once, every random start that stopped at once or ended short of the best loss,
/// from a new draw of its own stream; the better of its two runs stays.
fn restart_stalled(
    problem: &Problem,
    s: &FitSettings,
    starts: &mut [StartReport],
    ticker: &Ticker,
    best_seen: &Arc<AtomicU64>,
) {
    let best = starts
        .iter()
        .map(|r| r.outcome.loss)
        .filter(|l| l.is_finite() && *l < PENALTY)
        .fold(f64::INFINITY, f64::min);
    let stalled = |r: &StartReport| {
        r.index > 0 && (r.outcome.iterations == 0 || !reached(r.outcome.loss, best, &s.options))
    };
    let again: Vec<StartReport> = starts
        .par_iter()
        .filter(|r| stalled(r))
        .map(|r| {
            let mut n = run_start(problem, s, r.index, r.draws, ticker, best_seen);
            n.restarted = true;
            n
        })
        .collect();
    for n in again {
        let old = &mut starts[n.index];
        if n.outcome.loss < old.outcome.loss || !old.outcome.loss.is_finite() {
            *old = n;
        } else {
            old.restarted = true;
        }
    }
}

/// One random draw of the moving numbers.
fn draw(problem: &Problem, rng: &mut impl Rng) -> Vec<f64> {
    problem
        .moving
        .iter()
        .map(|&i| {
            let f = &problem.space.free[i];
            let (mut lo, hi) = f.typical;
            // A roughness far below its range's top gives a lobe that a sampled grid misses:
            // the loss is flat there (NganCookTorrance at roughness 1.3e-4 stopped after 0
            // iterations). Its top two decades, log-uniformly.
            let rough = f.flags.contains(crate::params::ParamFlags::ROUGHNESS) && hi > 0.0;
            if rough {
                lo = lo.max(1e-2 * hi);
            }
            let u: f64 = rng.gen();
            let v = if lo > 0.0 && (rough || hi / lo > 50.0) {
                (lo.ln() + u * (hi.ln() - lo.ln())).exp()
            } else {
                lo + u * (hi - lo)
            };
            v.clamp(f.lower, f.upper)
        })
        .collect()
}

/// The moving numbers of start `k` and the number of points drawn: the first draw after
/// `skip` (a restart continues its stream) where the loss has a gradient, else the last.
fn start_point(problem: &Problem, s: &FitSettings, k: usize, skip: usize) -> (Vec<f64>, usize) {
    let z0 = problem.moving_of(&problem.base);
    if k == 0 {
        return (z0, 1);
    }
    let mut rng = crate::stream::for_fit_start(s.seed, k);
    for _ in 0..skip {
        draw(problem, &mut rng);
    }
    let mut z = draw(problem, &mut rng);
    for n in 1..MAX_DRAWS {
        if has_slope(problem, &z, &s.options) {
            return (z, n);
        }
        z = draw(problem, &mut rng);
    }
    (z, MAX_DRAWS)
}

/// Whether the loss changes near `z` (moving numbers): its exact gradient is not zero, or
/// (no derivatives) a step of 1e-3 along some unbounded coordinate changes it by more than
/// the tolerances.
fn has_slope(problem: &Problem, z: &[f64], o: &OptOptions) -> bool {
    let y = problem.to_y(z);
    if problem.has_gradient() {
        let (loss, g) = gradient_in_y(problem, &y);
        return loss.is_finite() && g.iter().any(|v| v.is_finite() && *v != 0.0);
    }
    let f = |y: &[f64]| problem.evaluate(&problem.to_x(y)).0;
    let f0 = f(&y);
    let tol = o.tolerance * f0.abs() + o.abs_tolerance;
    (0..y.len()).any(|i| {
        [1e-3, -1e-3].iter().any(|h| {
            let mut q = y.clone();
            q[i] += h;
            let v = f(&q);
            v.is_finite() && (v - f0).abs() > tol
        })
    })
}

fn run_start(
    problem: &Problem,
    s: &FitSettings,
    k: usize,
    skip: usize,
    ticker: &Ticker,
    best_seen: &Arc<AtomicU64>,
) -> StartReport {
    let (mut from, draws) = start_point(problem, s, k, skip);
    if k > 0 {
        let (_, x) = problem.evaluate(&from);
        if let Some(w) = warm_start(problem, s, ticker, Some(&x)) {
            from = problem.moving_of(&w);
        }
    }
    let (initial_loss, _) = problem.evaluate(&from);
    let tick = ticker.on_tick.clone();
    let seen = best_seen.clone();
    let on_iteration: OnIteration = Arc::new(move |loss: f64| {
        if loss.is_finite() && loss >= 0.0 {
            seen.fetch_min(loss.to_bits(), Ordering::Relaxed);
        }
        tick(1, f64::from_bits(seen.load(Ordering::Relaxed)));
    });
    let outcome = if problem.moving.is_empty() {
        Outcome {
            point: vec![],
            loss: initial_loss,
            iterations: 0,
            evaluations: 1,
            history: vec![],
        }
    } else if s.optimizer == OptimizerKind::Compass {
        let (lo, hi) = problem.bounds();
        let f = |z: &[f64]| problem.evaluate(z).0;
        optimizer::compass(&f, &from, &lo, &hi, s.options, on_iteration)
    } else {
        let f = |y: &[f64]| problem.evaluate(&problem.to_x(y)).0;
        let fg = |y: &[f64]| gradient_in_y(problem, y);
        let exact: Option<&optimizer::GradientFn<'_>> = problem.has_gradient().then_some(&fg);
        let mut o = optimizer::minimize_unbounded(
            s.optimizer,
            &f,
            exact,
            &problem.to_y(&from),
            s.options,
            on_iteration,
        );
        o.point = problem.to_x(&o.point);
        o
    };
    (ticker.on_tick)(
        s.options.max_iterations.saturating_sub(outcome.iterations),
        f64::from_bits(best_seen.load(Ordering::Relaxed)),
    );
    let (_, x) = problem.evaluate(&outcome.point);
    StartReport {
        index: k,
        draws: skip + draws,
        restarted: false,
        from,
        initial_loss,
        outcome,
        x,
    }
}

/// The loss and its exact gradient in the optimiser's unbounded coordinates `y` (the chain
/// rule through each number's transform).
fn gradient_in_y(problem: &Problem, y: &[f64]) -> (f64, Vec<f64>) {
    let z = problem.to_x(y);
    match problem.evaluate_with_gradient(&z) {
        Some((loss, g, _)) => {
            let slopes = problem.slopes(y);
            (loss, g.iter().zip(slopes).map(|(g, s)| g * s).collect())
        }
        None => (f64::NAN, vec![0.0; y.len()]),
    }
}

impl FitReport {
    /// The report as JSON (the loss history of every start included).
    pub fn to_json(&self) -> serde_json::Value {
        let params: serde_json::Map<String, serde_json::Value> = self
            .names
            .iter()
            .zip(&self.values)
            .map(|(n, v)| (n.clone(), serde_json::json!(v)))
            .collect();
        let starts: Vec<serde_json::Value> = self
            .starts
            .iter()
            .map(|r| {
                serde_json::json!({
                    "start": r.index,
                    "draws": r.draws,
                    "restarted": r.restarted,
                    "from": r.from,
                    "initial_loss": finite_or_null(r.initial_loss),
                    "loss": finite_or_null(r.outcome.loss),
                    "iterations": r.outcome.iterations,
                    "evaluations": r.outcome.evaluations,
                    "history": r.outcome.history.iter().map(|&v| finite_or_null(v)).collect::<Vec<_>>(),
                })
            })
            .collect();
        serde_json::json!({
            "bsdf": self.bsdf,
            "loss": {"kind": self.loss_kind.name(), "value": self.loss, "initial": finite_or_null(self.initial_loss)},
            "parameters": params,
            "optimized": self.moving,
            "closed_form": self.closed_form,
            "closed_form_note": self.closed_form_note,
            "optimizer": self.optimizer.name(),
            "gradients": self.gradients,
            "best_start": self.best_start,
            "starts_at_best": self.reached_best,
            "starts": starts,
            "samples": self.samples,
            "directions": self.directions,
            "seconds": self.seconds,
        })
    }
}

fn finite_or_null(v: f64) -> serde_json::Value {
    if v.is_finite() && v < PENALTY {
        serde_json::json!(v)
    } else {
        serde_json::Value::Null
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse_bsdf;

    fn settings(loss: LossKind) -> FitSettings {
        let mut s = FitSettings::new(loss);
        s.directions = DirectionChoice::Stratified;
        s.strata = 10;
        s.starts = 2;
        s
    }

    #[test]
    fn a_lambertian_albedo_is_solved_in_closed_form() {
        let s = settings(LossKind::L2);
        let r = parse_bsdf("Lambertian(albedo = [0.2, 0.4, 0.6])").unwrap();
        let t = target_for(r.as_ref(), &s).unwrap();
        let m = parse_bsdf("Lambertian()").unwrap();
        let rep = fit(m.as_ref(), &t, &s, &Ticker::silent()).unwrap();
        assert!(rep.moving.is_empty(), "{:?}", rep.moving);
        for (v, want) in rep.values.iter().zip([0.2, 0.4, 0.6]) {
            assert!((v - want).abs() < 1e-12, "{:?}", rep.values);
        }
        assert!(rep.loss < 1e-25, "{}", rep.loss);
    }

    #[test]
    fn results_depend_on_the_seed_not_the_threads() {
        let mut s = settings(LossKind::Log);
        s.options.max_iterations = 60;
        let r = parse_bsdf("GGX(roughness = 0.3, albedo = 0.7)").unwrap();
        let t = target_for(r.as_ref(), &s).unwrap();
        let m = parse_bsdf("GGX(roughness = 0.6, albedo = 0.2)").unwrap();
        let run = |n: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(|| fit(m.as_ref(), &t, &s, &Ticker::silent()).unwrap())
        };
        let (a, b) = (run(1), run(3));
        assert_eq!(a.bsdf, b.bsdf);
        assert_eq!(a.loss.to_bits(), b.loss.to_bits());
        assert_eq!(a.starts[1].outcome.history, b.starts[1].outcome.history);
    }
}
