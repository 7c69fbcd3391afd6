//! The tools as functions: the library's `render_sphere`, `plot` and checks on any BSDF-like
//! argument, with the options structs the CLI builds (each validates itself); images come
//! back as `(height, width, 3)` float64 arrays (row 0 at the top), check results as the
//! CLI's `--json` data with the CLI's text and verdicts beside it.

use crate::arrays::unit_vector;
use crate::errors::IntoPy;
use crate::node::run;
use crate::pyclass::node_of;
use crate::values::opt_count;
use bbm::image::Image;
use bbm::tools::check::{
    canonical_check, catalogue, run_check, suite_json, suite_text, AdjointOptions, AllOptions,
    CheckResult, PdfIntOptions, PdfOptions, ReciprocityOptions, ReflectanceOptions, SampleOptions,
};
use bbm::tools::plot::{PlotKind, PlotOptions};
use bbm::tools::progress::Progress;
use bbm::tools::render::RenderOptions;
use bbm::tools::watch::{counted, Tally};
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

/// The counts of a render's or plot's BSDF values: nothing when all were finite and not
/// negative, else a `bbm.BsdfValueWarning`, or with `strict` a ValueError (as `--strict`).
fn report_values(py: Python<'_>, t: &Tally, what: &str, strict: bool) -> PyResult<()> {
    if t.clean() {
        return Ok(());
    }
    if strict {
        return Err(t.strict_error(what)).py_err(py);
    }
    let category = py.import("bbm.errors")?.getattr("BsdfValueWarning")?;
    let text = t.warning(what);
    let text = text.strip_prefix("warning: ").unwrap_or(&text).to_string();
    py.import("warnings")?
        .getattr("warn")?
        .call1((text, category, 2))?;
    Ok(())
}

/// render_sphere(bsdf, width=512, height=512, light=(0, 0, 1), strict=False) -> (height,
/// width, 3): the `render-sphere` image (radiance, linear). Negative or non-finite BSDF values
/// give a `bbm.BsdfValueWarning` with their count, or with `strict` a ValueError.
#[pyfunction]
#[pyo3(signature = (bsdf, width = None, height = None, light = None, strict = false))]
pub fn render_sphere<'py>(
    py: Python<'py>,
    bsdf: &Bound<'py, PyAny>,
    width: Option<&Bound<'py, PyAny>>,
    height: Option<&Bound<'py, PyAny>>,
    light: Option<&Bound<'py, PyAny>>,
    strict: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let node = node_of(bsdf)?;
    let mut opts = RenderOptions {
        width: opt_count(width, "width")?.unwrap_or(512),
        height: opt_count(height, "height")?.unwrap_or(512),
        light: bbm::math::DVec3::Z,
    };
    opts.validate().py_err(py)?;
    if let Some(l) = light {
        opts.light = unit_vector(py, l, "light")?;
    }
    let (img, tally) = run(py, &node, "render_sphere", true, |b| {
        counted(b, |b| {
            bbm::tools::render::render_sphere(b, &opts, &Progress::hidden())
        })
    })?;
    report_values(py, &tally, "render_sphere", strict)?;
    image_out(py, &img)
}

/// plot(bsdf, kind, width=512, height=256, view=(0, 0, 1), samples=1, scale=1, mask_zero=False,
/// seed=1, strict=False) -> (height, width, 3): the `plot` image of kind "eval", "pdf" or
/// "sample"; negative or non-finite BSDF values as in `render_sphere`.
#[pyfunction]
#[pyo3(signature = (bsdf, kind, width = None, height = None, view = None, samples = None, scale = 1.0, mask_zero = false, seed = bbm::tools::plot::DEFAULT_SEED, strict = false))]
#[allow(clippy::too_many_arguments)]
pub fn plot<'py>(
    py: Python<'py>,
    bsdf: &Bound<'py, PyAny>,
    kind: &str,
    width: Option<&Bound<'py, PyAny>>,
    height: Option<&Bound<'py, PyAny>>,
    view: Option<&Bound<'py, PyAny>>,
    samples: Option<&Bound<'py, PyAny>>,
    scale: f64,
    mask_zero: bool,
    seed: u64,
    strict: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let width = opt_count(width, "width")?.unwrap_or(512);
    let height = opt_count(height, "height")?.unwrap_or(256);
    let samples = opt_count(samples, "samples")?.unwrap_or(1) as u64;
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
    opts.validate().py_err(py)?;
    let (img, tally) = run(py, &node, "plot", true, |b| {
        counted(b, |b| bbm::tools::plot::plot(b, &opts, &Progress::hidden()))
    })?;
    report_values(py, &tally, "plot", strict)?;
    image_out(py, &img)
}

/// Every check's options from the Python keywords (the CLI's, with Python names): each
/// check takes those it knows (`theta`: reflectance's out directions, sample's θ bins).
#[allow(clippy::too_many_arguments)]
fn check_options(
    samples: Option<usize>,
    theta: Option<usize>,
    phi: Option<usize>,
    trials: Option<usize>,
    pdf_samples: Option<usize>,
    max_error: Option<usize>,
    flags: [bool; 4],
    significance: f64,
    seed: u64,
    plot: Option<PathBuf>,
    reciprocal: Option<bool>,
) -> AllOptions {
    let [importance_sampling, check_below_horizon, sample_sphere, include_zero_pdf_samples] = flags;
    AllOptions {
        reflectance: ReflectanceOptions {
            samples,
            directions: theta,
            importance_sampling,
            significance,
            seed,
        },
        reciprocity: ReciprocityOptions {
            samples,
            reciprocal,
            seed,
        },
        adjoint: AdjointOptions {
            samples,
            reciprocal,
            seed,
        },
        pdf: PdfOptions {
            samples,
            max_error,
            check_below_horizon,
            sample_sphere,
            seed,
        },
        pdf_int: PdfIntOptions {
            samples,
            trials,
            sample_sphere,
            significance,
            seed,
        },
        sample: SampleOptions {
            samples,
            theta_bins: theta,
            phi_bins: phi,
            trials,
            pdf_samples,
            sample_sphere,
            include_zero_pdf_samples,
            significance,
            seed,
            plot,
        },
    }
}

/// What `bbm.CheckResult` wraps: the CLI's `--json` object, the CLI's text (after its
/// `Using BSDF` line) and each criterion's line and verdict, all as the library makes them.
fn result_envelope(r: &CheckResult) -> serde_json::Value {
    serde_json::json!({
        "json": r.json(),
        "text": r.text(),
        "criteria": r.criteria.iter().map(|c| serde_json::json!({
            "line": c.line(), "passed": c.passed(),
        })).collect::<Vec<_>>(),
    })
}

/// What `bbm.CheckSuite` wraps: `check all --json`, the text of `check all` and each check's
/// envelope.
fn suite_envelope(bsdf: &str, results: &[CheckResult]) -> serde_json::Value {
    serde_json::json!({
        "json": suite_json(bsdf, results),
        "text": suite_text(results),
        "checks": results.iter().map(result_envelope).collect::<Vec<_>>(),
    })
}

/// check(bsdf, test, **options) -> JSON text of the result's envelope (wrapped by
/// `bbm.check` into `CheckResult` / `CheckSuite`). Options are the CLI's, validated by the
/// library.
#[pyfunction]
#[pyo3(signature = (bsdf, test, *, samples = None, theta = None, phi = None, trials = None, pdf_samples = None, max_error = None, importance_sampling = false, check_below_horizon = false, sample_sphere = false, include_zero_pdf_samples = false, significance = 0.01, seed = 1, plot = None, reciprocal = None))]
#[allow(clippy::too_many_arguments)]
pub fn check(
    py: Python<'_>,
    bsdf: &Bound<'_, PyAny>,
    test: &str,
    samples: Option<&Bound<'_, PyAny>>,
    theta: Option<&Bound<'_, PyAny>>,
    phi: Option<&Bound<'_, PyAny>>,
    trials: Option<&Bound<'_, PyAny>>,
    pdf_samples: Option<&Bound<'_, PyAny>>,
    max_error: Option<&Bound<'_, PyAny>>,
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
    let flags = [
        importance_sampling,
        check_below_horizon,
        sample_sphere,
        include_zero_pdf_samples,
    ];
    let opts = check_options(
        opt_count(samples, "samples")?,
        opt_count(theta, "theta")?,
        opt_count(phi, "phi")?,
        opt_count(trials, "trials")?,
        opt_count(pdf_samples, "pdf_samples")?,
        opt_count(max_error, "max_error")?,
        flags,
        significance,
        seed,
        plot,
        reciprocal,
    );
    opts.check_values().py_err(py)?;
    let name = test.to_string();
    let all = canonical_check(test) == Some("all");
    let json = run(
        py,
        &node,
        "check",
        true,
        move |b| -> bbm::error::Result<serde_json::Value> {
            if all {
                let results = catalogue::run_model(b, &opts)?;
                Ok(suite_envelope(&bbm::bsdf::to_bsdf_string(b), &results))
            } else {
                Ok(result_envelope(&run_check(&name, b, &opts)?))
            }
        },
    )?
    .py_err(py)?;
    Ok(json.to_string())
}
