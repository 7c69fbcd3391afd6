//! A Python object as a [`Bsdf`]: any object with vectorised `eval`, `sample` and `pdf` (and
//! optionally `reflectance`) in bbm's conventions (see `bbm/_protocol.py` for the protocol).
//!
//! The batch methods call the object once per batch with numpy arrays; the single-query
//! methods are batches of one. Each call acquires the GIL (the thread that entered bbm has
//! released it, so rayon workers can). The first exception a callback raises is kept in the
//! run's [`ErrorSlot`]; from then on no Python code is called and every answer is NaN (no
//! sample), so that the tools' watch (bbm::tools::watch) stops a check at the failed batch,
//! and the binding re-raises the exception when the tool returns, so a failing model never
//! yields a verdict, an image or numbers.
//!
//! Without `reflectance`, the reflectance is derived from `eval`: π times the mean of
//! eval(ωₖ, wo) over the centres ωₖ of a fixed [`DERIVED_REFLECTANCE_STRATA`]² stratification
//! of the cosine-weighted hemisphere (a deterministic estimate of ∫ f cos θ dω).

use bbm::bsdf::{Bsdf, BsdfSample, Component, TransportMode};
use bbm::math::{warp, DVec3};
use bbm::params::ParamValue;
use bbm::Spectrum;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Strata per axis of the derived reflectance's cosine-weighted estimate.
pub const DERIVED_REFLECTANCE_STRATA: usize = 32;

/// `wo` per call of the derived reflectance (each brings STRATA² eval pairs).
const DERIVED_REFLECTANCE_CHUNK: usize = 256;

/// The first Python exception of one run.
#[derive(Default)]
pub struct ErrorSlot {
    failed: AtomicBool,
    first: Mutex<Option<PyErr>>,
}

impl ErrorSlot {
    pub fn failed(&self) -> bool {
        self.failed.load(Ordering::Acquire)
    }
    fn record(&self, e: PyErr) {
        let mut g = self.first.lock().unwrap_or_else(|p| p.into_inner());
        if g.is_none() {
            *g = Some(e);
        }
        self.failed.store(true, Ordering::Release);
    }
    /// The recorded exception, if any.
    pub fn take(&self) -> Option<PyErr> {
        self.first.lock().unwrap_or_else(|p| p.into_inner()).take()
    }
}

/// Whether a method takes `component` and `unit` (from its signature).
#[derive(Clone, Copy, Debug)]
struct Takes {
    component: bool,
    unit: bool,
}

/// The Python object and what its methods accept.
pub struct PyModel {
    pub obj: Py<PyAny>,
    /// `repr(obj)`, for messages and `str()`.
    pub label: String,
    eval: Takes,
    pdf: Takes,
    sample: Takes,
    reflectance: Option<Takes>,
}

impl fmt::Debug for PyModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "PyModel({})", self.label)
    }
}

fn takes(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Option<Takes>> {
    let Some(v) = d.get_item(key)? else {
        return Ok(None);
    };
    if v.is_none() {
        return Ok(None);
    }
    let (component, unit): (bool, bool) = v.extract()?;
    Ok(Some(Takes { component, unit }))
}

impl PyModel {
    /// Inspect an object (TypeError when it lacks a required method).
    pub fn new(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<PyModel> {
        let d = py
            .import("bbm._protocol")?
            .call_method1("describe", (obj,))?
            .cast_into::<PyDict>()?;
        let need = |k: &str| -> PyResult<Takes> {
            takes(&d, k)?.ok_or_else(|| PyValueError::new_err(format!("no {k}")))
        };
        Ok(PyModel {
            obj: obj.clone().unbind(),
            label: d
                .get_item("label")?
                .map(|l| l.extract())
                .transpose()?
                .unwrap_or_default(),
            eval: need("eval")?,
            pdf: need("pdf")?,
            sample: need("sample")?,
            reflectance: takes(&d, "reflectance")?,
        })
    }
}

/// A [`PyModel`] bound to the error slot of one run.
pub struct PythonBsdf {
    pub model: Arc<PyModel>,
    pub errors: Arc<ErrorSlot>,
}

impl fmt::Debug for PythonBsdf {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "PythonBsdf({})", self.model.label)
    }
}

fn dirs_array<'py>(py: Python<'py>, v: &[DVec3]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = v.iter().flat_map(|d| d.to_array()).collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape([v.len(), 3])?
        .into_any())
}

/// A callback's result as a float64 array of `shape` (a `(N,)` or `(N, 1)` result broadcasts
/// to `(N, 3)` for eval and reflectance: a grey model).
fn result_array<'py>(
    py: Python<'py>,
    what: &str,
    res: &Bound<'py, PyAny>,
    n: usize,
    width: Option<usize>,
) -> PyResult<Vec<f64>> {
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("ascontiguousarray", (res, "float64"))?
        .cast_into::<PyArrayDyn<f64>>()?;
    let shape = arr.shape().to_vec();
    let ok = match (width, shape.as_slice()) {
        (None, [m]) | (None, [m, 1]) => *m == n,
        (Some(w), [m, k]) => *m == n && (*k == w || *k == 1),
        (Some(_), [m]) => *m == n,
        _ => false,
    };
    if !ok {
        let want = match width {
            Some(w) => format!("({n}, {w}) or ({n},)"),
            None => format!("({n},)"),
        };
        return Err(PyValueError::new_err(format!(
            "{what} returned an array of shape {}, expected {want}",
            crate::arrays::shape_text(&shape)
        )));
    }
    let ro = arr.readonly();
    let flat = crate::arrays::contiguous(&ro)?;
    Ok(match width {
        Some(w) if flat.len() == n => flat
            .iter()
            .flat_map(|&v| std::iter::repeat_n(v, w))
            .collect(),
        _ => flat.to_vec(),
    })
}

impl PythonBsdf {
    /// Call `method` with positional arrays and the keywords it takes; record a failure.
    fn call<T>(
        &self,
        method: &str,
        t: Takes,
        c: Component,
        unit: TransportMode,
        args: impl for<'py> FnOnce(Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>>,
        read: impl for<'py> FnOnce(Python<'py>, &Bound<'py, PyAny>) -> PyResult<T>,
    ) -> Option<T> {
        if self.errors.failed() {
            return None;
        }
        let r = Python::attach(|py| -> PyResult<Option<T>> {
            if self.errors.failed() {
                return Ok(None);
            }
            let kw = PyDict::new(py);
            if t.component {
                kw.set_item("component", c.name())?;
            }
            if t.unit {
                kw.set_item("unit", unit.name())?;
            }
            let args = PyTuple::new(py, args(py)?)?;
            let res = self
                .model
                .obj
                .bind(py)
                .call_method(method, args, Some(&kw))?;
            read(py, &res).map(Some).inspect_err(|e| {
                let note = format!("in the result of {}.{method}", self.model.label);
                let _ = e.add_note(py, note);
            })
        });
        r.unwrap_or_else(|e| {
            self.errors.record(e);
            None
        })
    }

    fn derived_reflectance(
        &self,
        wo: &[DVec3],
        c: Component,
        unit: TransportMode,
        out: &mut [Spectrum],
    ) {
        let s = DERIVED_REFLECTANCE_STRATA;
        let dirs: Vec<DVec3> = (0..s * s)
            .map(|k| {
                let u = [
                    ((k / s) as f64 + 0.5) / s as f64,
                    ((k % s) as f64 + 0.5) / s as f64,
                ];
                warp::cosine_hemisphere(u)
            })
            .collect();
        for (wo, out) in wo
            .chunks(DERIVED_REFLECTANCE_CHUNK)
            .zip(out.chunks_mut(DERIVED_REFLECTANCE_CHUNK))
        {
            let wi: Vec<DVec3> = wo.iter().flat_map(|_| dirs.iter().copied()).collect();
            let wo_rep: Vec<DVec3> = wo
                .iter()
                .flat_map(|&o| std::iter::repeat_n(o, dirs.len()))
                .collect();
            let mut f = vec![Spectrum::ZERO; wi.len()];
            self.eval_batch(&wi, &wo_rep, c, unit, &mut f);
            for (r, f) in out.iter_mut().zip(f.chunks(dirs.len())) {
                let sum: Spectrum = f.iter().copied().sum();
                *r = sum * (std::f64::consts::PI / dirs.len() as f64);
            }
        }
    }
}

fn sample_from(wi: [f64; 3], pdf: f64, component: Component) -> Option<BsdfSample> {
    let d = DVec3::from(wi);
    // A failed draw is reported as a zero (or non-finite) direction.
    if !d.is_finite() || d == DVec3::ZERO {
        return None;
    }
    Some(BsdfSample {
        direction: d,
        pdf,
        component,
    })
}

fn components(py: Python<'_>, v: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<Component>> {
    let flat = result_array(py, "sample's component", v, n, None)?;
    flat.iter()
        .map(|&b| {
            u8::try_from(b as i64)
                .ok()
                .filter(|_| b.fract() == 0.0)
                .and_then(Component::from_bits)
                .ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "a sampled component must be 0 (none), 1 (diffuse), 2 (specular) or 3 (all), got {b}"
                    ))
                })
        })
        .collect()
}

impl Bsdf for PythonBsdf {
    fn name(&self) -> &'static str {
        "Python"
    }
    /// Each call crosses into Python and numpy: as few as the tools allow.
    fn preferred_batch(&self) -> usize {
        1 << 16
    }
    fn param_values(&self) -> Vec<ParamValue> {
        vec![]
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        let mut out = [Spectrum::ZERO];
        self.eval_batch(&[wi], &[wo], c, unit, &mut out);
        out[0]
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        let mut out = [None];
        self.sample_batch(&[wo], &[u], c, unit, &mut out);
        out[0]
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> f64 {
        let mut out = [0.0];
        self.pdf_batch(&[wi], &[wo], c, unit, &mut out);
        out[0]
    }
    fn reflectance(&self, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        let mut out = [Spectrum::ZERO];
        self.reflectance_batch(&[wo], c, unit, &mut out);
        out[0]
    }

    fn eval_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        unit: TransportMode,
        out: &mut [Spectrum],
    ) {
        out.fill(Spectrum::ZERO);
        if out.is_empty() {
            return;
        }
        let n = out.len();
        let got = self.call(
            "eval",
            self.model.eval,
            c,
            unit,
            |py| Ok(vec![dirs_array(py, wi)?, dirs_array(py, wo)?]),
            |py, r| result_array(py, "eval", r, n, Some(3)),
        );
        match got {
            Some(v) => {
                for (o, f) in out.iter_mut().zip(v.chunks(3)) {
                    *o = Spectrum::new(f[0], f[1], f[2]);
                }
            }
            None => out.fill(Spectrum::splat(f64::NAN)),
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
        out.fill(0.0);
        if out.is_empty() {
            return;
        }
        let n = out.len();
        let got = self.call(
            "pdf",
            self.model.pdf,
            c,
            unit,
            |py| Ok(vec![dirs_array(py, wi)?, dirs_array(py, wo)?]),
            |py, r| result_array(py, "pdf", r, n, None),
        );
        match got {
            Some(v) => out.copy_from_slice(&v),
            None => out.fill(f64::NAN),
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
        out.fill(None);
        if out.is_empty() {
            return;
        }
        let n = out.len();
        let got = self.call(
            "sample",
            self.model.sample,
            c,
            unit,
            |py| {
                let flat: Vec<f64> = u.iter().flatten().copied().collect();
                let u = PyArray1::from_vec(py, flat).reshape([n, 2])?.into_any();
                Ok(vec![dirs_array(py, wo)?, u])
            },
            |py, r| {
                let parts: Vec<Bound<'_, PyAny>> = r.try_iter()?.collect::<PyResult<_>>()?;
                if !(2..=3).contains(&parts.len()) {
                    return Err(PyValueError::new_err(
                        "sample must return (wi, pdf) or (wi, pdf, component)",
                    ));
                }
                let wi = result_array(py, "sample's wi", &parts[0], n, Some(3))?;
                let pdf = result_array(py, "sample's pdf", &parts[1], n, None)?;
                let comp = match parts.get(2) {
                    Some(p) => components(py, p, n)?,
                    None => vec![c; n],
                };
                Ok((wi, pdf, comp))
            },
        );
        if let Some((wi, pdf, comp)) = got {
            for (k, o) in out.iter_mut().enumerate() {
                *o = sample_from([wi[3 * k], wi[3 * k + 1], wi[3 * k + 2]], pdf[k], comp[k]);
            }
        }
    }

    fn reflectance_batch(
        &self,
        wo: &[DVec3],
        c: Component,
        unit: TransportMode,
        out: &mut [Spectrum],
    ) {
        out.fill(Spectrum::ZERO);
        if out.is_empty() {
            return;
        }
        let Some(t) = self.model.reflectance else {
            return self.derived_reflectance(wo, c, unit, out);
        };
        let n = out.len();
        let got = self.call(
            "reflectance",
            t,
            c,
            unit,
            |py| Ok(vec![dirs_array(py, wo)?]),
            |py, r| result_array(py, "reflectance", r, n, Some(3)),
        );
        match got {
            Some(v) => {
                for (o, f) in out.iter_mut().zip(v.chunks(3)) {
                    *o = Spectrum::new(f[0], f[1], f[2]);
                }
            }
            None => out.fill(Spectrum::splat(f64::NAN)),
        }
    }

    fn write_string(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "<python {}>", self.model.label)
    }
}
