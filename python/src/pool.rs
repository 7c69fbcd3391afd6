//! The rayon pool the package runs on, and the fixed work units it splits batches into.
//!
//! A batch of N queries is cut into units of [`PYTHON_UNIT`] consecutive queries; each unit is
//! one `*_batch` call on the model. Every query's result depends only on its own inputs, so the
//! output is bit-identical for any number of threads (the tools seed their random streams per
//! work unit, as the CLI does).

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use rayon::prelude::*;
use std::ops::Range;
use std::sync::{Arc, Mutex};

/// Queries per work unit (and per call into a Python-defined model's method).
pub use bbm::stream::PYTHON_UNIT;

static POOL: Mutex<Option<Arc<rayon::ThreadPool>>> = Mutex::new(None);

fn build(threads: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("bbm-{i}"))
        .build()
        .map(Arc::new)
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start {threads} threads: {e}")))
}

/// The pool (built on first use with rayon's default size: `RAYON_NUM_THREADS` or one thread
/// per core).
pub fn current() -> PyResult<Arc<rayon::ThreadPool>> {
    let mut g = POOL.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(p) = g.as_ref() {
        return Ok(p.clone());
    }
    let p = build(0)?;
    *g = Some(p.clone());
    Ok(p)
}

/// The pool of work that calls Python (a BSDF with a Python-defined part): one thread. The
/// GIL serialises the callbacks anyway, and threads contending for it only add hand-overs;
/// results are the same for any thread count.
pub fn python() -> PyResult<Arc<rayon::ThreadPool>> {
    static ONE: Mutex<Option<Arc<rayon::ThreadPool>>> = Mutex::new(None);
    let mut g = ONE.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(p) = g.as_ref() {
        return Ok(p.clone());
    }
    let p = build(1)?;
    *g = Some(p.clone());
    Ok(p)
}

/// Use `n` threads from now on (0: rayon's default). Results do not depend on it. Bounded
/// like the CLI's `--threads` (at most [`bbm::limits::MAX_THREADS`]); a negative or larger
/// number is a ValueError.
#[pyfunction]
pub fn set_num_threads(n: &Bound<'_, PyAny>) -> PyResult<()> {
    let n = crate::values::count(n, "set_num_threads")?;
    let max = bbm::limits::MAX_THREADS;
    if n > max {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "set_num_threads({n}) is more than bbm runs ({max} at most, as the CLI's --threads; \
             0 gives one per core)"
        )));
    }
    let p = build(n)?;
    *POOL.lock().unwrap_or_else(|e| e.into_inner()) = Some(p);
    Ok(())
}

/// The number of threads bbm's work runs on.
#[pyfunction]
pub fn get_num_threads() -> PyResult<usize> {
    Ok(current()?.current_num_threads())
}

/// `out[k]` for k in 0..n, computed by `f(range, out[range])` over fixed work units in
/// parallel (call inside the pool).
pub fn fill<T: Clone + Default + Send>(
    n: usize,
    f: impl Fn(Range<usize>, &mut [T]) + Sync,
) -> Vec<T> {
    let mut out = vec![T::default(); n];
    fill_into(&mut out, f);
    out
}

/// [`fill`] into a given buffer.
pub fn fill_into<T: Send>(out: &mut [T], f: impl Fn(Range<usize>, &mut [T]) + Sync) {
    if out.len() <= PYTHON_UNIT {
        return f(0..out.len(), out);
    }
    out.par_chunks_mut(PYTHON_UNIT)
        .enumerate()
        .for_each(|(k, o)| {
            let start = k * PYTHON_UNIT;
            f(start..start + o.len(), o)
        });
}
