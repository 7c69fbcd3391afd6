//! The tools as functions: the library's `render_sphere`, `plot` and checks, with the CLI's
//! validation, on any BSDF-like argument; images come back as `(height, width, 3)` float64
//! arrays (row 0 at the top), check results as the data of the CLI's `--json`.

use crate::arrays::unit_vector;
use crate::errors::IntoPy;
use crate::node::run;
use crate::pyclass::node_of;
use bbm::image::Image;
use bbm::tools::check::{canonical_check, catalogue, run_check, CheckArgs, Options};
use bbm::tools::plot::{PlotKind, PlotOptions};
use bbm::tools::progress::Progress;
use bbm::tools::render::RenderOptions;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;

fn image_out<'py>(py: Python<'py>, img: &Image) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = img.pixels().iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape([img.height(), img.width(), 3])?
        .into_any())
}

/// render_sphere(bsdf, width=512, height=512, light=(0, 0, 1)) -> (height, width, 3): the
/// `render-sphere` image (radiance, linear).
#[pyfunction]
#[pyo3(signature = (bsdf, width = 512, height = 512, light = None))]
pub fn render_sphere<'py>(
    py: Python<'py>,
    bsdf: &Bound<'py, PyAny>,
    width: usize,
    height: usize,
    light: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let node = node_of(bsdf)?;
    bbm::cli::check_size(width, height).py_err(py)?;
    let light = match light {
        Some(l) => unit_vector(py, l, "light")?,
        None => bbm::math::DVec3::Z,
    };
    let opts = RenderOptions {
        width,
        height,
        light,
    };
    let img = run(py, &node, "render_sphere", true, |b| {
        bbm::tools::render::render_sphere(b, &opts, &Progress::hidden())
    })?;
    image_out(py, &img)
}

/// plot(bsdf, kind, width=512, height=256, view=(0, 0, 1), samples=1, scale=1, mask_zero=False,
/// seed=1) -> (height, width, 3): the `plot` image of kind "eval", "pdf" or "sample".
#[pyfunction]
#[pyo3(signature = (bsdf, kind, width = 512, height = 256, view = None, samples = 1, scale = 1.0, mask_zero = false, seed = bbm::tools::plot::DEFAULT_SEED))]
#[allow(clippy::too_many_arguments)]
pub fn plot<'py>(
    py: Python<'py>,
    bsdf: &Bound<'py, PyAny>,
    kind: &str,
    width: usize,
    height: usize,
    view: Option<&Bound<'py, PyAny>>,
    samples: u64,
    scale: f64,
    mask_zero: bool,
    seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    let node = node_of(bsdf)?;
    let kind = match kind.to_ascii_lowercase().as_str() {
        "eval" => PlotKind::Eval,
        "pdf" => PlotKind::Pdf,
        "sample" => PlotKind::Sample,
        _ => {
            return Err(PyValueError::new_err(format!(
                "unknown plot kind `{kind}` (expected eval, pdf or sample)"
            )))
        }
    };
    let view = match view {
        Some(v) => unit_vector(py, v, "view")?,
        None => bbm::math::DVec3::Z,
    };
    let opts = PlotOptions {
        kind,
        width,
        height,
        view,
        samples,
        scale,
        mask_zero,
        seed,
    };
    bbm::cli::check_plot_options(&opts).py_err(py)?;
    let img = run(py, &node, "plot", true, |b| {
        bbm::tools::plot::plot(b, &opts, &Progress::hidden())
    })?;
    image_out(py, &img)
}

/// check(bsdf, test, **options) -> JSON text of the result (wrapped by `bbm.check` into
/// `CheckResult` / `CheckSuite`). Options are the CLI's, validated by the library.
#[pyfunction]
#[pyo3(signature = (bsdf, test, *, samples = None, theta = None, phi = None, trials = None, pdf_samples = None, max_error = None, importance_sampling = false, check_below_horizon = false, sample_sphere = false, include_zero_pdf_samples = false, significance = 0.01, seed = 1, plot = None, reciprocal = None))]
#[allow(clippy::too_many_arguments)]
pub fn check(
    py: Python<'_>,
    bsdf: &Bound<'_, PyAny>,
    test: &str,
    samples: Option<usize>,
    theta: Option<usize>,
    phi: Option<usize>,
    trials: Option<usize>,
    pdf_samples: Option<usize>,
    max_error: Option<usize>,
    importance_sampling: bool,
    check_below_horizon: bool,
    sample_sphere: bool,
    include_zero_pdf_samples: bool,
    significance: f64,
    seed: u64,
    plot: Option<PathBuf>,
    reciprocal: Option<bool>,
) -> PyResult<String> {
    let node = node_of(bsdf)?;
    let args = CheckArgs {
        samples,
        theta,
        phi,
        trials,
        pdf_samples,
        max_error,
        importance_sampling: Some(importance_sampling),
        check_below_horizon: Some(check_below_horizon),
        sample_sphere: Some(sample_sphere),
        include_zero_pdf_samples: Some(include_zero_pdf_samples),
        significance: Some(significance),
        plot,
        ..CheckArgs::default()
    };
    let mut opts = Options::from_args(&args, seed).py_err(py)?;
    opts.reciprocal = reciprocal;
    let name = test.to_string();
    let all = canonical_check(test) == Some("all");
    let json = run(
        py,
        &node,
        "check",
        true,
        move |b| -> bbm::error::Result<serde_json::Value> {
            let bsdf_name = bbm::bsdf::to_bsdf_string(b);
            if all {
                let reports = catalogue::run_model(b, &opts)?;
                let passed = reports.iter().all(|r| r.passed());
                Ok(serde_json::json!({
                    "bsdf": bsdf_name,
                    "passed": passed,
                    "checks": reports.iter().map(|r| r.json()).collect::<Vec<_>>(),
                }))
            } else {
                Ok(run_check(&name, b, &opts)?.json())
            }
        },
    )?
    .py_err(py)?;
    Ok(json.to_string())
}
