//! `bbm._bbm`: the Python extension module of the `bbm` package, a thin pyo3 layer over the bbm
//! library. Every model, check, plot and render is the library's own code; this crate only
//! converts arrays and values, releases the GIL around the Rust work, runs it on a rayon pool
//! of fixed work units, and adapts Python objects into [`bbm::Bsdf`]s
//! ([`python_bsdf::PythonBsdf`]). The Python side (`bbm/__init__.py`) re-exports it with
//! result classes, exceptions and typed stubs; its constants (the checks, the lobe codes, the
//! parameter kinds) come from the library through this module.

mod arrays;
mod errors;
mod grad;
mod node;
mod pool;
mod pyclass;
mod python_bsdf;
mod tools;
mod values;

use pyo3::prelude::*;
use pyo3::types::PyTuple;

#[pymodule]
fn _bbm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<pyclass::PyBsdf>()?;
    m.add_function(wrap_pyfunction!(pyclass::parse, m)?)?;
    m.add_function(wrap_pyfunction!(pyclass::aggregate, m)?)?;
    m.add_function(wrap_pyfunction!(pyclass::as_bsdf, m)?)?;
    m.add_function(wrap_pyfunction!(values::models, m)?)?;
    m.add_function(wrap_pyfunction!(tools::render_sphere, m)?)?;
    m.add_function(wrap_pyfunction!(tools::plot, m)?)?;
    m.add_function(wrap_pyfunction!(tools::check, m)?)?;
    m.add_function(wrap_pyfunction!(pool::set_num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(pool::get_num_threads, m)?)?;
    let py = m.py();
    m.add("CHECKS", PyTuple::new(py, bbm::tools::check::CHECKS)?)?;
    m.add("NONE", bbm::bsdf::Component::NONE.bits())?;
    m.add("DIFFUSE", bbm::bsdf::Component::DIFFUSE.bits())?;
    m.add("SPECULAR", bbm::bsdf::Component::SPECULAR.bits())?;
    m.add("ALL", bbm::bsdf::Component::ALL.bits())?;
    let kinds = bbm::params::ParamKind::ALL.map(|k| k.id());
    m.add("PARAM_KINDS", PyTuple::new(py, kinds)?)?;
    m.add("WORK_UNIT", pool::PYTHON_UNIT)?;
    m.add(
        "DERIVED_REFLECTANCE_STRATA",
        python_bsdf::DERIVED_REFLECTANCE_STRATA,
    )?;
    Ok(())
}
