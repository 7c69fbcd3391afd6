//! numpy arrays in and out: validated (real dtype, shape `(N, k)` or `(k,)`), copied into
//! Rust vectors before the GIL is released (so Python code cannot change them mid-run), and
//! broadcast like numpy (a single row against N rows).

use bbm::math::DVec3;
use bbm::Spectrum;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use std::borrow::Cow;

/// Rows of `k` numbers read from an array argument; `single` when it was one-dimensional.
pub struct Rows<const K: usize> {
    pub rows: Vec<[f64; K]>,
    pub single: bool,
}

/// Convert to a float64 ndarray, refusing what is not real numbers (bool, complex, object,
/// strings) with a TypeError that names the argument.
pub fn float_array<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (obj,)).map_err(|e| {
        PyTypeError::new_err(format!("{name} must be an array of real numbers: {e}"))
    })?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        let dtype = arr.getattr("dtype")?.str()?.to_string();
        return Err(PyTypeError::new_err(format!(
            "{name} must be an array of real numbers, got dtype {dtype}"
        )));
    }
    // C order, so that the rows are read as one slice (no copy when they already are).
    let arr = np.call_method1("ascontiguousarray", (arr, "float64"))?;
    Ok(arr.cast_into::<PyArrayDyn<f64>>()?)
}

/// Read `(N, K)` or `(K,)` rows.
pub fn rows<const K: usize>(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<Rows<K>> {
    let arr = float_array(py, obj, name)?;
    let shape = arr.shape().to_vec();
    let ro = arr.readonly();
    let (single, n) = match shape.as_slice() {
        [k] if *k == K => (true, 1),
        [n, k] if *k == K => (false, *n),
        _ => {
            return Err(PyValueError::new_err(format!(
                "{name} must have shape (N, {K}) or ({K},), got {}",
                shape_text(&shape)
            )))
        }
    };
    let flat = contiguous(&ro)?;
    debug_assert_eq!(flat.len(), n * K);
    let rows = flat
        .chunks_exact(K)
        .map(|c| std::array::from_fn(|j| c[j]))
        .collect();
    Ok(Rows { rows, single })
}

/// The numbers of a C-contiguous array, in order.
pub fn contiguous<'a>(ro: &'a numpy::PyReadonlyArrayDyn<'_, f64>) -> PyResult<&'a [f64]> {
    ro.as_slice()
        .map_err(|e| PyValueError::new_err(format!("array is not contiguous: {e}")))
}

pub fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// A directions argument `(N, 3)` or `(3,)`, read in place (C-contiguous float64).
pub struct Dirs<'py> {
    ro: PyReadonlyArrayDyn<'py, f64>,
    pub len: usize,
    pub single: bool,
}

/// Read a directions argument.
pub fn directions<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<Dirs<'py>> {
    let arr = float_array(py, obj, name)?;
    let shape = arr.shape().to_vec();
    let (single, len) = match shape.as_slice() {
        [3] => (true, 1),
        [n, 3] => (false, *n),
        _ => {
            return Err(PyValueError::new_err(format!(
                "{name} must have shape (N, 3) or (3,), got {}",
                shape_text(&shape)
            )))
        }
    };
    Ok(Dirs {
        ro: arr.readonly(),
        len,
        single,
    })
}

impl Dirs<'_> {
    /// The directions broadcast to n: the array's own memory when it can be (DVec3 is
    /// `repr(C)` over three f64), a copy for a repeated single row or a misaligned buffer.
    pub fn view(&self, n: usize) -> PyResult<Cow<'_, [DVec3]>> {
        let flat = contiguous(&self.ro)?;
        let read = |i: usize| DVec3::new(flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]);
        if self.len == 1 && n != 1 {
            return Ok(Cow::Owned(vec![read(0); n]));
        }
        if flat.as_ptr().align_offset(std::mem::align_of::<DVec3>()) != 0 {
            return Ok(Cow::Owned((0..self.len).map(read).collect()));
        }
        // SAFETY: 3·len contiguous, aligned f64 are len DVec3 (repr(C) {x, y, z}); the
        // readonly borrow keeps the array alive and unwritable by Rust while `self` lives.
        Ok(Cow::Borrowed(unsafe {
            std::slice::from_raw_parts(flat.as_ptr().cast::<DVec3>(), self.len)
        }))
    }
}

/// Broadcast several row sets to one length (each has N rows or one row, numpy's rule) and
/// tell whether every argument was a single row (then results drop the leading axis).
pub fn broadcast(names: &[&str], lens: &[usize]) -> PyResult<usize> {
    let n = lens.iter().copied().find(|&l| l != 1).unwrap_or(1);
    for (name, &l) in names.iter().zip(lens) {
        if l != n && l != 1 {
            let all: Vec<String> = names
                .iter()
                .zip(lens)
                .map(|(a, l)| format!("{a} has {l}"))
                .collect();
            return Err(PyValueError::new_err(format!(
                "cannot broadcast {name}: the arguments have different numbers of rows ({})",
                all.join(", ")
            )));
        }
    }
    Ok(n)
}

/// Row `k` of a set broadcast to length n.
#[inline]
pub fn at<T: Copy>(v: &[T], k: usize) -> T {
    if v.len() == 1 {
        v[0]
    } else {
        v[k]
    }
}

/// A new `(n, 3)` float64 array (or `(3,)` when `single`) and its buffer as spectra, to be
/// filled with the GIL released (nothing else can see the array before it is returned).
pub fn spectra_buffer<'py>(
    py: Python<'py>,
    n: usize,
    single: bool,
) -> PyResult<(Bound<'py, PyAny>, &'py mut [Spectrum])> {
    let arr = PyArray1::<f64>::zeros(py, [3 * n], false);
    // SAFETY: the array is new, contiguous and not shared; Spectrum is repr(transparent) over
    // [f64; 3], so 3n f64 are n spectra.
    let spectra = unsafe {
        let s = arr.as_slice_mut().expect("a new array is contiguous");
        std::slice::from_raw_parts_mut(s.as_mut_ptr().cast::<Spectrum>(), n)
    };
    let shaped = if single {
        arr.reshape([3])?.into_any()
    } else {
        arr.reshape([n, 3])?.into_any()
    };
    Ok((shaped, spectra))
}

/// `(N, 3)` (or `(3,)`) float64 array from flat numbers.
pub fn vec3_out<'py>(py: Python<'py>, flat: Vec<f64>, single: bool) -> PyResult<Bound<'py, PyAny>> {
    let n = flat.len() / 3;
    let a = PyArray1::from_vec(py, flat);
    Ok(if single {
        a.reshape([3])?.into_any()
    } else {
        a.reshape([n, 3])?.into_any()
    })
}

/// `(N,)` float64 array (a Python float when `single`).
pub fn scalars_out<'py>(py: Python<'py>, v: Vec<f64>, single: bool) -> PyResult<Bound<'py, PyAny>> {
    Ok(if single {
        pyo3::types::PyFloat::new(py, v[0]).into_any()
    } else {
        PyArray1::from_vec(py, v).into_any()
    })
}

/// A unit direction from a 3-vector argument of a tool (light, view): finite, not zero.
pub fn unit_vector(py: Python<'_>, obj: &Bound<'_, PyAny>, name: &str) -> PyResult<DVec3> {
    let r = rows::<3>(py, obj, name)?;
    if !r.single {
        return Err(PyValueError::new_err(format!(
            "{name} must be one direction of shape (3,)"
        )));
    }
    let v = DVec3::from(r.rows[0]);
    if !v.is_finite() || v.length_squared() == 0.0 {
        return Err(PyValueError::new_err(format!(
            "{name} must be a finite, non-zero direction, got [{}, {}, {}]",
            v.x, v.y, v.z
        )));
    }
    Ok(v.normalize())
}
