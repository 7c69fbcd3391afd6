//! Exact derivatives of a model's eval (per channel) and pdf with respect to its continuous
//! parameters and to the two directions, by forward-mode automatic differentiation: the
//! model's one code ([`crate::generic`]) evaluated over dual numbers.
//!
//! The inputs are, in order, every number of every parameter that `bbm fit` would move (the
//! model's and then its children's, depth first, named as `bbm fit` names them:
//! `GGX.roughness`, `Lambertian.albedo[r]`, `GGX[2].eta`), then `wi.x, wi.y, wi.z, wo.x,
//! wo.y, wo.z` (the directions' Cartesian components, each varied alone: the derivative of a
//! function of unit vectors along a non-unit perturbation, as Mitsuba's and PyTorch's
//! autodiff give it). Eight inputs are carried per pass ([`Grad`]); more take more passes.
//! The values computed alongside are bit-identical to [`Bsdf::eval`] and [`Bsdf::pdf`].

use crate::bsdf::{Bsdf, Component, TransportMode};
use crate::generic::{is_differentiable, BsdfOf, Lift};
use crate::math::dual::Grad;
use crate::math::{DVec3, V3};
use crate::params::{node_labels, number_suffix, Params};
use crate::registry::{ModelError, Registry, RegistryError};
use crate::spectrum::Spectrum;

/// Inputs carried per pass.
const WIDTH: usize = 8;

/// Names of the direction inputs, after the parameters.
pub const DIRECTION_INPUTS: [&str; 6] = ["wi.x", "wi.y", "wi.z", "wo.x", "wo.y", "wo.z"];

/// Why derivatives cannot be had.
#[derive(Debug, thiserror::Error)]
pub enum GradError {
    #[error("{0} has no derivatives: its eval and pdf are not written over bbm's number type (docs/gradients.md lists the differentiable models)")]
    NotDifferentiable(String),
    #[error(transparent)]
    Registry(#[from] RegistryError),
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error("{what}: {got} values where {want} are needed")]
    Shape {
        what: &'static str,
        got: usize,
        want: usize,
    },
}

/// A model ready for derivatives: its registered tree and the names of its inputs.
pub struct Differentiable<'a> {
    bsdf: &'a dyn Bsdf,
    /// Parameter inputs (the direction inputs follow them).
    params: usize,
    names: Vec<String>,
}

/// Every node of a model tree, depth first (parents before children).
fn nodes(b: &dyn Bsdf) -> Vec<&dyn Bsdf> {
    let mut out = vec![b];
    for c in b.children() {
        out.extend(nodes(c.as_ref()));
    }
    out
}

/// The registered parameters of one model (an error for a model the registry does not know,
/// such as one defined in Python, or one that is not written over the number type).
fn registered(b: &dyn Bsdf) -> Result<(Params, crate::generic::GradBuildFn), GradError> {
    let reg = Registry::global()?
        .get(b.name())
        .ok_or_else(|| GradError::NotDifferentiable(format!("`{}`", b.name())))?;
    let build = reg
        .differentiable
        .ok_or_else(|| GradError::NotDifferentiable(format!("`{}`", reg.name)))?;
    let values = b.param_values();
    if values.len() != reg.params.len() {
        return Err(GradError::NotDifferentiable(format!("`{}`", reg.name)));
    }
    Ok((Params::new(reg.params, values), build))
}

impl<'a> Differentiable<'a> {
    /// The model `b`, if it and every child can be differentiated.
    pub fn new(b: &'a dyn Bsdf) -> Result<Self, GradError> {
        let tree = nodes(b);
        let labels = node_labels(&tree.iter().map(|n| n.name()).collect::<Vec<_>>());
        let mut names = vec![];
        for (node, label) in tree.iter().zip(&labels) {
            let (params, _) = registered(*node)?;
            for (spec, value) in params.specs().iter().zip(params.values()) {
                if is_differentiable(spec, value) {
                    let n = value.numbers().len();
                    names.extend((0..n).map(|i| {
                        format!("{label}.{}{}", spec.name, number_suffix(spec.kind, i, n))
                    }));
                }
            }
        }
        let params = names.len();
        names.extend(DIRECTION_INPUTS.iter().map(|s| s.to_string()));
        Ok(Differentiable {
            bsdf: b,
            params,
            names,
        })
    }

    /// The inputs' names: the parameters, then [`DIRECTION_INPUTS`].
    pub fn inputs(&self) -> &[String] {
        &self.names
    }

    /// The number of parameter inputs.
    pub fn parameter_count(&self) -> usize {
        self.params
    }

    /// The model over dual numbers whose inputs `window..window + 8` are seeded.
    fn lift(&self, window: usize) -> Result<Box<dyn BsdfOf<Grad>>, GradError> {
        fn walk(
            b: &dyn Bsdf,
            first: &mut usize,
            window: usize,
        ) -> Result<Box<dyn BsdfOf<Grad>>, GradError> {
            let (params, build) = registered(b)?;
            let start = *first;
            *first += params
                .specs()
                .iter()
                .zip(params.values())
                .filter(|(s, v)| is_differentiable(s, v))
                .map(|(_, v)| v.numbers().len())
                .sum::<usize>();
            let children = b
                .children()
                .iter()
                .map(|c| walk(c.as_ref(), first, window))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(build(&Lift::new(&params, start, window), children)?)
        }
        walk(self.bsdf, &mut 0, window)
    }

    /// A direction as dual numbers whose components are inputs `first..first + 3`.
    fn direction(&self, v: DVec3, first: usize, window: usize) -> V3<Grad> {
        let c = |x: f64, k: usize| Grad::input(x, first + k, window);
        V3::new(c(v.x, 0), c(v.y, 1), c(v.z, 2))
    }

    /// Eval and its derivatives for each pair: `value[k]` is eval(wi[k], wo[k]) and
    /// `d[k * inputs + j]` its derivative (per channel) with respect to input j.
    pub fn eval(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        mode: TransportMode,
        value: &mut [Spectrum],
        d: &mut [[f64; 3]],
    ) -> Result<(), GradError> {
        self.eval_first(self.names.len(), (wi, wo), c, mode, value, d)
    }

    /// Eval and its derivatives with respect to the parameter inputs only (what a fit
    /// needs): `d[k * parameter_count() + j]`. Skips the passes that carry only directions.
    pub fn eval_parameters(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        mode: TransportMode,
        value: &mut [Spectrum],
        d: &mut [[f64; 3]],
    ) -> Result<(), GradError> {
        self.eval_first(self.params, (wi, wo), c, mode, value, d)
    }

    /// Eval and its derivatives with respect to the first `n` inputs: `d[k * n + j]`.
    fn eval_first(
        &self,
        n: usize,
        (wi, wo): (&[DVec3], &[DVec3]),
        c: Component,
        mode: TransportMode,
        value: &mut [Spectrum],
        d: &mut [[f64; 3]],
    ) -> Result<(), GradError> {
        self.check_shapes_for(wi, wo, value.len(), d.len(), n)?;
        if n == 0 {
            for (k, (&i, &o)) in wi.iter().zip(wo).enumerate() {
                value[k] = self.bsdf.eval(i, o, c, mode);
            }
            return Ok(());
        }
        self.passes_over(n, wi, wo, |model, k, wi, wo, window| {
            let f = model.eval_of(wi, wo, c, mode);
            value[k] = f.value();
            for slot in 0..WIDTH.min(n - window) {
                d[k * n + window + slot] = f.0.map(|ch| ch.d[slot]);
            }
        })
    }

    /// The pdf and its derivatives for each pair (laid out as in [`Differentiable::eval`]).
    pub fn pdf(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        mode: TransportMode,
        value: &mut [f64],
        d: &mut [f64],
    ) -> Result<(), GradError> {
        self.check_shapes(wi, wo, value.len(), d.len())?;
        self.passes(wi, wo, |model, k, wi, wo, window| {
            let p = model.pdf_of(wi, wo, c, mode);
            value[k] = p.v;
            let n = self.names.len();
            for slot in 0..WIDTH.min(n - window) {
                d[k * n + window + slot] = p.d[slot];
            }
        })
    }

    fn check_shapes(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        values: usize,
        d: usize,
    ) -> Result<(), GradError> {
        self.check_shapes_for(wi, wo, values, d, self.names.len())
    }

    /// Shapes for `inputs` derivatives per pair.
    fn check_shapes_for(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        values: usize,
        d: usize,
        inputs: usize,
    ) -> Result<(), GradError> {
        let n = wi.len();
        let shape = |what, got, want| (got != want).then_some(GradError::Shape { what, got, want });
        let problem = shape("wo", wo.len(), n)
            .or_else(|| shape("values", values, n))
            .or_else(|| shape("derivatives", d, n * inputs));
        problem.map_or(Ok(()), Err)
    }

    /// Calls `each(model, k, wi, wo, window)` for every pair and every pass.
    fn passes(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        each: impl FnMut(&dyn BsdfOf<Grad>, usize, V3<Grad>, V3<Grad>, usize),
    ) -> Result<(), GradError> {
        self.passes_over(self.names.len(), wi, wo, each)
    }

    /// [`Self::passes`] over the first `inputs` inputs only.
    fn passes_over(
        &self,
        inputs: usize,
        wi: &[DVec3],
        wo: &[DVec3],
        mut each: impl FnMut(&dyn BsdfOf<Grad>, usize, V3<Grad>, V3<Grad>, usize),
    ) -> Result<(), GradError> {
        for window in (0..inputs).step_by(WIDTH) {
            let model = self.lift(window)?;
            for (k, (&i, &o)) in wi.iter().zip(wo).enumerate() {
                let i = self.direction(i, self.params, window);
                let o = self.direction(o, self.params + 3, window);
                each(model.as_ref(), k, i, o, window);
            }
        }
        Ok(())
    }
}
