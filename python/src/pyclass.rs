//! The `bbm.Bsdf` class: vectorised eval / pdf / sample / reflectance, introspection,
//! `with_params`, string round trip and pickling; `bbm.parse`, `bbm.Aggregate`.

use crate::arrays::Dirs;
use crate::arrays::{at, broadcast, directions, rows, scalars_out, spectra_buffer, vec3_out};
use crate::errors::{warn, IntoPy};
use crate::node::{run, Node};
use crate::pool::{fill, fill_into, PYTHON_UNIT};
use crate::python_bsdf::PyModel;
use crate::values::{param_dict, value_text};
use bbm::bsdf::{to_bsdf_string, BsdfSample, Component, TransportMode};
use bbm::importer::{select_importer_from_env, BsdfImporter, StringImporter};
use bbm::math::DVec3;
use bbm::registry::Registry;
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::borrow::Cow;
use std::sync::Arc;

/// A BSDF: a bbm model (from `bbm.parse`) or a composite of models, some of which may be
/// Python objects (from `bbm.Aggregate`).
#[pyclass(name = "Bsdf", module = "bbm", frozen)]
pub struct PyBsdf {
    pub node: Node,
}

fn component(s: &str) -> PyResult<Component> {
    s.parse().map_err(PyValueError::new_err)
}

fn unit(s: &str) -> PyResult<TransportMode> {
    s.parse().map_err(PyValueError::new_err)
}

/// The tree of any BSDF-like argument: a `bbm.Bsdf`, or a Python object with `eval`,
/// `sample` and `pdf`.
pub fn node_of(obj: &Bound<'_, PyAny>) -> PyResult<Node> {
    if let Ok(b) = obj.cast::<PyBsdf>() {
        return Ok(b.get().node.clone());
    }
    Ok(Node::Python(Arc::new(PyModel::new(obj.py(), obj)?)))
}

fn wrap(py: Python<'_>, node: Node) -> PyResult<Py<PyBsdf>> {
    Py::new(py, PyBsdf { node })
}

/// Parse a BSDF description: a BSDF string, JSON (with `importer="json"`), `@FILE` (the
/// description is the file's contents) or `FILE.fit:MATERIAL` / `NAME:MATERIAL` (a fitted
/// material). `importer=None` uses `BBM_DEFAULT_BSDF_IMPORTER` or the compiled-in default,
/// like the CLI. Errors are `bbm.BsdfSyntaxError` with the CLI's text; warnings
/// `bbm.BsdfWarning`.
#[pyfunction]
#[pyo3(signature = (text, importer = None))]
pub fn parse(py: Python<'_>, text: &str, importer: Option<&str>) -> PyResult<Py<PyBsdf>> {
    let imp =
        select_importer_from_env(importer).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let imported = py
        .detach(|| bbm::bsdf_arg::load_bsdf(text, imp))
        .py_err(py)?;
    warn(py, &imported.warnings)?;
    wrap(py, Node::Native(Arc::from(imported.bsdf)))
}

/// `Aggregate(*models)`: the sum of models (bbm's `Aggregate`), any of which may be a Python
/// object in bbm's conventions.
#[pyfunction(name = "Aggregate")]
#[pyo3(signature = (*models))]
pub fn aggregate(py: Python<'_>, models: &Bound<'_, PyTuple>) -> PyResult<Py<PyBsdf>> {
    let reg = Registry::global()
        .ok()
        .and_then(|r| r.get("Aggregate"))
        .ok_or_else(|| PyRuntimeError::new_err("Aggregate is not registered"))?;
    if models.is_empty() {
        return Err(PyValueError::new_err("Aggregate needs at least one model"));
    }
    let children = models
        .iter()
        .map(|m| node_of(&m))
        .collect::<PyResult<Vec<_>>>()?;
    wrap(
        py,
        Node::composite(reg, children).map_err(PyValueError::new_err)?,
    )
}

/// Wrap any BSDF-like object as a `bbm.Bsdf` (a `bbm.Bsdf` is returned as is).
#[pyfunction]
pub fn as_bsdf(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<Py<PyBsdf>> {
    if let Ok(b) = obj.cast::<PyBsdf>() {
        return Ok(b.clone().unbind());
    }
    wrap(py, node_of(obj)?)
}

/// A Python value for a node (the object itself for a Python-defined model).
fn node_object(py: Python<'_>, n: &Node) -> PyResult<Py<PyAny>> {
    Ok(match n {
        Node::Python(m) => m.obj.clone_ref(py),
        other => wrap(py, other.clone())?.into_any(),
    })
}

fn sample_out<'py>(
    py: Python<'py>,
    s: &[Option<BsdfSample>],
    single: bool,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let mut wi = Vec::with_capacity(3 * s.len());
    let mut pdf = Vec::with_capacity(s.len());
    let mut comp = Vec::with_capacity(s.len());
    for x in s {
        match x {
            Some(x) => {
                wi.extend(x.direction.to_array());
                pdf.push(x.pdf);
                comp.push(x.component.bits());
            }
            None => {
                wi.extend([0.0; 3]);
                pdf.push(0.0);
                comp.push(0);
            }
        }
    }
    let comp_out = if single {
        comp[0].into_pyobject(py)?.into_any()
    } else {
        PyArray1::from_vec(py, comp).into_any()
    };
    Ok((
        vec3_out(py, wi, single)?,
        scalars_out(py, pdf, single)?,
        comp_out,
    ))
}

/// The arguments of a query on (wi, wo) pairs, validated and broadcast.
struct Pairs<'py> {
    c: Component,
    u: TransportMode,
    wi: Dirs<'py>,
    wo: Dirs<'py>,
    n: usize,
    single: bool,
}

impl<'py> Pairs<'py> {
    fn read(
        py: Python<'py>,
        wi: &Bound<'py, PyAny>,
        wo: &Bound<'py, PyAny>,
        component: &str,
        unit: &str,
    ) -> PyResult<Self> {
        let (c, u) = (self::component(component)?, self::unit(unit)?);
        let (wi, wo) = (directions(py, wi, "wi")?, directions(py, wo, "wo")?);
        let n = broadcast(&["wi", "wo"], &[wi.len, wo.len])?;
        let single = wi.single && wo.single;
        Ok(Pairs {
            c,
            u,
            wi,
            wo,
            n,
            single,
        })
    }
}

/// Directions as a query uses them.
type Used<'a> = Cow<'a, [DVec3]>;

/// The directions of a query on pairs as used by the policy `bbm eval` shares
/// ([`bbm::query`]): unit vectors, finite, subnormal components taken as 0.
fn checked<'a>(py: Python<'_>, wi: Used<'a>, wo: Used<'a>) -> PyResult<(Used<'a>, Used<'a>)> {
    Ok((
        bbm::query::directions(wi, "wi").py_err(py)?,
        bbm::query::directions(wo, "wo").py_err(py)?,
    ))
}

impl PyBsdf {
    fn string(&self) -> PyResult<String> {
        match &self.node {
            Node::Native(b) => Ok(to_bsdf_string(b.as_ref())),
            n => {
                let b = n
                    .instantiate(&Default::default())
                    .map_err(PyValueError::new_err)?;
                Ok(to_bsdf_string(b.as_ref()))
            }
        }
    }
}

#[pymethods]
impl PyBsdf {
    /// eval_grad(wi, wo, component="all", unit="radiance") -> (values (N, 3), derivatives
    /// (N, P, 3), names): eval and its exact derivatives with respect to the P inputs named
    /// in `names` (the parameters `bbm fit` moves, then wi.x .. wo.z).
    #[pyo3(signature = (wi, wo, component = "all", unit = "radiance"))]
    fn eval_grad<'py>(
        &self,
        py: Python<'py>,
        wi: &Bound<'py, PyAny>,
        wo: &Bound<'py, PyAny>,
        component: &str,
        unit: &str,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Vec<String>)> {
        crate::grad::eval_grad(py, &self.node, wi, wo, component, unit)
    }

    /// pdf_grad(wi, wo, component="all", unit="radiance") -> (values (N,), derivatives
    /// (N, P), names): the pdf and its exact derivatives (inputs as in `eval_grad`).
    #[pyo3(signature = (wi, wo, component = "all", unit = "radiance"))]
    fn pdf_grad<'py>(
        &self,
        py: Python<'py>,
        wi: &Bound<'py, PyAny>,
        wo: &Bound<'py, PyAny>,
        component: &str,
        unit: &str,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Vec<String>)> {
        crate::grad::pdf_grad(py, &self.node, wi, wo, component, unit)
    }

    /// parameter_vector() -> (names, values): the numbers that the derivatives of
    /// `eval_grad`/`pdf_grad` are taken with respect to (the numbers `bbm fit` moves, the
    /// model's then its children's), with their current values.
    fn parameter_vector<'py>(&self, py: Python<'py>) -> PyResult<(Vec<String>, Bound<'py, PyAny>)> {
        crate::grad::parameter_vector(py, &self.node)
    }

    /// parameter_bounds() -> (lower, upper): the bounds of the numbers of
    /// `parameter_vector` (BBM's bounds; ±3.4e38 where a number is unbounded).
    fn parameter_bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        crate::grad::parameter_bounds(py, &self.node)
    }

    /// with_parameter_vector(values) -> Bsdf: a copy with those numbers set (the order of
    /// `parameter_vector`); each must be finite and within its bounds (ValueError otherwise).
    fn with_parameter_vector(&self, py: Python<'_>, values: Vec<f64>) -> PyResult<Py<PyBsdf>> {
        let b = crate::grad::with_parameter_vector(&self.node, values)?;
        wrap(py, Node::Native(b))
    }

    /// eval(wi, wo, component="all", unit="radiance") -> (N, 3) (or (3,) for single
    /// directions): the BSDF without the cosine, for transport from -wi to wo.
    #[pyo3(signature = (wi, wo, component = "all", unit = "radiance"))]
    fn eval<'py>(
        &self,
        py: Python<'py>,
        wi: &Bound<'py, PyAny>,
        wo: &Bound<'py, PyAny>,
        component: &str,
        unit: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = Pairs::read(py, wi, wo, component, unit)?;
        let (n, c, u) = (q.n, q.c, q.u);
        let (wi, wo) = checked(py, q.wi.view(n)?, q.wo.view(n)?)?;
        let (arr, out) = spectra_buffer(py, n, q.single)?;
        run(py, &self.node, "eval", n > PYTHON_UNIT, |b| {
            fill_into(out, |r, o| b.eval_batch(&wi[r.clone()], &wo[r], c, u, o))
        })?;
        Ok(arr)
    }

    /// pdf(wi, wo, component="all", unit="radiance") -> (N,): the solid-angle density with
    /// which sample(wo) draws wi.
    #[pyo3(signature = (wi, wo, component = "all", unit = "radiance"))]
    fn pdf<'py>(
        &self,
        py: Python<'py>,
        wi: &Bound<'py, PyAny>,
        wo: &Bound<'py, PyAny>,
        component: &str,
        unit: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = Pairs::read(py, wi, wo, component, unit)?;
        let (n, c, u) = (q.n, q.c, q.u);
        let (wi, wo) = checked(py, q.wi.view(n)?, q.wo.view(n)?)?;
        let out = run(py, &self.node, "pdf", n > PYTHON_UNIT, |b| {
            fill(n, |r, o: &mut [f64]| {
                b.pdf_batch(&wi[r.clone()], &wo[r], c, u, o)
            })
        })?;
        scalars_out(py, out, q.single)
    }

    /// sample(wo, u, component="all", unit="radiance") -> (wi (N, 3), pdf (N,), component
    /// (N,) uint8): draws wi for wo from u in [0, 1]² (shape (N, 2)). A failed draw gives
    /// wi = 0, pdf = 0, component = 0; components are 1 diffuse, 2 specular.
    #[pyo3(signature = (wo, u, component = "all", unit = "radiance"))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        wo: &Bound<'py, PyAny>,
        u: &Bound<'py, PyAny>,
        component: &str,
        unit: &str,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (c, un) = (self::component(component)?, self::unit(unit)?);
        let (wo, u) = (directions(py, wo, "wo")?, rows::<2>(py, u, "u")?);
        let n = broadcast(&["wo", "u"], &[wo.len, u.rows.len()])?;
        let single = wo.single && u.single;
        let wo = bbm::query::directions(wo.view(n)?, "wo").py_err(py)?;
        let mut u: Vec<[f64; 2]> = (0..n).map(|k| at(&u.rows, k)).collect();
        bbm::query::uniform_pairs(&mut u, "u").py_err(py)?;
        let out = run(py, &self.node, "sample", n > PYTHON_UNIT, |b| {
            fill(n, |r, o: &mut [Option<BsdfSample>]| {
                b.sample_batch(&wo[r.clone()], &u[r], c, un, o)
            })
        })?;
        sample_out(py, &out, single)
    }

    /// reflectance(wo, component="all", unit="radiance") -> (N, 3): the model's approximate
    /// directional albedo (what Aggregate weights its children by).
    #[pyo3(signature = (wo, component = "all", unit = "radiance"))]
    fn reflectance<'py>(
        &self,
        py: Python<'py>,
        wo: &Bound<'py, PyAny>,
        component: &str,
        unit: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (c, u) = (self::component(component)?, self::unit(unit)?);
        let wo = directions(py, wo, "wo")?;
        let (n, single) = (wo.len, wo.single);
        let wo = bbm::query::directions(wo.view(n)?, "wo").py_err(py)?;
        let (arr, out) = spectra_buffer(py, n, single)?;
        run(py, &self.node, "reflectance", n > PYTHON_UNIT, |b| {
            fill_into(out, |r, o| b.reflectance_batch(&wo[r], c, u, o))
        })?;
        Ok(arr)
    }

    /// The registered model name ("Aggregate" for composites, "Python" for a wrapped object).
    #[getter]
    fn name(&self) -> PyResult<String> {
        Ok(match &self.node {
            Node::Native(b) => b.name().to_string(),
            Node::Python(_) => "Python".into(),
            Node::Composite { model, .. } => model.name.to_string(),
        })
    }

    /// The parameters in table order: name -> bbm.Param (value, default, bounds, flags, ...).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        let Node::Native(b) = &self.node else {
            return Ok(out);
        };
        let Some(reg) = Registry::global().ok().and_then(|r| r.get(b.name())) else {
            return Ok(out);
        };
        let param = py.import("bbm._types")?.getattr("Param")?;
        let values = b.param_values();
        for (s, v) in reg.params.iter().zip(&values) {
            let d = param_dict(py, s, Some(v))?;
            out.set_item(s.name, param.call((), Some(&d))?)?;
        }
        Ok(out)
    }

    /// Child models of a composite (bbm.Bsdf or the Python objects given), else ().
    #[getter]
    fn children<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let kids: Vec<Py<PyAny>> = match &self.node {
            Node::Composite { children, .. } => children
                .iter()
                .map(|c| node_object(py, c))
                .collect::<PyResult<_>>()?,
            Node::Native(b) => b
                .children()
                .iter()
                .map(|c| {
                    // A library composite's children print and parse back exactly.
                    let s = to_bsdf_string(c.as_ref());
                    StringImporter
                        .import(&s)
                        .map(|i| Node::Native(Arc::from(i.bsdf)))
                        .map_err(|e| PyValueError::new_err(e.to_string()))
                        .and_then(|n| node_object(py, &n))
                })
                .collect::<PyResult<_>>()?,
            Node::Python(_) => vec![],
        };
        PyTuple::new(py, kids)
    }

    /// True when a Python-defined model is part of this BSDF.
    #[getter]
    fn python_defined(&self) -> bool {
        self.node.has_python()
    }

    /// A copy with some parameters changed, validated by the importer exactly like a BSDF
    /// string (unknown names, wrong shapes, out-of-bounds warnings).
    #[pyo3(signature = (**changes))]
    fn with_params(
        &self,
        py: Python<'_>,
        changes: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Py<PyBsdf>> {
        let Node::Native(b) = &self.node else {
            return Err(PyTypeError::new_err(
                "with_params applies to bbm models, not to composites with Python-defined models",
            ));
        };
        let reg = Registry::global()
            .ok()
            .and_then(|r| r.get(b.name()))
            .ok_or_else(|| {
                PyTypeError::new_err(format!("`{}` is not a registered model", b.name()))
            })?;
        if reg.takes_children {
            return Err(PyTypeError::new_err(format!(
                "`{}` takes models, not parameters",
                reg.name
            )));
        }
        let mut given: Vec<(String, String)> = vec![];
        if let Some(ch) = changes {
            for (k, v) in ch.iter() {
                given.push((k.extract()?, value_text(&v)?));
            }
        }
        let mut args: Vec<String> = vec![];
        for (s, v) in reg.params.iter().zip(b.param_values()) {
            match given.iter().position(|(k, _)| k == s.name) {
                Some(i) => {
                    let (k, t) = given.remove(i);
                    args.push(format!("{k} = {t}"));
                }
                // A computed (not given) dependent stays not given.
                None if v.is_computed() => {}
                None => args.push(format!("{} = {v}", s.name)),
            }
        }
        // Names the table lacks go last, for the importer to reject with its suggestions.
        args.extend(given.into_iter().map(|(k, t)| format!("{k} = {t}")));
        let text = format!("{}({})", reg.name, args.join(", "));
        let imported = StringImporter
            .import(&text)
            .map_err(bbm::error::Error::Import)
            .py_err(py)?;
        warn(py, &imported.warnings)?;
        wrap(py, Node::Native(Arc::from(imported.bsdf)))
    }

    fn __str__(&self) -> PyResult<String> {
        self.string()
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let s = self.string()?;
        Ok(match &self.node {
            Node::Native(_) => format!("bbm.parse({})", pyo3::types::PyString::new(py, &s).repr()?),
            _ => format!("<bbm.Bsdf {s}>"),
        })
    }

    /// Pickling: library models through their string, composites through their children.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let bbm = py.import("bbm")?;
        match &self.node {
            Node::Native(_) => Ok((bbm.getattr("parse")?, PyTuple::new(py, [self.string()?])?)),
            Node::Python(m) => Ok((
                bbm.getattr("as_bsdf")?,
                PyTuple::new(py, [m.obj.clone_ref(py)])?,
            )),
            Node::Composite { children, .. } => {
                let kids = children
                    .iter()
                    .map(|c| node_object(py, c))
                    .collect::<PyResult<Vec<_>>>()?;
                Ok((bbm.getattr("Aggregate")?, PyTuple::new(py, kids)?))
            }
        }
    }
}
