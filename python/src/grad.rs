//! `Bsdf.eval_grad` and `Bsdf.pdf_grad`: the library's exact derivatives ([`bbm::grad`]) as
//! numpy arrays, with the names of the inputs they are taken with respect to.

use crate::arrays::{broadcast, directions};
use crate::node::Node;
use bbm::bsdf::{Bsdf, Component, TransportMode};
use bbm::grad::{Differentiable, GradError};
use bbm::math::DVec3;
use bbm::tools::fit::space::{ModelTree, ParamSpace};
use bbm::Spectrum;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::borrow::Cow;
use std::sync::Arc;

/// The queried pairs and the model, ready for derivatives.
struct Query {
    bsdf: Arc<dyn Bsdf>,
    wi: Vec<DVec3>,
    wo: Vec<DVec3>,
    c: Component,
    mode: TransportMode,
}

impl Query {
    fn read(
        py: Python<'_>,
        node: &Node,
        wi: &Bound<'_, PyAny>,
        wo: &Bound<'_, PyAny>,
        component: &str,
        unit: &str,
    ) -> PyResult<Self> {
        let c = component.parse().map_err(PyValueError::new_err)?;
        let mode = unit.parse().map_err(PyValueError::new_err)?;
        let (i, o) = (directions(py, wi, "wi")?, directions(py, wo, "wo")?);
        let n = broadcast(&["wi", "wo"], &[i.len, o.len])?;
        let bsdf = node
            .instantiate(&Default::default())
            .map_err(PyValueError::new_err)?;
        // The policy of eval and pdf (bbm::query): unit vectors, finite.
        let used = |v: Cow<'_, [DVec3]>, name: &str| {
            bbm::query::directions(v, name)
                .map(Cow::into_owned)
                .map_err(|e| PyValueError::new_err(e.to_string()))
        };
        let (wi, wo) = (used(i.view(n)?, "wi")?, used(o.view(n)?, "wo")?);
        Ok(Query {
            bsdf,
            wi,
            wo,
            c,
            mode,
        })
    }

    /// `f(self, model, inputs)` with the GIL released, for a model that has derivatives;
    /// its result and the inputs' names.
    fn run<R: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&Self, &Differentiable, usize) -> Result<R, GradError> + Send,
    ) -> PyResult<(R, Vec<String>)> {
        let err = |e: GradError| PyValueError::new_err(e.to_string());
        let d = Differentiable::new(self.bsdf.as_ref()).map_err(err)?;
        let m = d.inputs().len();
        let r = py.detach(|| f(self, &d, m)).map_err(err)?;
        Ok((r, d.inputs().to_vec()))
    }
}

type Grads<'py> = (Bound<'py, PyAny>, Bound<'py, PyAny>, Vec<String>);

/// eval and its derivatives: values (N, 3), derivatives (N, P, 3), the P input names.
pub fn eval_grad<'py>(
    py: Python<'py>,
    node: &Node,
    wi: &Bound<'py, PyAny>,
    wo: &Bound<'py, PyAny>,
    component: &str,
    unit: &str,
) -> PyResult<Grads<'py>> {
    let q = Query::read(py, node, wi, wo, component, unit)?;
    let n = q.wi.len();
    let ((f, df), names) = q.run(py, |q, d, m| {
        let (mut f, mut df) = (vec![Spectrum::ZERO; n], vec![[0.0; 3]; n * m]);
        d.eval(&q.wi, &q.wo, q.c, q.mode, &mut f, &mut df)?;
        Ok((f, df))
    })?;
    let values = PyArray1::from_vec(py, f.iter().flat_map(|s| s.0).collect());
    let derivs = PyArray1::from_vec(py, df.into_iter().flatten().collect());
    let m = names.len();
    Ok((
        values.reshape([n, 3])?.into_any(),
        derivs.reshape([n, m, 3])?.into_any(),
        names,
    ))
}

/// pdf and its derivatives: values (N,), derivatives (N, P), the P input names.
pub fn pdf_grad<'py>(
    py: Python<'py>,
    node: &Node,
    wi: &Bound<'py, PyAny>,
    wo: &Bound<'py, PyAny>,
    component: &str,
    unit: &str,
) -> PyResult<Grads<'py>> {
    let q = Query::read(py, node, wi, wo, component, unit)?;
    let n = q.wi.len();
    let ((p, dp), names) = q.run(py, |q, d, m| {
        let (mut p, mut dp) = (vec![0.0; n], vec![0.0; n * m]);
        d.pdf(&q.wi, &q.wo, q.c, q.mode, &mut p, &mut dp)?;
        Ok((p, dp))
    })?;
    let m = names.len();
    Ok((
        PyArray1::from_vec(py, p).into_any(),
        PyArray1::from_vec(py, dp).reshape([n, m])?.into_any(),
        names,
    ))
}

/// The free numbers of a library model (the gradients' parameter inputs, in their order)
/// as a parameter space, or a TypeError for a composite with a Python-defined model.
fn space_of(node: &Node) -> PyResult<ParamSpace> {
    let Node::Native(b) = node else {
        return Err(PyTypeError::new_err(
            "parameter vectors apply to bbm models, not to composites with Python-defined models",
        ));
    };
    let tree =
        ModelTree::from_bsdf(b.as_ref()).map_err(|e| PyValueError::new_err(e.to_string()))?;
    ParamSpace::new(tree, &[]).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The names and values of the numbers that the derivatives are taken with respect to.
pub fn parameter_vector<'py>(
    py: Python<'py>,
    node: &Node,
) -> PyResult<(Vec<String>, Bound<'py, PyAny>)> {
    let space = space_of(node)?;
    let names = space.free.iter().map(|f| f.name.clone()).collect();
    Ok((names, PyArray1::from_vec(py, space.start()).into_any()))
}

/// The bounds of each number of [`parameter_vector`]: (lower, upper).
pub fn parameter_bounds<'py>(
    py: Python<'py>,
    node: &Node,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let space = space_of(node)?;
    let lower = space.free.iter().map(|f| f.lower).collect();
    let upper = space.free.iter().map(|f| f.upper).collect();
    Ok((
        PyArray1::from_vec(py, lower).into_any(),
        PyArray1::from_vec(py, upper).into_any(),
    ))
}

/// The model with its parameter vector replaced by `x` (same length and order as
/// [`parameter_vector`]); every number must be finite and within its bounds.
pub fn with_parameter_vector(node: &Node, x: Vec<f64>) -> PyResult<Arc<dyn Bsdf>> {
    let space = space_of(node)?;
    if x.len() != space.free.len() {
        return Err(PyValueError::new_err(format!(
            "the parameter vector has {} numbers where the model has {} ({})",
            x.len(),
            space.free.len(),
            space
                .free
                .iter()
                .map(|f| f.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    for (f, &v) in space.free.iter().zip(&x) {
        if !(v >= f.lower && v <= f.upper) {
            return Err(PyValueError::new_err(format!(
                "{} = {v} is outside its bounds [{}, {}]",
                f.name, f.lower, f.upper
            )));
        }
    }
    let b = space
        .build(&x)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(Arc::from(b))
}
