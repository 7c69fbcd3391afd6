//! Aggregate: a sum of models (BBM's `aggregatebsdf`).
//!
//! f = Σ fᵢ; reflectance = Σ reflectanceᵢ. Sampling picks child i with probability
//! wᵢ / Σ w, where wᵢ is the sum over RGB of the child's approximate `reflectance(out)`, and
//! the returned pdf is the mixture Σ wᵢ pdfᵢ / Σ w, equal to `pdf()`.
//!
//! Arguments: one or more models, e.g. `Aggregate(Lambertian(), GGX(roughness = 0.2))`.
//!
//! A nested Aggregate is a mixture within the mixture: its weight is the sum of its
//! children's reflectances and its pdf their mixture, exactly as if it were queried on its
//! own. Queried child by child, a chain of d nested Aggregates would cost d³ model calls per
//! sample (every level asking every level below for reflectances and pdfs); an Aggregate
//! with nested ones instead evaluates its whole tree once per query ([`Tree`]), so every
//! query costs time linear in the number of models.

use crate::generic::BsdfOf;
use crate::prelude::*;
use std::fmt;

/// An Aggregate over the number type `T` (its derivatives): the same sums and mixture as
/// [`Aggregate`]'s f64 code, whose values it reproduces bit for bit (tests/gradients.rs).
pub struct AggregateOf<T> {
    models: Vec<Box<dyn BsdfOf<T>>>,
}

impl<T: Real> BsdfOf<T> for AggregateOf<T> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, mode: TransportMode) -> Rgb<T> {
        let each = self.models.iter().map(|m| m.eval_of(wi, wo, c, mode));
        each.fold(Rgb::zero(), |a, f| a + f)
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, mode: TransportMode) -> T {
        let (mut num, mut total) = (T::from(0.0), T::from(0.0));
        for m in &self.models {
            let [r, g, b] = m.reflectance_of(wo, c, mode).0;
            let w = (r + g + b).max(T::from(0.0));
            let used = w.gt(0.0);
            total = T::select(used, total + w, total);
            num = T::select(used, num + w * m.pdf_of(wi, wo, c, mode), num);
        }
        T::select(total.gt(0.0), saturate(num / total), T::from(0.0))
    }
    fn reflectance_of(&self, wo: V3<T>, c: Component, mode: TransportMode) -> Rgb<T> {
        let each = self.models.iter().map(|m| m.reflectance_of(wo, c, mode));
        each.fold(Rgb::zero(), |a, r| a + r)
    }
}

#[derive(Debug)]
pub struct Aggregate {
    pub models: Vec<Box<dyn Bsdf>>,
    /// Whether a child is itself an Aggregate (then queries go through [`Tree`]).
    nested: bool,
}

impl Aggregate {
    /// The sum of `models` (at least one).
    pub fn new(models: Vec<Box<dyn Bsdf>>) -> Result<Aggregate, ModelError> {
        if models.is_empty() {
            return Err(ModelError("Aggregate needs at least one model".into()));
        }
        let nested = models.iter().any(|m| is_mixture(m.as_ref()));
        Ok(Aggregate { models, nested })
    }

    fn build(_: &Params, children: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
        Ok(Box::new(Aggregate::new(children)?))
    }

    /// The mixture pdf Σ wᵢ pdfᵢ / Σ wᵢ, in one pass (no allocation per call).
    fn mixture_pdf(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> f64 {
        let (mut num, mut total) = (0.0, 0.0);
        for m in &self.models {
            let w = weight(m.as_ref(), wo, c, unit);
            if w > 0.0 {
                total += w;
                num += w * m.pdf(wi, wo, c, unit);
            }
        }
        if total > 0.0 {
            saturate(num / total)
        } else {
            0.0
        }
    }
}

impl Aggregate {
    /// Every child's mixture weight for every `wo`: `weights[i * wo.len() + k]`.
    fn weights_batch(&self, wo: &[DVec3], c: Component, unit: TransportMode) -> Vec<f64> {
        let n = wo.len();
        let mut weights = vec![0.0; n * self.models.len()];
        let mut refl = vec![Spectrum::ZERO; n];
        for (m, w) in self.models.iter().zip(weights.chunks_mut(n.max(1))) {
            m.reflectance_batch(wo, c, unit, &mut refl);
            w.iter_mut()
                .zip(&refl)
                .for_each(|(w, r)| *w = r.sum().max(0.0));
        }
        weights
    }

    /// The mixture pdf for many pairs, given [`Aggregate::weights_batch`] of their `wo`.
    fn mixture_pdf_batch(
        &self,
        weights: &[f64],
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        unit: TransportMode,
        out: &mut [f64],
    ) {
        let n = wo.len();
        let mut num = vec![0.0; n];
        let mut total = vec![0.0; n];
        let mut p = vec![0.0; n];
        for (m, w) in self.models.iter().zip(weights.chunks(n.max(1))) {
            m.pdf_batch(wi, wo, c, unit, &mut p);
            for k in 0..n {
                if w[k] > 0.0 {
                    total[k] += w[k];
                    num[k] += w[k] * p[k];
                }
            }
        }
        for k in 0..n {
            out[k] = if total[k] > 0.0 {
                saturate(num[k] / total[k])
            } else {
                0.0
            };
        }
    }
}

/// The child that `u0` selects among children of weights `weight(i)` and the rescaled `u0`
/// for its own sample (the remainder of `u0` within the child's share), or `None` when no
/// child has weight.
fn choose_child(count: usize, weight: impl Fn(usize) -> f64, u0: f64) -> Option<(usize, f64)> {
    let total: f64 = (0..count).map(&weight).sum();
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    let r = u0 * total;
    let mut start = 0.0;
    let mut chosen = None;
    for i in 0..count {
        let w = weight(i);
        if w > 0.0 {
            chosen = Some((i, ((r - start) / w).clamp(0.0, 1.0)));
            if r < start + w {
                break;
            }
        }
        start += w;
    }
    chosen
}

/// A child's mixture weight: the sum over RGB of its approximate reflectance (0 if negative
/// or NaN).
#[inline]
fn weight(m: &dyn Bsdf, wo: DVec3, c: Component, unit: TransportMode) -> f64 {
    m.reflectance(wo, c, unit).sum().max(0.0)
}

/// Sample every model once for all the queries that chose it: `groups[i]` holds the
/// (query, u) pairs of the `i`-th model; their samples go to `out[query]`.
fn sample_groups<'a>(
    models: impl Iterator<Item = &'a dyn Bsdf>,
    groups: &[Vec<(usize, [f64; 2])>],
    wo: &[DVec3],
    c: Component,
    unit: TransportMode,
    out: &mut [Option<BsdfSample>],
) {
    for (m, group) in models.zip(groups) {
        if group.is_empty() {
            continue;
        }
        let gwo: Vec<DVec3> = group.iter().map(|&(k, _)| wo[k]).collect();
        let gu: Vec<[f64; 2]> = group.iter().map(|&(_, u)| u).collect();
        let mut got = vec![None; group.len()];
        m.sample_batch(&gwo, &gu, c, unit, &mut got);
        for (&(k, _), s) in group.iter().zip(got) {
            out[k] = s;
        }
    }
}

/// Replace the pdf of every drawn sample by the mixture pdf that `mixture(wi, pdf)` gives
/// for the drawn directions (`+z` where a query drew nothing).
fn set_mixture_pdf(out: &mut [Option<BsdfSample>], mixture: impl FnOnce(&[DVec3], &mut [f64])) {
    let wi: Vec<DVec3> = out
        .iter()
        .map(|s| s.map_or(DVec3::Z, |s| s.direction))
        .collect();
    let mut pdf = vec![0.0; out.len()];
    mixture(&wi, &mut pdf);
    for (s, p) in out.iter_mut().zip(pdf) {
        if let Some(s) = s {
            s.pdf = p;
        }
    }
}

/// Whether a model is a mixture node of an Aggregate's tree: a nested Aggregate.
fn is_mixture(m: &dyn Bsdf) -> bool {
    m.name() == "Aggregate" && !m.children().is_empty()
}

/// A child's mixture weight from its reflectance: the sum over RGB (0 if negative or NaN).
#[inline]
fn weight_of(r: Spectrum) -> f64 {
    r.sum().max(0.0)
}

/// Queries (times tree nodes) evaluated together by the batch methods of a nested
/// Aggregate: bounds the per-node scratch memory.
const TREE_BATCH_ENTRIES: usize = 1 << 20;

/// The models below an Aggregate with nested Aggregates, flattened in pre-order: node `i`'s
/// subtree is `i..end`, its children start at `i + 1`. Every query evaluates each node once:
/// reflectances bottom-up (the weights), then pdfs bottom-up where a weight is positive, and
/// a sample by descending from the root with the cached weights.
struct Tree<'a> {
    nodes: Vec<Node<'a>>,
}

struct Node<'a> {
    model: &'a dyn Bsdf,
    /// One past the last node of this node's subtree.
    end: usize,
    mixture: bool,
}

impl<'a> Tree<'a> {
    /// The tree below `models` (built without recursion).
    fn new(models: &'a [Box<dyn Bsdf>]) -> Tree<'a> {
        let mut nodes: Vec<Node<'a>> = Vec::new();
        let mut open: Vec<(usize, std::slice::Iter<'a, Box<dyn Bsdf>>)> = Vec::new();
        let mut level = models.iter();
        loop {
            match level.next() {
                Some(m) => {
                    let i = nodes.len();
                    let mixture = is_mixture(m.as_ref());
                    nodes.push(Node {
                        model: m.as_ref(),
                        end: i + 1,
                        mixture,
                    });
                    if mixture {
                        open.push((i, std::mem::replace(&mut level, m.children().iter())));
                    }
                }
                None => match open.pop() {
                    Some((i, parent)) => {
                        nodes[i].end = nodes.len();
                        level = parent;
                    }
                    None => break,
                },
            }
        }
        Tree { nodes }
    }

    /// The children of the subtree range `r` (the root's: `0..len`).
    fn children(&self, r: std::ops::Range<usize>) -> impl Iterator<Item = usize> + '_ {
        let mut i = r.start;
        std::iter::from_fn(move || {
            (i < r.end).then(|| {
                let j = i;
                i = self.nodes[j].end;
                j
            })
        })
    }

    fn below(&self, i: usize) -> std::ops::Range<usize> {
        i + 1..self.nodes[i].end
    }

    fn root(&self) -> std::ops::Range<usize> {
        0..self.nodes.len()
    }

    /// The reflectance of every node (a mixture's is the sum of its children's, in order).
    fn reflectances(&self, wo: DVec3, c: Component, unit: TransportMode) -> Vec<Spectrum> {
        let mut r = vec![Spectrum::ZERO; self.nodes.len()];
        for i in (0..self.nodes.len()).rev() {
            r[i] = match self.nodes[i].mixture {
                true => self.children(self.below(i)).map(|j| r[j]).sum(),
                false => self.nodes[i].model.reflectance(wo, c, unit),
            };
        }
        r
    }

    /// The mixture Σ wᵢ pdfᵢ / Σ wᵢ over the children `j` of `range`, with wⱼ = `w(j)` and
    /// pdfⱼ = `p(j)` (asked only where the weight is positive).
    fn mix(
        &self,
        range: std::ops::Range<usize>,
        w: impl Fn(usize) -> f64,
        p: impl Fn(usize) -> f64,
    ) -> f64 {
        let (mut num, mut total) = (0.0, 0.0);
        for j in self.children(range) {
            let w = w(j);
            if w > 0.0 {
                total += w;
                num += w * p(j);
            }
        }
        if total > 0.0 {
            saturate(num / total)
        } else {
            0.0
        }
    }

    /// The mixture pdf of `wi`, given [`Tree::reflectances`] of `wo`.
    fn pdf(
        &self,
        refl: &[Spectrum],
        wi: DVec3,
        wo: DVec3,
        c: Component,
        unit: TransportMode,
    ) -> f64 {
        let mut p = vec![0.0; self.nodes.len()];
        let w = |j: usize| weight_of(refl[j]);
        for i in (0..self.nodes.len()).rev() {
            if w(i) > 0.0 {
                p[i] = match self.nodes[i].mixture {
                    true => self.mix(self.below(i), w, |j| p[j]),
                    false => self.nodes[i].model.pdf(wi, wo, c, unit),
                };
            }
        }
        self.mix(self.root(), w, |j| p[j])
    }

    /// The leaf that `u0` selects, descending from the root by the weights `w`, with `u0`
    /// rescaled at every level as a single Aggregate does.
    fn choose_leaf(&self, w: impl Fn(usize) -> f64, mut u0: f64) -> Option<(usize, f64)> {
        let mut range = self.root();
        loop {
            let kids: Vec<usize> = self.children(range).collect();
            let (k, rescaled) = choose_child(kids.len(), |k| w(kids[k]), u0)?;
            let i = kids[k];
            u0 = rescaled;
            if !self.nodes[i].mixture {
                return Some((i, u0));
            }
            range = self.below(i);
        }
    }

    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        let refl = self.reflectances(wo, c, unit);
        let (leaf, u0) = self.choose_leaf(|j| weight_of(refl[j]), u[0])?;
        let smp = self.nodes[leaf].model.sample(wo, [u0, u[1]], c, unit)?;
        let pdf = self.pdf(&refl, smp.direction, wo, c, unit);
        Some(BsdfSample { pdf, ..smp })
    }

    /// Queries per part of a batch.
    fn part(&self) -> usize {
        (TREE_BATCH_ENTRIES / self.nodes.len().max(1)).max(1)
    }

    /// [`Tree::reflectances`] for many `wo`: node `i`'s for query `k` at `i * n + k`.
    fn reflectances_batch(&self, wo: &[DVec3], c: Component, unit: TransportMode) -> Vec<Spectrum> {
        let n = wo.len();
        let mut r = vec![Spectrum::ZERO; self.nodes.len() * n];
        for i in (0..self.nodes.len()).rev() {
            let (head, tail) = r.split_at_mut((i + 1) * n);
            let out = &mut head[i * n..];
            if self.nodes[i].mixture {
                for j in self.children(self.below(i)) {
                    let child = &tail[(j - i - 1) * n..(j - i) * n];
                    out.iter_mut().zip(child).for_each(|(o, x)| *o += *x);
                }
            } else {
                self.nodes[i].model.reflectance_batch(wo, c, unit, out);
            }
        }
        r
    }

    /// [`Tree::pdf`] for many pairs, given [`Tree::reflectances_batch`] of their `wo`.
    fn pdf_batch_with(
        &self,
        refl: &[Spectrum],
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        unit: TransportMode,
        out: &mut [f64],
    ) {
        let n = wo.len();
        let mut p = vec![0.0; self.nodes.len() * n];
        let w = |j: usize, k: usize| weight_of(refl[j * n + k]);
        let mut column = vec![0.0; n];
        for i in (0..self.nodes.len()).rev() {
            if self.nodes[i].mixture {
                for k in 0..n {
                    if w(i, k) > 0.0 {
                        p[i * n + k] = self.mix(self.below(i), |j| w(j, k), |j| p[j * n + k]);
                    }
                }
            } else {
                self.nodes[i].model.pdf_batch(wi, wo, c, unit, &mut column);
                for k in 0..n {
                    if w(i, k) > 0.0 {
                        p[i * n + k] = column[k];
                    }
                }
            }
        }
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.mix(self.root(), |j| w(j, k), |j| p[j * n + k]);
        }
    }

    fn pdf_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        unit: TransportMode,
        out: &mut [f64],
    ) {
        let part = self.part();
        for ((wi, wo), out) in wi
            .chunks(part)
            .zip(wo.chunks(part))
            .zip(out.chunks_mut(part))
        {
            let refl = self.reflectances_batch(wo, c, unit);
            self.pdf_batch_with(&refl, wi, wo, c, unit, out);
        }
    }

    fn sample_batch(
        &self,
        wo: &[DVec3],
        u: &[[f64; 2]],
        c: Component,
        unit: TransportMode,
        out: &mut [Option<BsdfSample>],
    ) {
        let part = self.part();
        for ((wo, u), out) in wo
            .chunks(part)
            .zip(u.chunks(part))
            .zip(out.chunks_mut(part))
        {
            self.sample_part(wo, u, c, unit, out);
        }
    }

    fn sample_part(
        &self,
        wo: &[DVec3],
        u: &[[f64; 2]],
        c: Component,
        unit: TransportMode,
        out: &mut [Option<BsdfSample>],
    ) {
        let n = wo.len();
        let refl = self.reflectances_batch(wo, c, unit);
        // Choose each query's leaf as `sample` does, then sample each leaf once for all the
        // queries that chose it.
        let mut groups: Vec<Vec<(usize, [f64; 2])>> = vec![vec![]; self.nodes.len()];
        out.fill(None);
        for k in 0..n {
            if !valid_u(u[k]) {
                continue;
            }
            if let Some((leaf, u0)) = self.choose_leaf(|j| weight_of(refl[j * n + k]), u[k][0]) {
                groups[leaf].push((k, [u0, u[k][1]]));
            }
        }
        let models = self.nodes.iter().map(|node| node.model);
        sample_groups(models, &groups, wo, c, unit, out);
        set_mixture_pdf(out, |wi, pdf| {
            self.pdf_batch_with(&refl, wi, wo, c, unit, pdf)
        });
    }
}

thread_local! {
    static PART: std::cell::Cell<Vec<Spectrum>> = const { std::cell::Cell::new(Vec::new()) };
}

/// Run `job` with this thread's buffer for a child's answers, `n` long (reused by the next
/// batch: a fresh vector per batch faults in megabytes; a nested Aggregate's inner call finds
/// the buffer taken and gets a fresh one).
fn with_part<R>(n: usize, job: impl FnOnce(&mut [Spectrum]) -> R) -> R {
    let mut part = PART.take();
    part.clear();
    part.resize(n, Spectrum::ZERO);
    let r = job(&mut part);
    PART.set(part);
    r
}

impl Bsdf for Aggregate {
    fn name(&self) -> &'static str {
        "Aggregate"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        vec![]
    }
    fn children(&self) -> &[Box<dyn Bsdf>] {
        &self.models
    }
    /// The medium below of the first child that has one (a sum of transmitting models with
    /// different media describes no one surface).
    fn interior_ior(&self) -> f64 {
        self.models
            .iter()
            .map(|m| m.interior_ior())
            .find(|&eta| eta != 1.0)
            .unwrap_or(1.0)
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        self.models.iter().map(|m| m.eval(wi, wo, c, unit)).sum()
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        if !valid_u(u) {
            return None;
        }
        if self.nested {
            return Tree::new(&self.models).sample(wo, u, c, unit);
        }
        // Choose a child by u0 and reuse the remainder of u0 for the child's own sample.
        let w = |i: usize| weight(self.models[i].as_ref(), wo, c, unit);
        let (i, u0) = choose_child(self.models.len(), w, u[0])?;
        let smp = self.models[i].sample(wo, [u0, u[1]], c, unit)?;
        let pdf = self.mixture_pdf(smp.direction, wo, c, unit);
        Some(BsdfSample { pdf, ..smp })
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> f64 {
        if self.nested {
            let tree = Tree::new(&self.models);
            return tree.pdf(&tree.reflectances(wo, c, unit), wi, wo, c, unit);
        }
        self.mixture_pdf(wi, wo, c, unit)
    }
    fn reflectance(&self, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        self.models.iter().map(|m| m.reflectance(wo, c, unit)).sum()
    }
    /// The first child answers into `out` itself (no zeroing pass), the others through the
    /// thread's buffer; the sums are eval's, (0 + f₁) + f₂ + ..., signed zeros included.
    fn eval_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [Spectrum],
    ) {
        let Some((first, rest)) = self.models.split_first() else {
            return out.fill(Spectrum::ZERO);
        };
        first.eval_batch(wi, wo, c, u, out);
        if rest.is_empty() {
            return out.iter_mut().for_each(|o| *o = Spectrum::ZERO + *o);
        }
        with_part(out.len(), |part| {
            for (j, m) in rest.iter().enumerate() {
                m.eval_batch(wi, wo, c, u, part);
                let parts = out.iter_mut().zip(&*part);
                if j == 0 {
                    parts.for_each(|(o, p)| *o = (Spectrum::ZERO + *o) + *p);
                } else {
                    parts.for_each(|(o, p)| *o += *p);
                }
            }
        });
    }
    fn reflectance_batch(
        &self,
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [Spectrum],
    ) {
        out.fill(Spectrum::ZERO);
        with_part(out.len(), |part| {
            for m in &self.models {
                m.reflectance_batch(wo, c, u, part);
                out.iter_mut().zip(&*part).for_each(|(o, p)| *o += *p);
            }
        });
    }
    fn pdf_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [f64],
    ) {
        if self.nested {
            return Tree::new(&self.models).pdf_batch(wi, wo, c, u, out);
        }
        let weights = self.weights_batch(wo, c, u);
        self.mixture_pdf_batch(&weights, wi, wo, c, u, out);
    }
    fn sample_batch(
        &self,
        wo: &[DVec3],
        u: &[[f64; 2]],
        c: Component,
        unit: TransportMode,
        out: &mut [Option<BsdfSample>],
    ) {
        if self.nested {
            return Tree::new(&self.models).sample_batch(wo, u, c, unit, out);
        }
        let n = wo.len();
        let weights = self.weights_batch(wo, c, unit);
        // Choose each query's child exactly as `sample` does, then sample each child once
        // for all the queries that chose it.
        let mut groups: Vec<Vec<(usize, [f64; 2])>> = vec![vec![]; self.models.len()];
        out.fill(None);
        for k in 0..n {
            if !valid_u(u[k]) {
                continue;
            }
            let w = |i: usize| weights[i * n + k];
            if let Some((i, u0)) = choose_child(self.models.len(), w, u[k][0]) {
                groups[i].push((k, [u0, u[k][1]]));
            }
        }
        sample_groups(
            self.models.iter().map(|m| m.as_ref()),
            &groups,
            wo,
            c,
            unit,
            out,
        );
        // The mixture pdf of every drawn direction (weights depend on wo only).
        set_mixture_pdf(out, |wi, pdf| {
            self.mixture_pdf_batch(&weights, wi, wo, c, unit, pdf)
        });
    }
    fn write_string(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Aggregate(")?;
        for (i, m) in self.models.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            m.write_string(f)?;
        }
        f.write_str(")")
    }
}

inventory::submit! {
    ModelRegistration {
        name: "Aggregate",
        description: "sum of models, sampled in proportion to their reflectance",
        citation: "BBM's aggregatebsdf",
        build: Aggregate::build,
        differentiable: Some(|_, models| Ok(Box::new(AggregateOf { models }))),
        takes_children: true,
        example: "Aggregate(Lambertian(), GGX(roughness = 0.2))",
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use crate::prelude::*;
    use crate::testing::*;

    #[test]
    fn mixture_matches_bbm_and_its_own_samples() {
        // BBM 0.5.1 (spec §7): Aggregate(Lambertian(), GGX()) at the reference directions.
        let m = model("Aggregate(Lambertian(), GGX())");
        let (i, o) = spec_directions();
        let f = m.eval(i, o, Component::ALL, TransportMode::Radiance).r();
        assert!(rel_close(f, 0.191754, 1e-5), "{f}");
        let p = m.pdf(i, o, Component::ALL, TransportMode::Radiance);
        assert!(rel_close(p, 0.358193, 1e-5), "{p}");
        let d = m.pdf(i, o, Component::DIFFUSE, TransportMode::Radiance);
        assert!(rel_close(d, 0.301557, 1e-5), "{d}");
        let r = m
            .reflectance(o, Component::ALL, TransportMode::Radiance)
            .r();
        assert!(rel_close(r, 0.508816, 1e-5), "{r}");
        check_sample_pdf_consistency(m.as_ref());
        assert_bsdf_chi2_passes(m.as_ref(), 7);
    }

    #[test]
    fn batches_equal_single_queries_bit_for_bit() {
        let m = model("Aggregate(Lambertian(albedo = 0.3), GGX(roughness = 0.3), Aggregate(Phong(), Lambertian(albedo = 0)))");
        assert_batches_match_single_queries(m.as_ref());
    }

    #[test]
    fn a_child_without_weight_is_never_chosen() {
        let m = model("Aggregate(Lambertian(albedo = 0), GGX(roughness = 0.3))");
        let o = DVec3::new(0.3, 0.0, 0.95).normalize();
        for k in 0..100 {
            let u = [k as f64 / 99.0, 0.37];
            let s = m
                .sample(o, u, Component::ALL, TransportMode::Radiance)
                .unwrap();
            assert_eq!(s.component, Component::SPECULAR);
        }
        assert!(m
            .sample(o, [0.5, 0.5], Component::DIFFUSE, TransportMode::Radiance)
            .is_none());
    }

    use super::Aggregate;
    use rand::{Rng, SeedableRng};
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// An Aggregate tree built level by level, every level queried child by child (as
    /// before [`super::Tree`]): the reference for nested Aggregates.
    fn child_by_child(text: &str) -> Box<dyn Bsdf> {
        fn rebuild(m: &dyn Bsdf) -> Box<dyn Bsdf> {
            if m.name() != "Aggregate" {
                return model(&m.to_string());
            }
            let models: Vec<Box<dyn Bsdf>> =
                m.children().iter().map(|c| rebuild(c.as_ref())).collect();
            Box::new(Aggregate {
                models,
                nested: false,
            })
        }
        rebuild(model(text).as_ref())
    }

    #[test]
    fn nested_aggregates_answer_as_if_queried_level_by_level() {
        let text = "Aggregate(Lambertian(albedo = 0.2), Aggregate(GGX(roughness = 0.3), \
                    Aggregate(Phong(), Lambertian(albedo = 0)), Lambertian(albedo = [0.9, 0, 0])), \
                    Aggregate(Aggregate(CookTorrance(roughness = 0.1))))";
        let tree = model(text);
        let reference = child_by_child(text);
        assert_eq!(tree.to_string(), reference.to_string());
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        for _ in 0..500 {
            let wo = crate::math::warp::uniform_sphere([rng.gen(), rng.gen()]);
            let wi = crate::math::warp::uniform_sphere([rng.gen(), rng.gen()]);
            let u = [rng.gen(), rng.gen()];
            for c in [Component::ALL, Component::DIFFUSE, Component::SPECULAR] {
                let (t, r) = (tree.as_ref(), reference.as_ref());
                assert!(same(
                    t.pdf(wi, wo, c, TransportMode::Radiance),
                    r.pdf(wi, wo, c, TransportMode::Radiance)
                ));
                assert_eq!(
                    t.eval(wi, wo, c, TransportMode::Radiance),
                    r.eval(wi, wo, c, TransportMode::Radiance)
                );
                assert_eq!(
                    t.reflectance(wo, c, TransportMode::Radiance),
                    r.reflectance(wo, c, TransportMode::Radiance)
                );
                let (a, b) = (
                    t.sample(wo, u, c, TransportMode::Radiance),
                    r.sample(wo, u, c, TransportMode::Radiance),
                );
                match (a, b) {
                    (Some(a), Some(b)) => {
                        assert_eq!(a.direction, b.direction);
                        assert!(same(a.pdf, b.pdf) && a.component == b.component);
                    }
                    (a, b) => assert_eq!(a.is_none(), b.is_none()),
                }
            }
        }
        assert_batches_match_single_queries(tree.as_ref());
    }

    /// Lambertian counting the calls it gets.
    #[derive(Debug)]
    struct Counted(Box<dyn Bsdf>, &'static AtomicUsize);
    impl Bsdf for Counted {
        fn name(&self) -> &'static str {
            "Lambertian"
        }
        fn param_values(&self) -> Vec<ParamValue> {
            self.0.param_values()
        }
        fn eval(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> Spectrum {
            self.1.fetch_add(1, Ordering::Relaxed);
            self.0.eval(wi, wo, c, u)
        }
        fn sample(
            &self,
            wo: DVec3,
            u: [f64; 2],
            c: Component,
            unit: TransportMode,
        ) -> Option<BsdfSample> {
            self.1.fetch_add(1, Ordering::Relaxed);
            self.0.sample(wo, u, c, unit)
        }
        fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> f64 {
            self.1.fetch_add(1, Ordering::Relaxed);
            self.0.pdf(wi, wo, c, u)
        }
        fn reflectance(&self, wo: DVec3, c: Component, u: TransportMode) -> Spectrum {
            self.1.fetch_add(1, Ordering::Relaxed);
            self.0.reflectance(wo, c, u)
        }
    }

    #[test]
    fn a_deep_chain_costs_a_few_leaf_calls_per_query() {
        static CALLS: AtomicUsize = AtomicUsize::new(0);
        // Aggregate(Aggregate(...(Lambertian()))), 500 deep (beyond what the importer takes,
        // as a library user may build it).
        let mut m: Box<dyn Bsdf> = Box::new(Counted(model("Lambertian()"), &CALLS));
        for _ in 0..500 {
            m = Box::new(Aggregate::new(vec![m]).unwrap());
        }
        let wo = DVec3::new(0.3, 0.1, 0.9).normalize();
        let count = |f: &mut dyn FnMut()| {
            CALLS.store(0, Ordering::Relaxed);
            f();
            CALLS.load(Ordering::Relaxed)
        };
        let all = Component::ALL;
        // reflectance once, sample once, reflectance and pdf again for the drawn direction
        // at most; level by level it was 500³/6 calls
        let n = count(&mut || {
            assert!(m
                .sample(wo, [0.3, 0.6], all, TransportMode::Radiance)
                .is_some())
        });
        assert!(n <= 4, "{n} leaf calls per sample");
        let n = count(&mut || assert!(m.pdf(wo, wo, all, TransportMode::Radiance) > 0.0));
        assert!(n <= 2, "{n} leaf calls per pdf");
        let mut out = vec![None; 64];
        let n = count(&mut || {
            m.sample_batch(
                &[wo; 64],
                &[[0.5, 0.5]; 64],
                all,
                TransportMode::Radiance,
                &mut out,
            )
        });
        assert!(n <= 4 * 64, "{n} leaf calls for a batch of 64 samples");
        assert!(out.iter().all(Option::is_some));
    }
}
