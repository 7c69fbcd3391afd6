//! Parameter values and the registry, to and from Python.

use bbm::params::{format_number, ParamSpec, ParamValue};
use bbm::registry::Registry;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyString, PyTuple};

/// A count given from Python (threads, samples, sizes): an int of at least 0. A negative
/// int is a ValueError (not the OverflowError of a conversion to an unsigned type), as is
/// one beyond 64 bits; anything else (a bool, a float) a TypeError.
pub fn count(v: &Bound<'_, PyAny>, name: &str) -> PyResult<usize> {
    let not_int = || {
        PyTypeError::new_err(format!(
            "{name} must be an int, got {}",
            v.get_type()
                .name()
                .map_or_else(|_| "?".into(), |n| n.to_string())
        ))
    };
    if v.is_instance_of::<PyBool>() {
        return Err(not_int());
    }
    // Anything an index can be (int, numpy integers), through operator.index.
    let i = v
        .py()
        .import("operator")?
        .call_method1("index", (v,))
        .map_err(|_| not_int())?;
    match i.extract::<i64>() {
        Ok(n) if n >= 0 => usize::try_from(n)
            .map_err(|_| PyValueError::new_err(format!("{name} = {n} is too large"))),
        Ok(n) => Err(PyValueError::new_err(format!(
            "{name} must be at least 0, got {n}"
        ))),
        Err(_) => Err(PyValueError::new_err(format!(
            "{name} = {} is out of range",
            i.str()?
        ))),
    }
}

/// An optional count ([`count`]; None stays None).
pub fn opt_count(v: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<usize>> {
    v.filter(|v| !v.is_none())
        .map(|v| count(v, name))
        .transpose()
}

/// A value as Python sees it: float, tuple of floats, pair of RGB tuples, str or bool.
pub fn value_to_py<'py>(py: Python<'py>, v: &ParamValue) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        ParamValue::Scalar(x) => x.into_pyobject(py)?.into_any(),
        ParamValue::Vec2(a) | ParamValue::Complex(a) => PyTuple::new(py, a)?.into_any(),
        ParamValue::Rgb(a) => PyTuple::new(py, a)?.into_any(),
        ParamValue::ComplexRgb(p) | ParamValue::RgbPair(p) => {
            PyTuple::new(py, [PyTuple::new(py, p[0])?, PyTuple::new(py, p[1])?])?.into_any()
        }
        ParamValue::Text(s) => PyString::new(py, s).into_any(),
        ParamValue::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        // A dependent parameter the model computes (not given): None, as it is not printed.
        ParamValue::Computed(_) => py.None().into_bound(py),
    })
}

fn opt_value<'py>(py: Python<'py>, v: &Option<ParamValue>) -> PyResult<Bound<'py, PyAny>> {
    match v {
        Some(v) => value_to_py(py, v),
        None => Ok(py.None().into_bound(py)),
    }
}

/// One parameter table entry (and, when given, its value) as a dict for `bbm.Param`.
pub fn param_dict<'py>(
    py: Python<'py>,
    s: &ParamSpec,
    value: Option<&ParamValue>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", s.name)?;
    d.set_item("kind", s.kind.id())?;
    d.set_item(
        "value",
        match value {
            Some(v) => value_to_py(py, v)?,
            None => opt_value(py, &s.default)?,
        },
    )?;
    d.set_item("default", opt_value(py, &s.default)?)?;
    d.set_item("lower", opt_value(py, &s.lower)?)?;
    d.set_item("upper", opt_value(py, &s.upper)?)?;
    d.set_item("flags", PyTuple::new(py, s.flags.tags())?)?;
    d.set_item("typical", s.typical)?;
    d.set_item("description", s.description)?;
    Ok(d)
}

/// Every registered model as dicts for `bbm.ModelInfo`, sorted by name.
#[pyfunction]
pub fn models(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let reg = Registry::global().map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let out = PyList::empty(py);
    for m in reg.models() {
        let d = PyDict::new(py);
        d.set_item("name", m.name)?;
        d.set_item("description", m.description)?;
        d.set_item("citation", m.citation)?;
        let params = m
            .params
            .iter()
            .map(|s| param_dict(py, s, None))
            .collect::<PyResult<Vec<_>>>()?;
        d.set_item("params", params)?;
        d.set_item("takes_models", m.takes_children)?;
        d.set_item("reciprocal", m.reciprocal)?;
        d.set_item("importance_samples_eval", m.importance_samples_eval)?;
        d.set_item("anisotropic", m.anisotropic)?;
        d.set_item("transmission", m.transmission)?;
        out.append(d)?;
    }
    Ok(out)
}

/// A Python value written in BBM's string syntax (numbers, nested lists, quoted text), so
/// that `with_params` goes through the importer and is validated exactly like a string.
pub fn value_text(v: &Bound<'_, PyAny>) -> PyResult<String> {
    // Only composites (which with_params refuses) have switches today.
    if v.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err("a parameter value cannot be a bool"));
    }
    if let Ok(s) = v.cast::<PyString>() {
        let s = s.to_str()?;
        return match (s.contains('"'), s.contains('\'')) {
            (false, _) if !s.contains('\n') => Ok(format!("\"{s}\"")),
            (true, false) if !s.contains('\n') => Ok(format!("'{s}'")),
            _ => Err(PyValueError::new_err(
                "a text parameter cannot contain both quote characters or a newline",
            )),
        };
    }
    let is_sequence = v.hasattr("__len__")? && v.hasattr("__iter__")?;
    let zero_dim = v.hasattr("ndim")? && v.getattr("ndim")?.extract::<usize>().ok() == Some(0);
    if is_sequence && !zero_dim {
        let items = v
            .try_iter()?
            .map(|i| value_text(&i?))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(format!("[{}]", items.join(", ")));
    }
    match v.extract::<f64>() {
        Ok(x) => Ok(format_number(x)),
        Err(_) => Err(PyTypeError::new_err(format!(
            "a parameter value must be a number, a sequence of numbers or a str, got {}",
            v.get_type().name()?
        ))),
    }
}
