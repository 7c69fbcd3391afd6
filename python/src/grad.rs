//! `Bsdf.eval_grad` and `Bsdf.pdf_grad`: the library's exact derivatives ([`bbm::grad`]) as
//! numpy arrays, with the names of the inputs they are taken with respect to.

use crate::arrays::{broadcast, directions};
use crate::node::Node;
use bbm::bsdf::{Bsdf, Component, TransportMode};
use bbm::grad::{Differentiable, GradError};
use bbm::math::DVec3;
use bbm::Spectrum;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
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
        Ok(Query {
            bsdf,
            wi: i.view(n)?.into_owned(),
            wo: o.view(n)?.into_owned(),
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
