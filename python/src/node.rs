//! What a `bbm.Bsdf` holds: a library model, a Python-defined model, or a composite
//! (Aggregate) with Python-defined models among its children.
//!
//! Every call instantiates the tree as one `dyn Bsdf` bound to a fresh [`ErrorSlot`], so the
//! exception of a Python callback belongs to the call that triggered it, whatever else runs
//! concurrently. A tree of library models only is built once ([`Node::Native`]) and shared.

use crate::python_bsdf::{ErrorSlot, PyModel, PythonBsdf};
use bbm::bsdf::{Bsdf, BsdfSample, Component, TransportMode};
use bbm::math::DVec3;
use bbm::params::{ParamValue, Params};
use bbm::registry::ModelRegistration;
use bbm::Spectrum;
use pyo3::prelude::*;
use std::fmt;
use std::sync::Arc;

#[derive(Clone)]
pub enum Node {
    Native(Arc<dyn Bsdf>),
    Python(Arc<PyModel>),
    Composite {
        model: &'static ModelRegistration,
        children: Vec<Node>,
    },
}

impl Node {
    /// The tree as a model whose Python callbacks report to `errors`.
    pub fn instantiate(&self, errors: &Arc<ErrorSlot>) -> Result<Arc<dyn Bsdf>, String> {
        Ok(match self {
            Node::Native(b) => b.clone(),
            Node::Python(m) => Arc::new(PythonBsdf {
                model: m.clone(),
                errors: errors.clone(),
            }),
            Node::Composite { model, children } => {
                let kids = children
                    .iter()
                    .map(|c| {
                        c.instantiate(errors)
                            .map(|b| Box::new(Shared(b)) as Box<dyn Bsdf>)
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Arc::from(compose(model, kids)?)
            }
        })
    }

    /// Compose children with a registered composite model (Aggregate): a library model when
    /// every child is one, else a composite node built anew per call.
    pub fn composite(
        model: &'static ModelRegistration,
        children: Vec<Node>,
    ) -> Result<Node, String> {
        if children.iter().all(|c| matches!(c, Node::Native(_))) {
            let kids = children
                .into_iter()
                .map(|c| match c {
                    Node::Native(b) => Box::new(Shared(b)) as Box<dyn Bsdf>,
                    _ => unreachable!(),
                })
                .collect();
            return Ok(Node::Native(Arc::from(compose(model, kids)?)));
        }
        // Build once now, so that an invalid composition fails here rather than at first use.
        Node::Composite {
            model,
            children: children.clone(),
        }
        .instantiate(&Arc::new(ErrorSlot::default()))?;
        Ok(Node::Composite { model, children })
    }

    pub fn has_python(&self) -> bool {
        match self {
            Node::Native(_) => false,
            Node::Python(_) => true,
            Node::Composite { children, .. } => children.iter().any(Node::has_python),
        }
    }
}

fn compose(
    model: &'static ModelRegistration,
    kids: Vec<Box<dyn Bsdf>>,
) -> Result<Box<dyn Bsdf>, String> {
    (model.build)(&Params::new(model.params, vec![]), kids).map_err(|e| e.to_string())
}

/// A shared library model as an owned child (composites own their children as boxes).
/// Forwards every method, the batch methods included.
#[derive(Debug)]
pub struct Shared(pub Arc<dyn Bsdf>);

impl Bsdf for Shared {
    fn name(&self) -> &'static str {
        self.0.name()
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.0.param_values()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> Spectrum {
        self.0.eval(wi, wo, c, u)
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        self.0.sample(wo, u, c, unit)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> f64 {
        self.0.pdf(wi, wo, c, u)
    }
    fn reflectance(&self, wo: DVec3, c: Component, u: TransportMode) -> Spectrum {
        self.0.reflectance(wo, c, u)
    }
    fn preferred_batch(&self) -> usize {
        self.0.preferred_batch()
    }
    fn eval_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [Spectrum],
    ) {
        self.0.eval_batch(wi, wo, c, u, out)
    }
    fn pdf_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [f64],
    ) {
        self.0.pdf_batch(wi, wo, c, u, out)
    }
    fn sample_batch(
        &self,
        wo: &[DVec3],
        u: &[[f64; 2]],
        c: Component,
        unit: TransportMode,
        out: &mut [Option<BsdfSample>],
    ) {
        self.0.sample_batch(wo, u, c, unit, out)
    }
    fn reflectance_batch(
        &self,
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [Spectrum],
    ) {
        self.0.reflectance_batch(wo, c, u, out)
    }
    fn children(&self) -> &[Box<dyn Bsdf>] {
        self.0.children()
    }
    fn write_string(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.write_string(f)
    }
}

/// Run `f` on the instantiated tree with the GIL released, inside bbm's pool (one thread for
/// a tree with a Python-defined part, see [`crate::pool::python`]; this thread when `parallel`
/// is false: one work unit is not worth a hand-over); re-raise the first exception a Python
/// callback raised (with a note naming the call).
pub fn run<T: Send>(
    py: Python<'_>,
    node: &Node,
    what: &str,
    parallel: bool,
    f: impl FnOnce(&dyn Bsdf) -> T + Send,
) -> PyResult<T> {
    let errors = Arc::new(ErrorSlot::default());
    let bsdf = node
        .instantiate(&errors)
        .map_err(pyo3::exceptions::PyValueError::new_err)?;
    let out = if parallel {
        let pool = if node.has_python() {
            crate::pool::python()?
        } else {
            crate::pool::current()?
        };
        py.detach(|| pool.install(|| f(bsdf.as_ref())))
    } else {
        py.detach(|| f(bsdf.as_ref()))
    };
    drop(bsdf);
    if let Some(e) = errors.take() {
        let _ = e.add_note(py, format!("raised by a Python-defined BSDF during {what}"));
        return Err(e);
    }
    Ok(out)
}
