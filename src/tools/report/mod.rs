//! `bbm report BSDF... -o DIR`: everything about one or more BSDFs, side by side, in one
//! self-contained `DIR/index.html` with its images and SVG charts beside it (no network
//! needed to view it):
//!
//! - sphere renders under a head-on, a 45° and a grazing light (one exposure per light);
//! - eval, pdf and sample lat-long plots at three views in false colour, one colour scale per
//!   row (pdf and sample share theirs), and the pdf − sample difference (diverging);
//! - in-plane polar plots of eval·cos θ_i for several incidence angles, every BSDF on the same
//!   axes ([`polar`]);
//! - directional albedo against θ: cubature with its error estimate, and `reflectance()`
//!   ([`albedo`]);
//! - the verdicts and figures of `bbm check all`, the wasted-sample fraction
//!   ([`crate::tools::wasted`]) and each model's parameters, defaults, bounds and paper.
//!
//! The directory is built in a temporary directory beside `DIR` and renamed into place
//! ([`crate::files::write_dir_atomic`]), so a failed or interrupted run leaves no half-written
//! report. `--json` adds `DIR/report.json` with the figures as data.

pub mod albedo;
pub mod charts;
pub mod html;
pub mod polar;

use crate::bsdf::{to_bsdf_string, Bsdf};
use crate::error::{Error, Result};
use crate::image::colormap::ColorMap;
use crate::image::{DisplayOptions, Image, Layout, Transform};
use crate::tools::check::CheckResult;
use crate::tools::plot::{PlotKind, PlotOptions};
use crate::tools::progress::Progress;
use crate::tools::render::RenderOptions;
use crate::tools::wasted::Waste;
use crate::tools::Context;
use std::path::{Path, PathBuf};

/// The file that marks a directory as a bbm report (an earlier report is replaced).
pub const MARKER: &str = ".bbm-report";

/// Most BSDFs in one report.
pub const MAX_BSDFS: usize = 12;

/// Lights of the sphere renders: name and angle from the view (toward +x in camera space).
pub const LIGHTS: [(&str, f64); 3] = [("head-on", 0.0), ("45°", 45.0), ("grazing 80°", 80.0)];

/// Views (degrees from the normal, φ = 0) of the lat-long plots.
pub const VIEWS_DEG: [f64; 3] = [0.0, 45.0, 75.0];

/// Draws per view for the wasted-sample fraction.
pub const WASTE_DRAWS: usize = 200_000;

/// A `report` run (checked by [`ReportConfig::validate`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ReportConfig {
    pub bsdfs: Vec<String>,
    pub output: PathBuf,
    pub samples: u64,
    pub plot_width: usize,
    pub render_size: usize,
    pub json: bool,
}

fn in_range(name: &str, v: u64, lo: u64, hi: u64) -> Result<()> {
    if v < lo || v > hi {
        return Err(Error::Usage(format!(
            "{name} must lie in [{lo}, {hi}], got {v}"
        )));
    }
    Ok(())
}

impl ReportConfig {
    /// Check the options (counts and sizes within bounds) before any work.
    pub fn validate(&self) -> Result<()> {
        if self.bsdfs.len() > MAX_BSDFS {
            return Err(Error::Usage(format!(
                "a report compares at most {MAX_BSDFS} BSDFs side by side, got {}",
                self.bsdfs.len()
            )));
        }
        in_range("--samples", self.samples, 1, 1024)?;
        in_range("--plot-width", self.plot_width as u64, 64, 2048)?;
        in_range("--render-size", self.render_size as u64, 32, 2048)
    }

    /// The memory the figures take at once (f64 images of every row), generously.
    pub fn memory_needed(&self) -> u64 {
        let px = std::mem::size_of::<[f64; 3]>() as u64 + 40;
        let plot = (self.plot_width * self.plot_width / 2) as u64;
        let render = (self.render_size * self.render_size) as u64;
        let per_bsdf = (4 * VIEWS_DEG.len() as u64 * plot + LIGHTS.len() as u64 * render) * px;
        per_bsdf * self.bsdfs.len() as u64 + plot * 8 * 64
    }
}

/// One BSDF of the report.
pub struct Subject {
    /// The argument as given.
    pub arg: String,
    /// `A`, `B`, ...: the column's name.
    pub letter: String,
    pub bsdf: Box<dyn Bsdf>,
}

impl Subject {
    /// The BSDF's string form.
    pub fn string(&self) -> String {
        to_bsdf_string(self.bsdf.as_ref())
    }
    /// `A: ngan_ward:alum-bronze` (the argument shortened to 48 characters).
    pub fn label(&self) -> String {
        let mut s: String = self.arg.chars().take(48).collect();
        if s.len() < self.arg.len() {
            s.push('…');
        }
        format!("{}: {}", self.letter, s)
    }
}

/// A row of images that share one display transform (one per BSDF).
pub struct Row {
    /// File stem (`eval-45`) and title (`eval · cos, view θ = 45°`).
    pub key: String,
    pub title: String,
    pub display: DisplayOptions,
    pub layout: Layout,
    pub images: Vec<Image>,
}

/// Everything a report shows, computed.
pub struct Figures {
    pub renders: Vec<Row>,
    /// Per view: eval, pdf, sample, pdf − sample.
    pub plots: Vec<[Row; 4]>,
    /// Per incidence angle, per BSDF.
    pub polar: Vec<Vec<polar::Curve>>,
    /// Per BSDF.
    pub albedo: Vec<Vec<albedo::AlbedoPoint>>,
    pub checks: Vec<Vec<CheckResult>>,
    pub wasted: Vec<Vec<Waste>>,
}

/// Progress units of one BSDF.
fn units_per_bsdf() -> u64 {
    (LIGHTS.len() + 3 * VIEWS_DEG.len() + polar::INCIDENCE_DEG.len() + 3) as u64
}

/// The light toward +x at `deg` from the view, camera space.
pub fn light_dir(deg: f64) -> crate::math::DVec3 {
    let t = deg.to_radians();
    crate::math::DVec3::new(t.sin(), 0.0, t.cos())
}

/// Compute every figure of the report.
pub fn compute(
    subjects: &[Subject],
    cfg: &ReportConfig,
    seed: u64,
    bar: &Progress,
) -> Result<Figures> {
    let renders = LIGHTS
        .iter()
        .map(|&(name, deg)| render_row(subjects, cfg, name, deg, bar))
        .collect();
    let plots = VIEWS_DEG
        .iter()
        .map(|&v| plot_rows(subjects, cfg, seed, v, bar))
        .collect();
    let polar = polar::INCIDENCE_DEG
        .iter()
        .map(|&ti| {
            subjects
                .iter()
                .map(|s| {
                    let c = polar::curve(s.bsdf.as_ref(), ti);
                    bar.inc(1);
                    c
                })
                .collect()
        })
        .collect();
    let mut albedo = vec![];
    let mut checks = vec![];
    let mut wasted = vec![];
    let opts = crate::tools::check::AllOptions::default()
        .with_seed_and_significance(seed, crate::tools::check::options::DEFAULT_SIGNIFICANCE);
    for s in subjects {
        albedo.push(albedo::curve(s.bsdf.as_ref()));
        bar.inc(1);
        checks.push(crate::tools::check::catalogue::run_model(
            s.bsdf.as_ref(),
            &opts,
        )?);
        bar.inc(1);
        let w = VIEWS_DEG
            .iter()
            .map(|&v| crate::tools::wasted::wasted(s.bsdf.as_ref(), v, WASTE_DRAWS, seed))
            .collect();
        wasted.push(w);
        bar.inc(1);
    }
    Ok(Figures {
        renders,
        plots,
        polar,
        albedo,
        checks,
        wasted,
    })
}

/// The sphere renders of every BSDF under one light (`deg` from the view).
fn render_row(
    subjects: &[Subject],
    cfg: &ReportConfig,
    name: &str,
    deg: f64,
    bar: &Progress,
) -> Row {
    let o = RenderOptions {
        width: cfg.render_size,
        height: cfg.render_size,
        light: light_dir(deg),
    };
    let images = subjects
        .iter()
        .map(|s| {
            let img = crate::tools::render::render_sphere(s.bsdf.as_ref(), &o, &Progress::hidden());
            bar.inc(1);
            img
        })
        .collect();
    Row {
        key: format!("render-{}", deg as u32),
        title: format!("{name} light"),
        display: DisplayOptions::TRUE_COLOUR,
        layout: Layout::Picture,
        images,
    }
}

/// The four rows of one view: eval, pdf, sample (pdf and sample on one scale, set when the
/// page is written) and their difference.
fn plot_rows(
    subjects: &[Subject],
    cfg: &ReportConfig,
    seed: u64,
    view_deg: f64,
    bar: &Progress,
) -> [Row; 4] {
    let mut o = PlotOptions::new(PlotKind::Eval);
    o.width = cfg.plot_width;
    o.height = cfg.plot_width / 2;
    o.samples = cfg.samples;
    o.seed = seed;
    o.view = crate::math::spherical::from_angles(0.0, view_deg.to_radians());
    let run = |kind| -> Vec<Image> {
        subjects
            .iter()
            .map(|s| {
                let img = crate::tools::plot::plot(
                    s.bsdf.as_ref(),
                    &PlotOptions { kind, ..o },
                    &Progress::hidden(),
                );
                bar.inc(1);
                img
            })
            .collect()
    };
    let (eval, pdf, sample) = (
        run(PlotKind::Eval),
        run(PlotKind::Pdf),
        run(PlotKind::Sample),
    );
    let diff = pdf
        .iter()
        .zip(&sample)
        .map(|(p, s)| difference(p, s))
        .collect();
    let v = view_deg as u32;
    let row = |kind: &str, title: String, map: ColorMap, images| Row {
        key: format!("{kind}-{v}"),
        title,
        display: DisplayOptions {
            colormap: map,
            ..DisplayOptions::FALSE_COLOUR
        },
        layout: Layout::LatLong,
        images,
    };
    [
        row(
            "eval",
            format!("eval · cos θ, view θ = {v}°"),
            ColorMap::Viridis,
            eval,
        ),
        row(
            "pdf",
            format!("pdf (probability per pixel), view θ = {v}°"),
            ColorMap::Viridis,
            pdf,
        ),
        row(
            "sample",
            format!("samples (fraction per pixel), view θ = {v}°"),
            ColorMap::Viridis,
            sample,
        ),
        row(
            "diff",
            format!("pdf − samples, view θ = {v}°"),
            ColorMap::RdBu,
            diff,
        ),
    ]
}

/// a − b pixel by pixel.
fn difference(a: &Image, b: &Image) -> Image {
    let px = a
        .pixels()
        .iter()
        .zip(b.pixels())
        .map(|(x, y)| [x[0] - y[0], x[1] - y[1], x[2] - y[2]])
        .collect();
    Image::from_pixels(a.width(), a.height(), px).unwrap_or_else(|_| a.clone())
}

/// A written row: its transform's description and file names.
pub struct WrittenRow {
    pub key: String,
    pub title: String,
    pub description: String,
    pub files: Vec<String>,
    /// The picture size of each file.
    pub size: (usize, usize),
}

/// The transform of every row (pdf and sample of one view share the pdf's and sample's
/// combined scale).
fn transforms(f: &Figures) -> Result<Vec<Transform>> {
    let mut out = vec![];
    for r in &f.renders {
        out.push(Transform::shared(
            &r.images.iter().collect::<Vec<_>>(),
            &r.display,
        )?);
    }
    for rows in &f.plots {
        let both: Vec<&Image> = rows[1].images.iter().chain(&rows[2].images).collect();
        let shared = Transform::shared(&both, &rows[1].display)?;
        out.push(Transform::shared(
            &rows[0].images.iter().collect::<Vec<_>>(),
            &rows[0].display,
        )?);
        out.push(shared);
        out.push(shared);
        out.push(Transform::shared(
            &rows[3].images.iter().collect::<Vec<_>>(),
            &rows[3].display,
        )?);
    }
    Ok(out)
}

/// Write a row's pictures into `dir`.
fn write_row(dir: &Path, row: &Row, t: &Transform) -> Result<WrittenRow> {
    let description = t.describe();
    let mut files = vec![];
    let mut size = (0, 0);
    for (k, img) in row.images.iter().enumerate() {
        let pic = crate::image::picture(img, t, row.layout, false)?;
        size = (pic.width, pic.height);
        let bytes =
            crate::image::encode_picture(crate::image::ImageFormat::Png, &pic, &description)?;
        let name = format!("{}-{}.png", row.key, letter(k).to_ascii_lowercase());
        std::fs::write(dir.join(&name), bytes).map_err(|e| Error::io(dir.join(&name), e))?;
        files.push(name);
    }
    Ok(WrittenRow {
        key: row.key.clone(),
        title: row.title.clone(),
        description,
        files,
        size,
    })
}

/// The column letter of the `k`th BSDF: A, B, ..., L.
pub fn letter(k: usize) -> String {
    char::from(b'A' + (k % 26) as u8).to_string()
}

/// Write the report's files into `dir`: images, charts, index.html and (optionally) JSON.
pub fn write_files(
    dir: &Path,
    subjects: &[Subject],
    f: &Figures,
    cfg: &ReportConfig,
    seed: u64,
) -> Result<()> {
    let ts = transforms(f)?;
    let rows: Vec<&Row> = f.renders.iter().chain(f.plots.iter().flatten()).collect();
    let mut written = vec![];
    for (row, t) in rows.iter().zip(&ts) {
        written.push(write_row(dir, row, t)?);
    }
    let write = |name: &str, text: &str| {
        std::fs::write(dir.join(name), text).map_err(|e| Error::io(dir.join(name), e))
    };
    let labels: Vec<String> = subjects.iter().map(|s| s.label()).collect();
    for (k, ti) in polar::INCIDENCE_DEG.iter().enumerate() {
        let curves: Vec<(&str, &polar::Curve)> =
            labels.iter().map(String::as_str).zip(&f.polar[k]).collect();
        write(&polar_file(*ti), &polar::svg(*ti, &curves)?)?;
    }
    let curves: Vec<(&str, &[albedo::AlbedoPoint])> = labels
        .iter()
        .map(String::as_str)
        .zip(f.albedo.iter().map(Vec::as_slice))
        .collect();
    write(ALBEDO_FILE, &albedo::svg(&curves)?)?;
    write("index.html", &html::page(subjects, f, &written, cfg, seed))?;
    if cfg.json {
        let v = json(subjects, f, &written);
        write(
            JSON_FILE,
            &serde_json::to_string_pretty(&v).unwrap_or_default(),
        )?;
    }
    Ok(())
}

pub const ALBEDO_FILE: &str = "albedo.svg";
pub const JSON_FILE: &str = "report.json";

pub fn polar_file(theta_i_deg: f64) -> String {
    format!("polar-{}.svg", theta_i_deg as u32)
}

/// The figures as data.
pub fn json(subjects: &[Subject], f: &Figures, rows: &[WrittenRow]) -> serde_json::Value {
    use serde_json::json;
    let per = |k: usize| {
        let s = &subjects[k];
        json!({
            "column": s.letter,
            "argument": s.arg,
            "bsdf": s.string(),
            "model": s.bsdf.name(),
            "parameters": html::parameters(s.bsdf.as_ref()).iter().map(|p| json!({
                "model": p.model, "name": p.name, "value": p.value, "default": p.default,
                "bounds": p.bounds, "description": p.description,
            })).collect::<Vec<_>>(),
            "citation": html::citations(s.bsdf.as_ref()),
            "polar": f.polar.iter().map(|c| json!({
                "theta_i_deg": c[k].theta_i_deg,
                "theta_o_deg": c[k].theta_o_deg,
                "eval_cos": c[k].value,
            })).collect::<Vec<_>>(),
            "albedo": f.albedo[k].iter().map(|p| json!({
                "theta_deg": p.theta_deg, "cubature": p.cubature, "error": p.error,
                "converged": p.converged, "evaluations": p.evals,
                "reflectance": p.reflectance,
            })).collect::<Vec<_>>(),
            "checks": f.checks[k].iter().map(CheckResult::json).collect::<Vec<_>>(),
            "wasted": crate::tools::wasted::json(&f.wasted[k]),
            "images": rows.iter().map(|r| json!({"row": r.key, "file": r.files[k]})).collect::<Vec<_>>(),
        })
    };
    json!({
        "bbm": env!("CARGO_PKG_VERSION"),
        "bsdfs": (0..subjects.len()).map(per).collect::<Vec<_>>(),
        "rows": rows.iter().map(|r| json!({
            "key": r.key, "title": r.title, "display": r.description,
        })).collect::<Vec<_>>(),
    })
}

/// Load every BSDF (all of them before any work, so a typo fails at once).
pub fn load(cfg: &ReportConfig, ctx: &Context) -> Result<Vec<Subject>> {
    cfg.bsdfs
        .iter()
        .enumerate()
        .map(|(k, arg)| {
            Ok(Subject {
                arg: arg.clone(),
                letter: letter(k),
                bsdf: ctx.load_bsdf(arg)?.bsdf,
            })
        })
        .collect()
}

/// Run `report`.
pub fn run(cfg: &ReportConfig, ctx: &Context) -> Result<()> {
    let subjects = load(cfg, ctx)?;
    let bar = Progress::new(
        units_per_bsdf() * subjects.len() as u64,
        "report",
        ctx.quiet,
    );
    let figures = compute(&subjects, cfg, ctx.seed, &bar)?;
    crate::files::write_dir_atomic(&cfg.output, MARKER, |dir| {
        write_files(dir, &subjects, &figures, cfg, ctx.seed)
    })?;
    bar.finish();
    if !ctx.quiet {
        let failed: usize = figures
            .checks
            .iter()
            .map(|c| c.iter().filter(|r| !r.passed()).count())
            .sum();
        crate::console::note(format_args!(
            "wrote a report on {} BSDF{} to {}{} ({} check{} not passed)",
            subjects.len(),
            if subjects.len() == 1 { "" } else { "s" },
            cfg.output.join("index.html").display(),
            if cfg.json {
                format!(" and {}", cfg.output.join(JSON_FILE).display())
            } else {
                String::new()
            },
            failed,
            if failed == 1 { "" } else { "s" },
        ));
    }
    Ok(())
}
