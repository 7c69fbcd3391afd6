//! bbm's errors as Python exceptions. The classes live in `bbm/errors.py`:
//! `BsdfError` (base), `BsdfSyntaxError(BsdfError, ValueError)` for a description that does not
//! import, with the CLI's rustc-style caret text as its message; `BsdfWarning` for the
//! importer's warnings. Usage errors are ValueError, file errors OSError (FileNotFoundError
//! and so on, with the file name).

use bbm::error::Error;
use bbm::importer::{ImportError, Warning};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("bbm.errors")?.getattr(name)
}

/// A `BsdfSyntaxError` carrying the rendered text and its parts.
fn syntax_error(py: Python<'_>, e: &ImportError) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let d = &e.0;
        let text = e.to_string();
        let (line, column) = match d.span {
            Some(s) => {
                let (l, c) = d.line_col(s.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        let kw = PyDict::new(py);
        kw.set_item("message", &d.message)?;
        kw.set_item("source", &*d.source)?;
        kw.set_item("origin", &d.origin)?;
        kw.set_item("line", line)?;
        kw.set_item("column", column)?;
        kw.set_item("help", d.help.clone())?;
        let exc = class(py, "BsdfSyntaxError")?.call((text.trim_end(),), Some(&kw))?;
        Ok(PyErr::from_value(exc))
    };
    build().unwrap_or_else(|err| err)
}

/// The Python exception for a library error.
pub fn to_py(py: Python<'_>, e: Error) -> PyErr {
    match e {
        Error::Import(ie) => syntax_error(py, &ie),
        Error::Io { path, source } => {
            let errno = source.raw_os_error().unwrap_or(0);
            let msg = source.to_string();
            PyOSError::new_err((errno, msg, path.display().to_string()))
        }
        Error::Usage(m) | Error::Input(m) => PyValueError::new_err(m),
        Error::UnknownImporter(u) => PyValueError::new_err(u.to_string()),
        other => match class(py, "BsdfError") {
            Ok(c) => PyErr::from_type(
                c.cast_into().expect("an exception class"),
                other.to_string(),
            ),
            Err(err) => err,
        },
    }
}

/// Issue the importer's warnings as `bbm.BsdfWarning`s.
pub fn warn(py: Python<'_>, warnings: &[Warning]) -> PyResult<()> {
    if warnings.is_empty() {
        return Ok(());
    }
    let category = class(py, "BsdfWarning")?;
    let warn = py.import("warnings")?.getattr("warn")?;
    for w in warnings {
        warn.call1((w.to_string().trim_end(), &category, 3))?;
    }
    Ok(())
}

/// `Result<T, bbm::Error>` → `PyResult<T>`.
pub trait IntoPy<T> {
    fn py_err(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> IntoPy<T> for Result<T, Error> {
    fn py_err(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_py(py, e))
    }
}
