//! The `bbm` command line: clap definitions, BBM's argument style (see [`legacy`]),
//! translation into the tools' own options (each validates itself), and running them. Every
//! clap type of `bbm` is in this module.
//!
//! [`parse`] turns argv into an [`Invocation`] (every option checked, the output format
//! resolved from the file extension, before any work starts); [`run`] runs it and returns
//! the process exit code. `main` only prints errors ([`print_error`]) and exits with
//! [`exit_code`].

pub mod check;
pub mod explore;
pub mod export;
pub mod fit;
pub mod legacy;
pub mod list;
pub mod report;
pub mod values;

use crate::bsdf::{Component, TransportMode};
use crate::error::{Error, Result};
use crate::image::ImageFormat;
use crate::math::DVec3;
use crate::tools::eval::EvalConfig;
use crate::tools::plot::{PlotConfig, PlotKind, PlotOptions};
use crate::tools::render::{RenderConfig, RenderOptions};
use check::CheckArgs;
use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};
use list::ListArgs;
use std::ffi::OsString;
use std::path::PathBuf;

/// bbm: analytic BSDF models and the tools to render, plot and check them.
///
/// Options take both styles: ordinary flags (`--bsdf 'GGX()' -o out.png --light 0,0,1`) and
/// BBM's (`bsdfmodel='GGX()' filename=out.png light=[0,0,1] maskZero`). Run as
/// `renderSphere`, `plotBsdf` or `checkBsdf` (see `bbm install-links`), the binary is that
/// tool.
#[derive(Parser, Debug)]
#[command(
    name = "bbm",
    version,
    propagate_version = true,
    subcommand_required = true,
    arg_required_else_help = true,
    max_term_width = 100
)]
pub struct Cli {
    #[command(flatten)]
    pub global: GlobalArgs,
    #[command(subcommand)]
    pub command: Commands,
}

/// Options every tool accepts.
#[derive(Args, Debug, Clone)]
pub struct GlobalArgs {
    /// BSDF importer: `string` (BBM's syntax) or `json` [default: $BBM_DEFAULT_BSDF_IMPORTER,
    /// else the compiled-in default]
    #[arg(
        long,
        global = true,
        value_name = "NAME",
        help_heading = "Common options"
    )]
    pub importer: Option<String>,
    /// Base seed of every random stream (the output depends on it, not on --threads)
    #[arg(long, global = true, value_name = "N", default_value_t = crate::tools::plot::DEFAULT_SEED, help_heading = "Common options")]
    pub seed: u64,
    /// Worker threads (0: one per core)
    #[arg(
        long,
        global = true,
        value_name = "N",
        default_value_t = 0,
        help_heading = "Common options"
    )]
    pub threads: usize,
    /// No progress bars or summary lines on stderr
    #[arg(short, long, global = true, help_heading = "Common options")]
    pub quiet: bool,
}

#[derive(Subcommand, Debug)]
pub enum Commands {
    /// Render a sphere lit by a directional light (BBM's renderSphere) or an environment map
    #[command(alias = "renderSphere")]
    RenderSphere(RenderArgs),
    /// Plot eval, pdf or samples of a BSDF in latitude-longitude (BBM's plotBsdf)
    #[command(alias = "plotBsdf")]
    Plot(PlotArgs),
    /// Numerical checks of a BSDF (BBM's checkBsdf)
    #[command(alias = "checkBsdf")]
    Check(CheckArgs),
    /// A self-contained HTML report on one or more BSDFs, side by side
    Report(report::ReportArgs),
    /// Evaluate a BSDF on direction pairs read from stdin
    Eval(EvalArgs),
    /// Fit a model's parameters to a measurement, a fitted material or another model
    Fit(fit::FitArgs),
    /// Write a BSDF for renderers: RGL .bsdf, MERL .binary, Mitsuba or pbrt materials
    Export(export::ExportArgs),
    /// List the models and their parameters
    List(ListArgs),
    /// An interactive explorer of BSDFs in the browser (a server on 127.0.0.1)
    Explore(explore::ExploreArgs),
    /// Create renderSphere, plotBsdf and checkBsdf links to this binary in DIR
    InstallLinks(InstallLinksArgs),
}

/// Options of `bbm render-sphere`.
#[derive(Args, Debug, Clone)]
#[command(
    after_help = "Examples:\n  bbm render-sphere --bsdf 'GGX(roughness = 0.2)' -o sphere.png\n  \
    bbm render-sphere bsdfmodel='Lambertian()' filename=sphere.pfm light=[1,1,1] width=256\n  \
    bbm render-sphere --bsdf 'GGX(roughness = 0.2)' --envmap sky --spp 256 -o sky.png"
)]
pub struct RenderArgs {
    /// The BSDF: a model string, @FILE, or FILE.fit:MATERIAL
    #[arg(long = "bsdf", alias = "bsdfmodel", value_name = "BSDF")]
    pub bsdf: String,
    /// Output image (.pfm, .ppm, .exr or .png)
    #[arg(short = 'o', long = "output", alias = "filename", value_name = "FILE")]
    pub output: PathBuf,
    /// Image width in pixels
    #[arg(long, default_value_t = 512, value_name = "N")]
    pub width: usize,
    /// Image height in pixels
    #[arg(long, default_value_t = 512, value_name = "N")]
    pub height: usize,
    /// Direction toward the light in camera space (x right, y up, z toward the viewer)
    /// [default: 0,0,1]
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, conflicts_with = "envmap")]
    pub light: Option<Vec3Arg>,
    /// Light the sphere by an environment map instead: a latitude-longitude .exr or .hdr
    /// file, or a built-in map (white, sky, studio)
    #[arg(long, value_name = "FILE|NAME")]
    pub envmap: Option<String>,
    /// Samples per pixel of an --envmap render (each one BSDF and one map sample)
    /// [default: 64]
    #[arg(long, value_name = "N", requires = "envmap")]
    pub spp: Option<u32>,
    /// Fail (exit code 2, no image written) when the BSDF gives a negative or non-finite
    /// value; without it such values are counted in a warning on stderr
    #[arg(long)]
    pub strict: bool,
    #[command(flatten)]
    pub display: DisplayArgs,
}

/// How PNG and PPM outputs show the values (PFM and EXR keep raw values).
#[derive(Args, Debug, Clone, Default)]
pub struct DisplayArgs {
    /// 8-bit outputs: `auto` (a high percentile of the non-zero pixels is white) or stops
    /// (values times 2^STOPS; 0 shows raw values) [default: auto]
    #[arg(long, value_name = "auto|STOPS", value_parser = crate::image::exposure::Exposure::parse, help_heading = "Display (PNG, PPM)")]
    pub exposure: Option<crate::image::exposure::Exposure>,
    /// 8-bit outputs: false colour of the luminance, or `none` for true colour [default:
    /// viridis for plot, none for render-sphere]
    #[arg(
        long,
        value_enum,
        value_name = "NAME",
        help_heading = "Display (PNG, PPM)"
    )]
    pub colormap: Option<crate::image::colormap::ColorMap>,
    /// 8-bit outputs: logarithmic scale (at most 6 decades below the white level)
    #[arg(long, help_heading = "Display (PNG, PPM)")]
    pub log: bool,
    /// 8-bit outputs: the plain image, without colour bar, axes or horizon line
    #[arg(long, help_heading = "Display (PNG, PPM)")]
    pub bare: bool,
}

impl DisplayArgs {
    /// The display options for `format` (`default` where nothing is given); display flags
    /// with a raw format (PFM, EXR) are an error, since they would do nothing.
    pub fn resolve(
        &self,
        format: ImageFormat,
        output: &std::path::Path,
        default: crate::image::DisplayOptions,
    ) -> Result<crate::image::DisplayOptions> {
        let given = [
            (self.exposure.is_some(), "--exposure"),
            (self.colormap.is_some(), "--colormap"),
            (self.log, "--log"),
            (self.bare, "--bare"),
        ];
        if !format.is_display() {
            if let Some((_, flag)) = given.iter().find(|g| g.0) {
                crate::image::exposure::refuse_for_float_output(true, flag, output)?;
            }
        }
        let o = crate::image::DisplayOptions {
            exposure: self.exposure.unwrap_or(default.exposure),
            colormap: self.colormap.unwrap_or(default.colormap),
            log: self.log,
            bare: self.bare,
        };
        if o.log && o.colormap.is_diverging() {
            return Err(Error::Usage(
                "--log does not apply to a diverging colour map (it shows signed values)".into(),
            ));
        }
        Ok(o)
    }
}

/// Options of `bbm plot`.
#[derive(Args, Debug, Clone)]
#[command(
    after_help = "Examples:\n  bbm plot --plot pdf --bsdf 'GGX(roughness = 0.3)' --view 0.6,0,0.8 -o pdf.pfm\n  \
    bbm plot plot=sample samples=16 bsdfmodel='GGX()' filename=sample.pfm maskZero"
)]
pub struct PlotArgs {
    /// What to plot
    #[arg(short = 'p', long = "plot", value_enum, value_name = "KIND")]
    pub plot: PlotKind,
    /// The BSDF: a model string, @FILE, or FILE.fit:MATERIAL
    #[arg(long = "bsdf", alias = "bsdfmodel", value_name = "BSDF")]
    pub bsdf: String,
    /// Output image (.pfm, .ppm, .exr or .png)
    #[arg(short = 'o', long = "output", alias = "filename", value_name = "FILE")]
    pub output: PathBuf,
    /// Image width in pixels (φ from 0 to 2π)
    #[arg(long, default_value_t = 512, value_name = "N")]
    pub width: usize,
    /// Image height in pixels (θ from 0 at the top to π)
    #[arg(long, default_value_t = 256, value_name = "N")]
    pub height: usize,
    /// The view (out) direction in the local frame; normalised
    #[arg(long, default_value = "0,0,1", value_name = "X,Y,Z", value_parser = parse_vec3)]
    pub view: Vec3Arg,
    /// Samples per pixel
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub samples: u64,
    /// Multiply every pixel by this factor
    #[arg(long, default_value_t = 1.0, value_name = "S")]
    pub scale: f64,
    /// Mask directions below the horizon to zero (and, for --plot sample, samples of zero pdf)
    #[arg(long)]
    pub mask_zero: bool,
    /// Fail (exit code 2, no image written) when the BSDF gives a negative or non-finite
    /// value; without it such values are counted in a warning on stderr
    #[arg(long)]
    pub strict: bool,
    #[command(flatten)]
    pub display: DisplayArgs,
}

/// Options of `bbm eval`.
#[derive(Args, Debug, Clone)]
#[command(
    after_help = "Reads `ix iy iz ox oy oz` per line from stdin (blank and # lines skipped) and \
    prints `eval_r eval_g eval_b pdf refl_r refl_g refl_b` per line.\n\nExample:\n  \
    echo '0 0 1 0.6 0 0.8' | bbm eval 'GGX(roughness = 0.2)'"
)]
pub struct EvalArgs {
    /// The BSDF: a model string, @FILE, or FILE.fit:MATERIAL
    #[arg(value_name = "BSDF")]
    pub bsdf: String,
    /// Transport unit
    #[arg(long, value_enum, default_value_t = UnitArg::Radiance)]
    pub unit: UnitArg,
    /// The lobes to evaluate
    #[arg(long, value_enum, default_value_t = ComponentArg::All)]
    pub component: ComponentArg,
    /// Also print the exact derivatives of eval and pdf with respect to every parameter and
    /// direction component, after the values (the columns named in a header comment)
    #[arg(long)]
    pub grad: bool,
}

/// Options of `bbm install-links`.
#[derive(Args, Debug, Clone)]
pub struct InstallLinksArgs {
    /// Directory for the links (created if missing)
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// Replace existing files of the same names
    #[arg(long)]
    pub force: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UnitArg {
    Radiance,
    Importance,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ComponentArg {
    All,
    Diffuse,
    Specular,
}

/// A 3-vector option value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vec3Arg(pub DVec3);

/// Parse `x,y,z`, `[x, y, z]` or `x y z`: three finite numbers, not all zero.
pub fn parse_vec3(s: &str) -> std::result::Result<Vec3Arg, String> {
    let shown = crate::text::quote(s);
    let t = s.trim();
    let t = t
        .strip_prefix('[')
        .and_then(|t| t.strip_suffix(']'))
        .unwrap_or(t)
        .trim();
    // Commas separate (blanks around them too); blanks alone separate as well.
    let parts: Vec<&str> = if t.contains(',') {
        t.split(',').map(str::trim).collect()
    } else {
        t.split_whitespace().collect()
    };
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!(
            "`{shown}` has an empty component; write three numbers like `0,0,1` or `[0,0,1]`"
        ));
    }
    if parts.len() != 3 {
        return Err(format!(
            "expected three numbers like `0,0,1` or `[0,0,1]`, got {} in `{shown}`",
            parts.len()
        ));
    }
    let mut v = [0.0; 3];
    for (slot, p) in v.iter_mut().zip(&parts) {
        *slot = p
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("`{}` is not a finite number", crate::text::quote(p)))?;
    }
    let v = DVec3::from(v);
    if crate::math::normalize_safely(v).is_none() {
        return Err("the direction must not be zero".into());
    }
    Ok(Vec3Arg(v))
}

impl Vec3Arg {
    /// The unit vector of this direction (scaled before normalising, so that neither
    /// `[1e308, 1e308, 1e308]` nor `[1e-320, 0, 0]` loses it).
    pub fn unit(self) -> DVec3 {
        crate::math::normalize_safely(self.0).unwrap_or(DVec3::Z)
    }
}

/// A parsed and validated command line.
pub struct Invocation {
    pub job: Job,
    pub importer: &'static dyn crate::importer::BsdfImporter,
    pub seed: u64,
    pub threads: usize,
    pub quiet: bool,
}

impl std::fmt::Debug for Invocation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Invocation")
            .field("job", &self.job)
            .field("importer", &self.importer.name())
            .field("seed", &self.seed)
            .field("threads", &self.threads)
            .field("quiet", &self.quiet)
            .finish()
    }
}

/// What to run.
#[derive(Debug)]
pub enum Job {
    Render(RenderConfig),
    Plot(PlotConfig),
    Check(CheckArgs),
    Report(crate::tools::report::ReportConfig),
    Eval(EvalConfig),
    Fit(crate::tools::fit::FitConfig),
    Export(crate::tools::export::ExportConfig),
    List(crate::tools::list::ListOptions),
    Explore(crate::tools::explore::ExploreConfig),
    InstallLinks { dir: PathBuf, force: bool },
}

/// Why parsing stopped.
#[derive(Debug)]
pub enum ParseError {
    /// clap's own outcome (also `--help` and `--version`, exit code 0).
    Clap(clap::Error),
    /// A usage error found while translating or validating.
    Invalid(Error),
}

/// The clap command tree of `bbm`.
pub fn command() -> clap::Command {
    Cli::command()
}

/// Parse argv (argv[0] included: its name selects a legacy tool) into a validated invocation.
pub fn parse(argv: Vec<OsString>) -> std::result::Result<Invocation, ParseError> {
    let mut cmd = command();
    let args = legacy::translate(&mut cmd, argv).map_err(ParseError::Invalid)?;
    let matches = cmd.try_get_matches_from(args).map_err(ParseError::Clap)?;
    let cli = Cli::from_arg_matches(&matches).map_err(ParseError::Clap)?;
    validate(cli).map_err(ParseError::Invalid)
}

impl RenderArgs {
    /// The render run: the output format from the extension, the size, the display options.
    pub fn config(self) -> Result<RenderConfig> {
        let format = ImageFormat::from_path(&self.output)?;
        let options = RenderOptions {
            width: self.width,
            height: self.height,
            light: self.light.map_or(DVec3::Z, Vec3Arg::unit),
        };
        options.validate()?;
        let env = match self.envmap {
            None => None,
            Some(arg) => {
                let env = crate::tools::render::EnvConfig {
                    source: crate::envmap::load::EnvSource::parse(&arg)?,
                    spp: self.spp.unwrap_or(crate::tools::render_env::DEFAULT_SPP),
                };
                env.options(&options).validate()?;
                Some(env)
            }
        };
        let display = self.display.resolve(
            format,
            &self.output,
            crate::image::DisplayOptions::TRUE_COLOUR,
        )?;
        Ok(RenderConfig {
            bsdf: self.bsdf,
            output: self.output,
            format,
            display,
            options,
            env,
            strict: self.strict,
        })
    }
}

impl PlotArgs {
    /// The plot run: the output format from the extension, the plot options, the display.
    pub fn config(self, seed: u64) -> Result<PlotConfig> {
        let format = ImageFormat::from_path(&self.output)?;
        let options = PlotOptions {
            kind: self.plot,
            width: self.width,
            height: self.height,
            view: self.view.unit(),
            samples: self.samples,
            scale: self.scale,
            mask_zero: self.mask_zero,
            seed,
        };
        options.validate()?;
        let display = self.display.resolve(
            format,
            &self.output,
            crate::image::DisplayOptions::FALSE_COLOUR,
        )?;
        Ok(PlotConfig {
            bsdf: self.bsdf,
            output: self.output,
            format,
            display,
            options,
            strict: self.strict,
        })
    }
}

impl EvalArgs {
    /// The eval run.
    pub fn config(self) -> EvalConfig {
        EvalConfig {
            bsdf: self.bsdf,
            unit: match self.unit {
                UnitArg::Radiance => TransportMode::Radiance,
                UnitArg::Importance => TransportMode::Importance,
            },
            component: match self.component {
                ComponentArg::All => Component::ALL,
                ComponentArg::Diffuse => Component::DIFFUSE,
                ComponentArg::Specular => Component::SPECULAR,
            },
            grad: self.grad,
        }
    }
}

/// Check a parsed command line: sizes, vectors, the output format and the importer, so that
/// no work starts on an invocation that must fail.
pub fn validate(cli: Cli) -> Result<Invocation> {
    let env = std::env::var(crate::importer::IMPORTER_ENV).ok();
    let importer =
        crate::importer::select_importer(cli.global.importer.as_deref(), env.as_deref())?;
    let job = match cli.command {
        Commands::RenderSphere(a) => Job::Render(a.config()?),
        Commands::Plot(a) => Job::Plot(a.config(cli.global.seed)?),
        Commands::Check(a) => Job::Check(a),
        Commands::Report(a) => Job::Report(a.config()?),
        Commands::Eval(a) => Job::Eval(a.config()),
        Commands::Fit(a) => Job::Fit(fit::validate(a, importer, cli.global.seed)?),
        Commands::Export(a) => Job::Export(a.config()?),
        Commands::List(a) => Job::List(a.options()),
        Commands::Explore(a) => Job::Explore(a.config()?),
        Commands::InstallLinks(a) => Job::InstallLinks {
            dir: a.dir,
            force: a.force,
        },
    };
    Ok(Invocation {
        job,
        importer,
        seed: cli.global.seed,
        threads: crate::limits::check_threads(cli.global.threads)?,
        quiet: cli.global.quiet,
    })
}

/// What can only be checked on this machine, right before the work: every output file can
/// be written (its directory exists and takes files) and the run fits in memory.
pub fn preflight(inv: &Invocation) -> Result<()> {
    use crate::files::check_output;
    use crate::limits::{check_memory, resolved_threads};
    let threads = resolved_threads(inv.threads) as u64;
    let image = |w: usize, h: usize, format, extra: u64, what: &str| {
        let needed = crate::image::memory_needed(w, h, format).saturating_add(extra);
        check_memory(
            &format!("{what} of {w} x {h} pixels"),
            needed,
            "use a smaller --width or --height",
        )
    };
    match &inv.job {
        Job::Render(c) => {
            check_output(&c.output)?;
            image(c.options.width, c.options.height, c.format, 0, "a render")
        }
        Job::Plot(c) => {
            check_output(&c.output)?;
            let o = &c.options;
            // The sample plot counts in integer histograms, one per worker; each worker's
            // stack and malloc arena take address space too (what `ulimit -v` limits).
            let histograms = match o.kind {
                PlotKind::Sample => (o.width as u64 * o.height as u64)
                    .saturating_mul(8)
                    .saturating_mul(crate::tools::plot::sample_histograms(threads as usize))
                    .saturating_add(threads.saturating_mul(crate::limits::THREAD_RESERVE)),
                _ => 0,
            };
            image(o.width, o.height, c.format, histograms, "a plot")
        }
        Job::Check(a) => {
            for p in a.plot.iter().chain(&a.report) {
                check_output(p)?;
            }
            Ok(())
        }
        Job::Report(c) => {
            crate::files::check_output_dir(&c.output, crate::tools::report::MARKER)?;
            check_memory(
                &format!("a report on {} BSDFs", c.bsdfs.len()),
                c.memory_needed(),
                "use a smaller --plot-width or --render-size, or fewer BSDFs",
            )
        }
        Job::Fit(c) => crate::tools::fit::batch::preflight(c, threads as usize),
        Job::Export(c) => {
            check_output(&c.output)?;
            check_output(&c.table_path())
        }
        Job::Eval(_) | Job::List(_) | Job::Explore(_) | Job::InstallLinks { .. } => Ok(()),
    }
}

/// Run an invocation (after its [`preflight`]) on a rayon pool of the requested size;
/// returns the exit code.
pub fn run(inv: &Invocation) -> Result<i32> {
    preflight(inv)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(inv.threads)
        .build()
        .map_err(|e| {
            Error::Usage(format!(
                "cannot start {} worker threads: {e}; give fewer with --threads",
                crate::limits::resolved_threads(inv.threads)
            ))
        })?;
    let ctx = crate::tools::Context {
        importer: inv.importer,
        quiet: inv.quiet,
        seed: inv.seed,
    };
    pool.install(|| match &inv.job {
        Job::Render(c) => match &c.env {
            None => crate::tools::render::run(c, &ctx).map(|_| 0),
            Some(env) => crate::tools::render_env::run(c, env, &ctx).map(|_| 0),
        },
        Job::Plot(c) => crate::tools::plot::run(c, &ctx).map(|_| 0),
        Job::Check(a) => check::run_cli(a, &ctx),
        Job::Report(c) => crate::tools::report::run(c, &ctx).map(|_| 0),
        Job::Eval(c) => crate::tools::eval::run(c, &ctx).map(|_| 0),
        Job::Fit(c) => crate::tools::fit::run(c, &ctx),
        Job::Export(c) => crate::tools::export::run(c, &ctx).map(|_| 0),
        Job::List(a) => {
            let mut out = crate::console::Stdout::new();
            match crate::tools::list::run(a, &mut out) {
                Err(e) if out.is_closed() && crate::console::is_closed_pipe(&e) => {}
                r => r?,
            }
            out.finish()?;
            Ok(0)
        }
        Job::Explore(c) => crate::tools::explore::run(c, &ctx).map(|_| 0),
        Job::InstallLinks { dir, force } => install_links(dir, *force, inv.quiet).map(|_| 0),
    })
}

/// The exit code of an error: 2 for usage and input errors, 1 for internal ones.
pub fn exit_code(e: &Error) -> i32 {
    match e {
        Error::Registry(_) | Error::Other(_) => 1,
        _ => 2,
    }
}

/// Print an error to stderr (import errors come rendered rustc-style); never fails.
pub fn print_error(e: &Error) {
    match e {
        Error::Import(_) => crate::console::note_text(&e.to_string()),
        _ => crate::console::note(format_args!("error: {e}")),
    }
}

/// Print clap's outcome: help and version to stdout (a failed write is an error), errors to
/// stderr (sanitized: clap quotes the offending word in full). Returns the exit code.
fn print_clap(e: &clap::Error) -> i32 {
    use std::io::IsTerminal;
    if e.exit_code() == 0 {
        let text = if std::io::stdout().is_terminal() {
            e.render().ansi().to_string()
        } else {
            e.render().to_string()
        };
        let mut out = crate::console::Stdout::new();
        let shown = out.print(&text).and_then(|_| out.finish());
        return match shown {
            Ok(()) => 0,
            Err(err) => {
                print_error(&err);
                exit_code(&err)
            }
        };
    }
    let plain = e.render().to_string();
    if crate::text::sanitize(&plain) == plain {
        let _ = e.print(); // with colours when stderr is a terminal
    } else {
        crate::console::note_text(&plain);
    }
    e.exit_code()
}

/// Parse, run and report: the whole program but `exit`.
pub fn main_with(argv: Vec<OsString>) -> i32 {
    crate::files::install_signal_cleanup();
    match parse(argv) {
        Err(ParseError::Clap(e)) => print_clap(&e),
        Err(ParseError::Invalid(e)) => {
            print_error(&e);
            exit_code(&e)
        }
        Ok(inv) => match run(&inv) {
            Ok(code) => code,
            Err(e) => {
                print_error(&e);
                exit_code(&e)
            }
        },
    }
}

/// The whole `bbm` program as a one-line `main`: parse `std::env::args_os()`, run, exit with
/// the tool's code. A crate that links extra models (see `examples/custom-model/`) gets the
/// full CLI with them in it: `fn main() { bbm::cli::main() }`.
pub fn main() -> ! {
    std::process::exit(main_with(std::env::args_os().collect()))
}

/// Make the legacy-name links (symbolic links on Unix) to the running binary in `dir`.
/// Every link is checked before any is made: when one name is taken by another file (and
/// not `force`), nothing is created.
pub fn install_links(dir: &std::path::Path, force: bool, quiet: bool) -> Result<()> {
    let exe = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .map_err(|e| Error::io("the running executable", e))?;
    let links: Vec<std::path::PathBuf> = legacy::LEGACY_TOOLS
        .iter()
        .map(|(name, _)| dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX)))
        .collect();
    // What is there already: our link (kept), another file (replaced only with --force).
    let mut present = vec![];
    let mut taken = vec![];
    for link in &links {
        let Ok(meta) = std::fs::symlink_metadata(link) else {
            present.push(false);
            continue;
        };
        let ours =
            meta.file_type().is_symlink() && std::fs::read_link(link).is_ok_and(|t| t == exe);
        if !ours && (meta.is_dir() || !force) {
            taken.push(format!("`{}`", link.display()));
        }
        present.push(ours);
    }
    if !taken.is_empty() {
        return Err(Error::Usage(format!(
            "{} exist{}; nothing was created (use --force to replace files; a directory is \
             never replaced)",
            taken.join(", "),
            if taken.len() == 1 { "s" } else { "" }
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut out = crate::console::Stdout::new();
    for (link, ours) in links.iter().zip(present) {
        if ours {
            if !quiet {
                out.line(format_args!(
                    "{} -> {} (already there)",
                    link.display(),
                    exe.display()
                ))?;
            }
            continue;
        }
        match std::fs::remove_file(link) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(Error::io(link, e)),
            _ => {}
        }
        make_link(&exe, link).map_err(|e| Error::io(link, e))?;
        if !quiet {
            out.line(format_args!("{} -> {}", link.display(), exe.display()))?;
        }
    }
    out.finish()
}

#[cfg(unix)]
fn make_link(target: &std::path::Path, link: &std::path::Path) -> std::io::Result<()> {
    std::os::unix::fs::symlink(target, link)
}

#[cfg(not(unix))]
fn make_link(target: &std::path::Path, link: &std::path::Path) -> std::io::Result<()> {
    std::fs::hard_link(target, link).or_else(|_| std::fs::copy(target, link).map(|_| ()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn argv(s: &[&str]) -> Vec<OsString> {
        s.iter().map(OsString::from).collect()
    }

    #[test]
    fn clap_definition_is_consistent() {
        command().debug_assert();
    }

    #[test]
    fn vectors() {
        assert_eq!(parse_vec3("0,0,1").unwrap().0, DVec3::Z);
        assert_eq!(
            parse_vec3("[1, 2, 3]").unwrap().0,
            DVec3::new(1.0, 2.0, 3.0)
        );
        assert_eq!(parse_vec3("1 2 3").unwrap().0, DVec3::new(1.0, 2.0, 3.0));
        assert!(parse_vec3("1,2").is_err());
        assert!(parse_vec3("1,2,x").is_err());
        assert!(parse_vec3("0,0,0").is_err());
        assert!(parse_vec3("nan,0,1").is_err());
    }

    #[test]
    fn both_styles_give_the_same_render_config() {
        let a = parse(argv(&[
            "bbm",
            "render-sphere",
            "bsdfmodel=GGX(roughness=0.2)",
            "filename=x.png",
            "light=[0,2,0]",
            "width=8",
        ]))
        .unwrap();
        let b = parse(argv(&[
            "bbm",
            "render-sphere",
            "--bsdf",
            "GGX(roughness=0.2)",
            "-o",
            "x.png",
            "--light",
            "0,2,0",
            "--width",
            "8",
        ]))
        .unwrap();
        let (Job::Render(a), Job::Render(b)) = (a.job, b.job) else {
            panic!("not a render")
        };
        assert_eq!(a.bsdf, "GGX(roughness=0.2)");
        assert_eq!(a.options, b.options);
        assert_eq!(a.options.light, DVec3::Y);
        assert_eq!(a.options.height, 512);
        assert_eq!(a.format, ImageFormat::Png);
    }

    #[test]
    fn legacy_plot_with_bare_flag() {
        let inv = parse(argv(&[
            "plotBsdf",
            "bsdfmodel=GGX()",
            "filename=p.pfm",
            "plot=sample",
            "samples=16",
            "maskZero",
            "view=[0,1,1]",
            "scale=2",
        ]))
        .unwrap();
        let Job::Plot(p) = inv.job else { panic!() };
        assert_eq!(p.options.kind, PlotKind::Sample);
        assert_eq!(p.options.samples, 16);
        assert!(p.options.mask_zero);
        assert_eq!(p.options.scale, 2.0);
        assert!((p.options.view - DVec3::new(0.0, 1.0, 1.0).normalize()).length() < 1e-15);
        assert_eq!((p.options.width, p.options.height), (512, 256));
    }

    #[test]
    fn validation_errors() {
        let e = |a: &[&str]| match parse(argv(a)) {
            Err(ParseError::Invalid(e)) => e.to_string(),
            Err(ParseError::Clap(e)) => format!("clap: {e}"),
            Ok(_) => "ok".into(),
        };
        let m = e(&["bbm", "render-sphere", "--bsdf", "GGX()", "-o", "a.jpg"]);
        assert!(m.contains(".jpg"), "{m}");
        let m = e(&[
            "bbm",
            "render-sphere",
            "--bsdf",
            "GGX()",
            "-o",
            "a.pfm",
            "--width",
            "0",
        ]);
        assert!(m.contains("positive"), "{m}");
        let m = e(&[
            "bbm",
            "plot",
            "--plot",
            "pdf",
            "--bsdf",
            "GGX()",
            "-o",
            "a.pfm",
            "--samples",
            "0",
        ]);
        assert!(m.contains("samples"), "{m}");
        let m = e(&["bbm", "--importer", "yaml", "eval", "GGX()"]);
        assert!(m.contains("yaml"), "{m}");
        let m = e(&["bbm", "plot", "--bsdf", "GGX()", "-o", "a.pfm"]);
        assert!(m.starts_with("clap:") && m.contains("--plot"), "{m}");
    }
}
