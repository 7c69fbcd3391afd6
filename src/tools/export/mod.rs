//! `bbm export`: a BSDF written for other tools and renderers.
//!
//! - `.bsdf`: RGL's tabulated format ([`rgl`]), read by Mitsuba 3's and pbrt-v4's `measured`
//!   materials and by bbm's `Rgl(...)`;
//! - `.binary`: MERL's format (90 × 90 × 180 half/difference bins, MERL's channel scaling),
//!   read by bbm's `Merl(...)` ([`crate::models::merl`]);
//! - `mitsuba` / `pbrt`: the renderer's native material where one exists ([`native`]),
//!   otherwise the tabulated `.bsdf` beside the snippet and the statement that loads it.
//!
//! Reflection-only formats refuse a transmitting model. Every file is written atomically.

pub mod native;
pub mod rgl;

use crate::bsdf::Bsdf;
use crate::error::{Error, Result};
use crate::tools::progress::Progress;
use crate::tools::Context;
use native::{Native, Renderer};
use rgl::RglResolution;
use std::io::Write;
use std::path::{Path, PathBuf};

/// φ_i nodes of a `.bsdf` export of a model with anisotropic parameters, unless given.
pub const ANISOTROPIC_PHI_I: usize = 16;

/// What `bbm export` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportFormat {
    Bsdf,
    Binary,
    Mitsuba,
    Pbrt,
}

impl ExportFormat {
    /// The format of an output file's extension (`.bsdf`, `.binary`, `.xml`, `.pbrt`).
    pub fn from_path(path: &Path) -> Result<ExportFormat> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("bsdf") => Ok(ExportFormat::Bsdf),
            Some("binary") => Ok(ExportFormat::Binary),
            Some("xml") => Ok(ExportFormat::Mitsuba),
            Some("pbrt") => Ok(ExportFormat::Pbrt),
            _ => Err(Error::Usage(format!(
                "cannot tell the export format of `{}` from its extension (.bsdf, .binary, \
                 .xml for Mitsuba, .pbrt); give --format",
                crate::text::quote(&path.display().to_string())
            ))),
        }
    }
}

/// A validated `bbm export` run.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportConfig {
    pub bsdf: String,
    pub output: PathBuf,
    pub format: ExportFormat,
    /// `phi_i` of `None`: 1, or [`ANISOTROPIC_PHI_I`] for a model with anisotropic parameters.
    pub resolution: RglResolution,
    pub phi_i_given: bool,
}

impl ExportConfig {
    /// The `.bsdf` file a snippet loads when the model has no native equivalent.
    pub fn table_path(&self) -> PathBuf {
        match self.format {
            ExportFormat::Mitsuba | ExportFormat::Pbrt => self.output.with_extension("bsdf"),
            _ => self.output.clone(),
        }
    }
}

/// Whether the model or one of its children declares anisotropic parameters.
fn has_anisotropic_parameters(b: &dyn Bsdf) -> bool {
    let own = crate::registry::Registry::global()
        .ok()
        .and_then(|r| r.get(b.name()))
        .is_some_and(|m| m.anisotropic);
    own || b
        .children()
        .iter()
        .any(|c| has_anisotropic_parameters(c.as_ref()))
}

fn refuse_transmission(model: &dyn Bsdf, what: &str) -> Result<()> {
    if crate::registry::declared_transmission(model) {
        return Err(Error::Usage(format!(
            "{} transmits light; {what} holds reflection only (its native Mitsuba or pbrt \
             material, where one exists: --format mitsuba or --format pbrt)",
            model.name()
        )));
    }
    Ok(())
}

/// The description stored in a `.bsdf` file.
fn description(model: &dyn Bsdf) -> String {
    format!("bbm {} export of {model}", env!("CARGO_PKG_VERSION"))
}

/// Tabulate `model` as a `.bsdf` file's bytes, with a progress bar over the θ_i, φ_i nodes.
pub fn bsdf_bytes(model: &dyn Bsdf, config: &ExportConfig, quiet: bool) -> Result<Vec<u8>> {
    refuse_transmission(model, "RGL's .bsdf format")?;
    let mut res = config.resolution;
    if !config.phi_i_given && has_anisotropic_parameters(model) {
        res.phi_i = ANISOTROPIC_PHI_I;
    }
    res.validate()?;
    let bar = Progress::new(res.nodes() as u64, "tabulating", quiet);
    let tick = bar.ticker();
    let table = rgl::tabulate(model, &res, &description(model), || tick.inc(1));
    bar.finish();
    Ok(table.encode())
}

/// Tabulate `model` as a MERL `.binary` file's bytes.
pub fn binary_bytes(model: &dyn Bsdf) -> Result<Vec<u8>> {
    refuse_transmission(model, "MERL's .binary format")?;
    let raw = crate::models::merl::tabulate(model);
    Ok(crate::models::merl::encode(&raw))
}

fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    crate::files::write_atomic(path, |f| f.write_all(bytes))
}

/// The snippet for `renderer`, and the `.bsdf` bytes when it loads a tabulation.
fn snippet(
    model: &dyn Bsdf,
    renderer: Renderer,
    config: &ExportConfig,
    quiet: bool,
) -> Result<(String, Option<Vec<u8>>)> {
    let native = match renderer {
        Renderer::Mitsuba => native::mitsuba(model),
        Renderer::Pbrt => native::pbrt(model),
    };
    let head = format!("bbm export of {model}");
    Ok(match native {
        Some(Native::Exact(body)) => (
            native::comment(renderer, &[head, "an exact equivalent".into()]) + &body,
            None,
        ),
        Some(Native::Approximate(body, notes)) => {
            let mut lines = vec![head, "APPROXIMATE equivalent:".into()];
            lines.extend(notes);
            (native::comment(renderer, &lines) + &body, None)
        }
        None => {
            let table = bsdf_bytes(model, config, quiet)?;
            let file = config.table_path();
            let name = file.file_name().map(|n| n.to_string_lossy().into_owned());
            let name = name.unwrap_or_default();
            let mut lines = vec![
                head,
                format!("no native equivalent: tabulated in {name} (RGL .bsdf)"),
            ];
            if renderer == Renderer::Mitsuba {
                lines.push("measured reads the spectral tables: use a spectral variant".into());
            }
            (
                native::comment(renderer, &lines) + &native::measured(renderer, &name),
                Some(table),
            )
        }
    })
}

/// Run an export: load the BSDF, write the output (and a snippet's table beside it).
pub fn run(config: &ExportConfig, ctx: &Context) -> Result<()> {
    let imported = ctx.load_bsdf(&config.bsdf)?;
    let model = imported.bsdf.as_ref();
    let start = std::time::Instant::now();
    let mut written = vec![];
    match config.format {
        ExportFormat::Bsdf => {
            let bytes = bsdf_bytes(model, config, ctx.quiet)?;
            write(&config.output, &bytes)?;
            written.push((config.output.clone(), bytes.len()));
        }
        ExportFormat::Binary => {
            let bytes = binary_bytes(model)?;
            write(&config.output, &bytes)?;
            written.push((config.output.clone(), bytes.len()));
        }
        ExportFormat::Mitsuba | ExportFormat::Pbrt => {
            let renderer = if config.format == ExportFormat::Mitsuba {
                Renderer::Mitsuba
            } else {
                Renderer::Pbrt
            };
            let (text, table) = snippet(model, renderer, config, ctx.quiet)?;
            if let Some(t) = table {
                write(&config.table_path(), &t)?;
                written.push((config.table_path(), t.len()));
            }
            write(&config.output, text.as_bytes())?;
            written.push((config.output.clone(), text.len()));
        }
    }
    if !ctx.quiet {
        for (p, n) in written {
            crate::console::note(format_args!(
                "wrote {} ({n} bytes) in {:.2} s",
                p.display(),
                start.elapsed().as_secs_f64()
            ));
        }
    }
    Ok(())
}
