//! The optimisers: Nelder-Mead and L-BFGS from argmin, in unbounded coordinates (each bounded
//! number mapped through [`super::space::Transform`], so every point they try is within the
//! bounds), and BBM's compass search (`optimizer/compass.h`) in the numbers themselves.
//!
//! BBM's compass search (Kolda, Lewis, Torczon 2003, p. 402): probe each coordinate direction
//! +1, −1, +2, −2, ... by the step (BBM's default 1.0); probes outside the box are skipped;
//! move to the best probe that lowers the loss and multiply the step by the expansion (1.0),
//! else multiply it by the contraction (0.5); converged when the step is below the tolerance
//! (BBM: the float epsilon, 1.19e-7). One step is one iteration.
//!
//! Every optimiser records the best loss after each iteration (the history) and returns the
//! best point it evaluated, even when argmin stops on an error (a failed line search).

use argmin::core::observers::{Observe, ObserverMode};
use argmin::core::{
    CostFunction, Error as ArgminError, Executor, Gradient, IterState, Problem as ArgminProblem,
    Solver, State, TerminationReason, TerminationStatus, KV,
};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::neldermead::NelderMead;
use argmin::solver::quasinewton::LBFGS;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

/// Which optimiser.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OptimizerKind {
    /// L-BFGS with exact gradients where every model of the tree has derivatives, else
    /// Nelder-Mead
    Auto,
    /// Nelder-Mead simplex (argmin), restarted from its best point until it stops improving
    NelderMead,
    /// L-BFGS with More-Thuente line search (argmin): exact gradients where the model has
    /// derivatives, else central differences
    Lbfgs,
    /// BBM's compass (pattern) search, in the parameters' own units
    Compass,
}

impl OptimizerKind {
    /// The optimiser `Auto` stands for, given whether exact gradients are available.
    pub fn resolve(self, has_gradient: bool) -> OptimizerKind {
        match self {
            OptimizerKind::Auto if has_gradient => OptimizerKind::Lbfgs,
            OptimizerKind::Auto => OptimizerKind::NelderMead,
            k => k,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            OptimizerKind::Auto => "auto",
            OptimizerKind::NelderMead => "nelder-mead",
            OptimizerKind::Lbfgs => "lbfgs",
            OptimizerKind::Compass => "compass",
        }
    }
}

/// Stopping rules and step sizes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OptOptions {
    /// Iterations per start (Nelder-Mead: summed over its restarts).
    pub max_iterations: u64,
    /// Relative tolerance on the loss: a start stops when its best loss improved by at most
    /// `tolerance`·|loss| + `abs_tolerance` over its last few iterations (compass: the
    /// smallest step, BBM's rule).
    pub tolerance: f64,
    /// Absolute tolerance on the loss (its units), for losses near zero, where a relative
    /// tolerance never stops (a model refitted to its own published material).
    pub abs_tolerance: f64,
    /// Tolerance on the parameters (L-BFGS): a start stops when a step moves no unbounded
    /// coordinate by more than `x_tolerance`·(1 + its largest magnitude), i.e. relative for
    /// large coordinates and absolute for small ones.
    pub x_tolerance: f64,
    /// Compass: initial step (BBM: 1.0); Nelder-Mead: initial simplex edge in unbounded
    /// coordinates.
    pub step: f64,
}

/// The best point found and how it went.
#[derive(Clone, Debug)]
pub struct Outcome {
    pub point: Vec<f64>,
    pub loss: f64,
    pub iterations: u64,
    pub evaluations: u64,
    /// Best loss after each iteration.
    pub history: Vec<f64>,
}

/// Called after each iteration with the best loss so far.
pub type OnIteration = Arc<dyn Fn(f64) + Send + Sync>;

/// A loss that never returns NaN to the optimiser (NaN and ±∞ become a huge finite value, so
/// that simplex sorting and line searches stay well defined), and that remembers its best
/// point.
struct Tracked<'a> {
    f: &'a (dyn Fn(&[f64]) -> f64 + Sync),
    /// The loss with its exact gradient, where the model gives derivatives.
    fg: Option<&'a GradientFn<'a>>,
    best: Mutex<(f64, Vec<f64>, u64)>,
    /// The last point whose gradient was computed with its loss, and that gradient.
    last_gradient: Mutex<Option<(Vec<f64>, Vec<f64>)>>,
}

/// The loss and its exact gradient at a point.
pub type GradientFn<'a> = dyn Fn(&[f64]) -> (f64, Vec<f64>) + Sync + 'a;

/// The loss an optimiser sees for a non-finite one.
pub const PENALTY: f64 = 1e300;

impl<'a> Tracked<'a> {
    fn new(f: &'a (dyn Fn(&[f64]) -> f64 + Sync), fg: Option<&'a GradientFn<'a>>) -> Self {
        Tracked {
            f,
            fg,
            best: Mutex::new((f64::INFINITY, vec![], 0)),
            last_gradient: Mutex::new(None),
        }
    }
    fn eval(&self, p: &[f64]) -> f64 {
        let v = (self.f)(p);
        self.record(p, v)
    }
    /// The loss and exact gradient at `p` (the gradient kept for [`Tracked::gradient_at`]);
    /// where the loss is not finite the gradient is 0, so a line search backs off on the
    /// penalty alone.
    fn eval_with_gradient(&self, fg: &GradientFn<'_>, p: &[f64]) -> (f64, Vec<f64>) {
        let (v, mut g) = fg(p);
        if !v.is_finite() || g.iter().any(|x| !x.is_finite()) {
            g.iter_mut().for_each(|x| *x = 0.0);
        }
        let v = self.record(p, v);
        *self.last_gradient.lock().unwrap_or_else(|e| e.into_inner()) =
            Some((p.to_vec(), g.clone()));
        (v, g)
    }
    /// The gradient at `p`: exact where the model gives derivatives (computed with the loss
    /// at the same point when that was the last one asked), else central differences.
    fn gradient_at(&self, p: &[f64]) -> Vec<f64> {
        let Some(fg) = self.fg else {
            return self.central_differences(p);
        };
        if let Some((q, g)) = &*self.last_gradient.lock().unwrap_or_else(|e| e.into_inner()) {
            if q == p {
                return g.clone();
            }
        }
        self.eval_with_gradient(fg, p).1
    }
    fn central_differences(&self, p: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; p.len()];
        let mut q = p.to_vec();
        for i in 0..p.len() {
            let h = 1e-6 * p[i].abs().max(1.0);
            q[i] = p[i] + h;
            let up = self.eval(&q);
            q[i] = p[i] - h;
            let down = self.eval(&q);
            q[i] = p[i];
            g[i] = (up - down) / (2.0 * h);
        }
        g
    }
    fn record(&self, p: &[f64], v: f64) -> f64 {
        let v = if v.is_finite() { v } else { PENALTY };
        let mut b = self.best.lock().unwrap_or_else(|e| e.into_inner());
        b.2 += 1;
        if v < b.0 || b.1.is_empty() {
            b.0 = v;
            b.1 = p.to_vec();
        }
        v
    }
    fn best(&self) -> (f64, Vec<f64>, u64) {
        self.best.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
}

impl CostFunction for &Tracked<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Vec<f64>) -> Result<f64, ArgminError> {
        // With exact gradients the line search asks for the gradient at each point whose
        // cost it asks for: compute both in the one pass over dual numbers.
        Ok(match self.fg {
            Some(fg) => self.eval_with_gradient(fg, p).0,
            None => self.eval(p),
        })
    }
}

impl Gradient for &Tracked<'_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, p: &Vec<f64>) -> Result<Vec<f64>, ArgminError> {
        Ok(self.gradient_at(p))
    }
}

/// Records the best loss per iteration and reports it.
struct Recorder {
    history: Arc<Mutex<Vec<f64>>>,
    on_iteration: OnIteration,
}

impl<I: State<Float = f64>> Observe<I> for Recorder {
    fn observe_iter(&mut self, state: &I, _kv: &KV) -> Result<(), ArgminError> {
        let best = state.get_best_cost();
        self.history
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(best);
        (self.on_iteration)(best);
        Ok(())
    }
}

/// Minimise `f` over unbounded coordinates from `y0` with Nelder-Mead or L-BFGS; L-BFGS uses
/// the exact gradient `fg` where given, else central differences of `f`.
pub fn minimize_unbounded(
    kind: OptimizerKind,
    f: &(dyn Fn(&[f64]) -> f64 + Sync),
    fg: Option<&GradientFn<'_>>,
    y0: &[f64],
    opts: OptOptions,
    on_iteration: OnIteration,
) -> Outcome {
    let kind = kind.resolve(fg.is_some());
    let tracked = Tracked::new(f, fg.filter(|_| kind == OptimizerKind::Lbfgs));
    let history = Arc::new(Mutex::new(vec![]));
    let initial = tracked.eval(y0);
    let mut iterations = 0;
    let mut start = y0.to_vec();
    let mut last = initial;
    let tol = opts.tolerance.max(0.0);
    // Nelder-Mead restarts from its best point: a collapsed simplex is a known failure mode.
    for round in 0..8 {
        let budget = opts.max_iterations.saturating_sub(iterations);
        if budget == 0 || y0.is_empty() {
            break;
        }
        let recorder = Recorder {
            history: history.clone(),
            on_iteration: on_iteration.clone(),
        };
        let before = history.lock().map(|h| h.len()).unwrap_or(0);
        let round = Round {
            start: &start,
            budget,
            rule: StopRule::of(&opts, kind, y0.len()),
            step: opts.step / (1 << round.min(3)) as f64,
        };
        run_round(kind, &tracked, round, recorder);
        iterations += (history.lock().map(|h| h.len()).unwrap_or(before) - before) as u64;
        let (best, point, _) = tracked.best();
        // Tolerances on the loss itself (not on the starting loss: a fit that starts near zero
        // would never stop), as scipy and argmin use them.
        let improved = last - best > tol * best.abs() + opts.abs_tolerance.max(0.0);
        start = point;
        last = best;
        if !improved || best == 0.0 {
            break;
        }
    }
    let (loss, point, evaluations) = tracked.best();
    let history = history.lock().map(|h| h.clone()).unwrap_or_default();
    Outcome {
        point,
        loss,
        iterations,
        evaluations,
        history: monotone(history, initial),
    }
}

/// One run of an argmin solver: where it starts, its iteration budget, when it stops, and
/// (Nelder-Mead) its simplex edge.
struct Round<'a> {
    start: &'a [f64],
    budget: u64,
    rule: StopRule,
    step: f64,
}

/// When a round stops besides its budget: the best loss improved by at most
/// `rel`·|loss| + `abs` over the last `window` iterations (20 for L-BFGS; Nelder-Mead's best vertex may rest
/// for several iterations while the simplex contracts, so its window is longer), or
/// (`x_tol` > 0, L-BFGS) a step moved no coordinate by more than `x_tol`·(1 + max |y|).
#[derive(Clone, Copy, Debug, PartialEq)]
struct StopRule {
    rel: f64,
    abs: f64,
    x_tol: f64,
    window: usize,
}

impl StopRule {
    fn of(o: &OptOptions, kind: OptimizerKind, n: usize) -> StopRule {
        let lbfgs = kind == OptimizerKind::Lbfgs;
        StopRule {
            rel: o.tolerance.max(0.0),
            abs: o.abs_tolerance.max(0.0),
            x_tol: if lbfgs { o.x_tolerance.max(0.0) } else { 0.0 },
            // L-BFGS's first iterations may not improve the loss (a start at its minimum:
            // 5 of them did not), so the window is not shorter than 20.
            window: if lbfgs { 20 } else { 10 * (n + 1) },
        }
    }

    /// Whether the loss stalled: `best` holds the best loss of the last window + 1
    /// iterations.
    fn loss_stalled(&self, best: &VecDeque<f64>) -> bool {
        match (best.front(), best.back()) {
            (Some(&old), Some(&new)) if best.len() > self.window => {
                old - new <= self.rel * new.abs() + self.abs
            }
            _ => false,
        }
    }

    fn step_negligible(&self, from: &[f64], to: &[f64]) -> bool {
        let size = to.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let step = from
            .iter()
            .zip(to)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        self.x_tol > 0.0 && step <= self.x_tol * (1.0 + size)
    }
}

/// An argmin solver with [`StopRule`]'s stopping rule added to its own (argmin's solvers
/// stop on one tolerance each; this gives each the loss and parameter tolerances of both).
struct Stopping<S> {
    inner: S,
    rule: StopRule,
    best: VecDeque<f64>,
    last_param: Option<Vec<f64>>,
}

impl<S> Stopping<S> {
    fn new(inner: S, rule: StopRule) -> Self {
        Stopping {
            inner,
            rule,
            best: VecDeque::new(),
            last_param: None,
        }
    }
}

impl<O, I, S> Solver<O, I> for Stopping<S>
where
    S: Solver<O, I>,
    I: State<Param = Vec<f64>, Float = f64>,
{
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn init(
        &mut self,
        problem: &mut ArgminProblem<O>,
        state: I,
    ) -> Result<(I, Option<KV>), ArgminError> {
        self.inner.init(problem, state)
    }
    fn next_iter(
        &mut self,
        problem: &mut ArgminProblem<O>,
        state: I,
    ) -> Result<(I, Option<KV>), ArgminError> {
        self.inner.next_iter(problem, state)
    }
    fn terminate(&mut self, state: &I) -> TerminationStatus {
        let own = self.inner.terminate(state);
        if own.terminated() {
            return own;
        }
        self.best.push_back(state.get_best_cost());
        if self.best.len() > self.rule.window + 1 {
            self.best.pop_front();
        }
        let param = state.get_param().cloned();
        let stepped = match (&self.last_param, &param) {
            (Some(a), Some(b)) if state.get_iter() > 0 => self.rule.step_negligible(a, b),
            _ => false,
        };
        self.last_param = param;
        if stepped || self.rule.loss_stalled(&self.best) {
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        } else {
            TerminationStatus::NotTerminated
        }
    }
}

/// Run Nelder-Mead or L-BFGS for one round; the tracker keeps the best point.
fn run_round(kind: OptimizerKind, tracked: &Tracked<'_>, r: Round<'_>, recorder: Recorder) {
    match kind {
        OptimizerKind::NelderMead => {
            let mut simplex = vec![r.start.to_vec()];
            for i in 0..r.start.len() {
                let mut p = r.start.to_vec();
                p[i] += r.step;
                simplex.push(p);
            }
            let solver = NelderMead::new(simplex)
                .with_sd_tolerance(r.rule.abs)
                .expect("a non-negative tolerance");
            let _ = Executor::<_, _, IterState<Vec<f64>, (), (), (), (), f64>>::new(
                tracked,
                Stopping::new(solver, r.rule),
            )
            .configure(|s| s.max_iters(r.budget))
            .add_observer(recorder, ObserverMode::Always)
            .timer(false)
            .run();
        }
        OptimizerKind::Lbfgs => {
            // argmin's own tests: an absolute change of the loss, and a zero gradient (a flat
            // start, which the driver redraws).
            let solver = LBFGS::new(MoreThuenteLineSearch::new(), 7)
                .with_tolerance_cost(r.rule.abs)
                .and_then(|s| s.with_tolerance_grad(0.0))
                .expect("valid tolerances");
            let _ = Executor::<_, _, IterState<Vec<f64>, Vec<f64>, (), (), (), f64>>::new(
                tracked,
                Stopping::new(solver, r.rule),
            )
            .configure(|s| s.param(r.start.to_vec()).max_iters(r.budget))
            .add_observer(recorder, ObserverMode::Always)
            .timer(false)
            .run();
        }
        OptimizerKind::Compass | OptimizerKind::Auto => {
            unreachable!("compass works in bounded numbers; auto is resolved before")
        }
    }
}

/// Best-so-far, never above the starting loss (argmin's per-round best starts afresh).
fn monotone(history: Vec<f64>, initial: f64) -> Vec<f64> {
    let mut best = initial;
    history
        .into_iter()
        .map(|v| {
            best = best.min(v);
            best
        })
        .collect()
}

/// BBM's compass search over `x0` within [lower, upper].
pub fn compass(
    f: &(dyn Fn(&[f64]) -> f64 + Sync),
    x0: &[f64],
    lower: &[f64],
    upper: &[f64],
    opts: OptOptions,
    on_iteration: OnIteration,
) -> Outcome {
    let tracked = Tracked::new(f, None);
    let mut x = x0.to_vec();
    let mut loss = tracked.eval(&x);
    let mut step = opts.step;
    let tolerance = opts.tolerance;
    let mut history = vec![];
    let mut iterations = 0;
    while iterations < opts.max_iterations && step >= tolerance && !x.is_empty() {
        let mut best: Option<(usize, f64, f64)> = None;
        for i in 0..x.len() {
            for sign in [1.0, -1.0] {
                let v = x[i] + sign * step;
                if v < lower[i] || v > upper[i] {
                    continue;
                }
                let mut p = x.clone();
                p[i] = v;
                let err = tracked.eval(&p);
                if err < best.map_or(loss, |b| b.2) {
                    best = Some((i, v, err));
                }
            }
        }
        match best {
            Some((i, v, err)) if err < loss => {
                x[i] = v;
                loss = err;
                step *= 1.0; // BBM's expansion factor
            }
            _ => step *= 0.5, // BBM's contraction factor
        }
        iterations += 1;
        history.push(loss);
        on_iteration(loss);
    }
    let (_, _, evaluations) = tracked.best();
    Outcome {
        point: x,
        loss,
        iterations,
        evaluations,
        history,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quiet() -> OnIteration {
        Arc::new(|_| {})
    }

    fn rosenbrock(p: &[f64]) -> f64 {
        (1.0 - p[0]).powi(2) + 100.0 * (p[1] - p[0] * p[0]).powi(2)
    }

    #[test]
    fn nelder_mead_and_lbfgs_find_rosenbrocks_minimum() {
        let opts = OptOptions {
            max_iterations: 5000,
            tolerance: 1e-14,
            abs_tolerance: 0.0,
            x_tolerance: 0.0,
            step: 0.5,
        };
        for kind in [OptimizerKind::NelderMead, OptimizerKind::Lbfgs] {
            let o = minimize_unbounded(kind, &rosenbrock, None, &[-1.2, 1.0], opts, quiet());
            assert!(
                (o.point[0] - 1.0).abs() < 1e-4 && (o.point[1] - 1.0).abs() < 1e-4,
                "{kind:?}: {o:?}"
            );
            assert!(o.history.windows(2).all(|w| w[1] <= w[0]), "{kind:?}");
            assert!(o.evaluations > o.iterations);
        }
    }

    #[test]
    fn nan_losses_are_avoided_not_propagated() {
        // NaN left of 0.2: the optimiser must stay in the finite region.
        let f = |p: &[f64]| {
            if p[0] < 0.2 {
                f64::NAN
            } else {
                (p[0] - 0.5).powi(2)
            }
        };
        let opts = OptOptions {
            max_iterations: 500,
            tolerance: 1e-12,
            abs_tolerance: 0.0,
            x_tolerance: 0.0,
            step: 0.5,
        };
        let o = minimize_unbounded(OptimizerKind::NelderMead, &f, None, &[1.0], opts, quiet());
        assert!((o.point[0] - 0.5).abs() < 1e-5, "{o:?}");
    }

    #[test]
    fn the_stop_rule_uses_the_loss_itself_not_the_starting_loss() {
        let opts = OptOptions {
            max_iterations: 100,
            tolerance: 1e-10,
            abs_tolerance: 1e-20,
            x_tolerance: f64::EPSILON,
            step: 0.5,
        };
        let rule = StopRule::of(&opts, OptimizerKind::Lbfgs, 3);
        let window = |v: &[f64]| v.iter().copied().collect::<VecDeque<f64>>();
        // Too few iterations to judge, then a stall of 20 iterations at 5e-17 (a loss whose
        // start was 8e-14: relative to that start, 1e-10 of it is 8e-24, never reached).
        assert!(!rule.loss_stalled(&window(&[5e-17; 20])));
        assert!(rule.loss_stalled(&window(&[5e-17; 21])));
        // Still falling by a fraction of itself: not stalled, however small.
        let falling: Vec<f64> = (0..21).map(|k| 1e-16 * 0.9f64.powi(k)).collect();
        assert!(!rule.loss_stalled(&window(&falling)));
        assert!(rule.step_negligible(&[1.0, 2.0], &[1.0, 2.0 + 1e-16]));
        assert!(!rule.step_negligible(&[1.0, 2.0], &[1.0, 2.0 + 1e-12]));
        let nm = StopRule::of(&opts, OptimizerKind::NelderMead, 3);
        assert_eq!(nm.window, 40);
        assert!(
            !nm.step_negligible(&[1.0], &[1.0]),
            "no parameter rule for a simplex"
        );
    }

    #[test]
    fn a_cone_shaped_minimum_at_the_start_stops_early() {
        // An RMS-type loss (E2) near its zero is a cone: each step removes a fraction of the
        // loss, so a tolerance relative to the starting loss never stopped it.
        let f = |p: &[f64]| ((p[0] - 0.3).powi(2) + (p[1] + 0.2).powi(2)).sqrt();
        let fg = |p: &[f64]| {
            let v = f(p);
            let g = if v > 0.0 {
                vec![(p[0] - 0.3) / v, (p[1] + 0.2) / v]
            } else {
                vec![0.0, 0.0]
            };
            (v, g)
        };
        let opts = OptOptions {
            max_iterations: 2000,
            tolerance: 1e-10,
            abs_tolerance: 1e-20,
            x_tolerance: f64::EPSILON,
            step: 0.5,
        };
        for kind in [OptimizerKind::Lbfgs, OptimizerKind::NelderMead] {
            let exact: Option<&GradientFn<'_>> = (kind == OptimizerKind::Lbfgs).then_some(&fg);
            let o = minimize_unbounded(kind, &f, exact, &[0.3 + 1e-13, -0.2], opts, quiet());
            assert!(o.iterations < 200, "{kind:?}: {} iterations", o.iterations);
            assert!(o.loss <= 1e-13, "{kind:?}: {}", o.loss);
        }
    }

    #[test]
    fn compass_follows_bbms_rules() {
        // One parameter, start 0.3, minimum at 0.7, box [0, 1]: step 1 probes 1.3 and −0.7
        // (both outside), contracts to 0.5: probes 0.8 (better) and −0.2 (outside), moves.
        let f = |p: &[f64]| (p[0] - 0.7).powi(2);
        let opts = OptOptions {
            max_iterations: 3,
            tolerance: f32::EPSILON as f64,
            abs_tolerance: 0.0,
            x_tolerance: 0.0,
            step: 1.0,
        };
        let o = compass(&f, &[0.3], &[0.0], &[1.0], opts, quiet());
        assert_eq!(o.iterations, 3);
        // Step 1: nothing in the box → step 0.5. Step 2: 0.8 better → x = 0.8 (step stays 0.5).
        // Step 3: 1.3 outside, 0.3 worse → step 0.25.
        assert!((o.point[0] - 0.8).abs() < 1e-15, "{o:?}");
        assert_eq!(o.history.len(), 3);
        let full = compass(
            &f,
            &[0.3],
            &[0.0],
            &[1.0],
            OptOptions {
                max_iterations: 1000,
                ..opts
            },
            quiet(),
        );
        assert!((full.point[0] - 0.7).abs() < 1e-6, "{full:?}");
        assert!(
            full.iterations < 1000,
            "converges when the step is below epsilon"
        );
    }
}
