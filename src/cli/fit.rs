//! `bbm fit`: its clap definition and the validation into a [`FitConfig`] (every model parsed,
//! every parameter name checked, every output file checked writable, before any fitting).

use crate::error::{Error, Result};
use crate::importer::BsdfImporter;
use crate::tools::fit::batch::{model_label, reference_label};
use crate::tools::fit::directions::MAX_SAMPLES;
use crate::tools::fit::fitfile;
use crate::tools::fit::optimizer::OptOptions;
use crate::tools::fit::space::{ModelTree, ParamSpace};
use crate::tools::fit::{DirectionChoice, FitConfig, FitJob, FitSettings, LossKind, OptimizerKind};
use clap::Args;
use std::path::PathBuf;

/// Options of `bbm fit`.
#[derive(Args, Debug, Clone)]
#[command(after_help = "Examples:\n  \
    bbm fit 'Aggregate(Lambertian(), CookTorrance())' --to 'Merl(\"alum-bronze.binary\")' -o mine.fit\n  \
    bbm fit 'Aggregate(Lambertian(), NganCookTorrance())' --to ngan_cooktorrance:alum-bronze --loss ngan --json\n  \
    bbm fit 'GGX()' 'CookTorrance()' --to 'Merl(\"a.binary\")' --to 'Merl(\"b.binary\")' -o '{model}.fit'\n  \
    bbm fit --list jobs.tsv --starts 8\n\n\
    The result is added to FILE.fit as `MATERIAL = BSDF` (use it as FILE.fit:MATERIAL anywhere) \
    and printed on stdout. Losses, direction sets and optimisers: docs/fitting.md.")]
pub struct FitArgs {
    /// The model to fit, whose values are the first start: a model string, @FILE or
    /// FILE.fit:MATERIAL (several: each one is fitted to each reference)
    #[arg(value_name = "MODEL", required_unless_present = "list")]
    pub models: Vec<String>,
    /// What to fit to: `Merl("file.binary")`, FILE.fit:MATERIAL, a model string or @FILE
    /// (repeat for several)
    #[arg(
        long = "to",
        alias = "reference",
        value_name = "REFERENCE",
        required_unless_present = "list"
    )]
    pub references: Vec<String>,
    /// Fit file to add the results to (`{model}` stands for the model's label, e.g.
    /// Lambertian+GGX); without it the fits are only printed
    #[arg(
        short = 'o',
        long = "output",
        alias = "filename",
        value_name = "FILE.fit"
    )]
    pub output: Option<String>,
    /// Material name (`{ref}`: a Merl file's stem or a fit material's name; `{model}`: the
    /// model's label) [default: {ref}]
    #[arg(long, value_name = "MATERIAL")]
    pub name: Option<String>,
    /// Jobs, one a line, tab-separated: MODEL, REFERENCE[, FILE.fit[, MATERIAL]] (missing
    /// columns come from -o and --name; `#` starts a comment line)
    #[arg(long, value_name = "FILE", conflicts_with_all = ["models", "references"])]
    pub list: Option<PathBuf>,
    /// Replace a material that the fit file already has
    #[arg(long)]
    pub replace: bool,
    /// The loss to minimise
    #[arg(long, value_enum, default_value_t = LossKind::L2)]
    pub loss: LossKind,
    /// The optimiser
    #[arg(long, value_enum, default_value_t = OptimizerKind::Auto)]
    pub optimizer: OptimizerKind,
    /// Starts per fit: the model's own values, then random points in the parameters'
    /// typical ranges (from --seed)
    #[arg(long, default_value_t = 4, value_name = "N")]
    pub starts: usize,
    /// Iterations per start
    #[arg(long, default_value_t = 2000, value_name = "N")]
    pub max_iterations: u64,
    /// Convergence: relative loss tolerance (Nelder-Mead, L-BFGS; of the loss itself, not of the
    /// starting loss) or smallest step (compass)
    /// [default: 1e-10; compass: 1.1920929e-7, BBM's]
    #[arg(long, value_name = "T")]
    pub tolerance: Option<f64>,
    /// Convergence: absolute loss tolerance (Nelder-Mead, L-BFGS), for losses near zero; a
    /// start stops when its loss improved by at most tolerance·|loss| + this over its last
    /// iterations [default: 1e-20]
    #[arg(long, value_name = "A")]
    pub abs_tolerance: Option<f64>,
    /// Initial step: compass's, in the parameters' units, or Nelder-Mead's simplex edge in
    /// unbounded coordinates [default: compass 1 (BBM's), else 0.5]
    #[arg(long, value_name = "S")]
    pub step: Option<f64>,
    /// Hold a parameter at its value (`Model.param`, or `param` when unambiguous; repeatable)
    #[arg(long, value_name = "PARAM")]
    pub fix: Vec<String>,
    /// Optimise the scale (albedo) parameters with the others instead of solving them by
    /// bounded linear least squares (which L2-type losses allow)
    #[arg(long)]
    pub no_closed_form: bool,
    /// Direction pairs the loss sums over
    #[arg(long, value_enum, default_value_t = DirectionChoice::Auto)]
    pub directions: DirectionChoice,
    /// BBM's grid: incident (φ, θ) sample counts
    #[arg(long, default_value = "90,30", value_name = "NPHI,NTHETA", value_parser = parse_counts::<2>)]
    pub bbm_in: [usize; 2],
    /// BBM's grid: outgoing (φ, θ) sample counts
    #[arg(long, default_value = "1,9", value_name = "NPHI,NTHETA", value_parser = parse_counts::<2>)]
    pub bbm_out: [usize; 2],
    /// MERL's grid: keep every n-th cell along θh, θd and φd
    #[arg(long, default_value = "1,1,1", value_name = "H,D,P", value_parser = parse_counts::<3>)]
    pub merl_stride: [usize; 3],
    /// Stratified set: N×N strata per direction (N⁴ pairs)
    #[arg(long, default_value_t = 16, value_name = "N")]
    pub strata: usize,
    /// Leave out pairs with θi or θo above DEG [default: 80 for ngan, e1, e2; 90 otherwise]
    #[arg(long, value_name = "DEG")]
    pub max_theta: Option<f64>,
    /// Print a JSON report on stdout: parameters, losses, every start's loss history
    #[arg(long)]
    pub json: bool,
}

/// Parse `a,b[,c]` (or `[a, b]`) positive counts.
pub fn parse_counts<const N: usize>(s: &str) -> std::result::Result<[usize; N], String> {
    let t = s.trim();
    let t = t
        .strip_prefix('[')
        .and_then(|t| t.strip_suffix(']'))
        .unwrap_or(t);
    let parts: Vec<&str> = t
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|p| !p.is_empty())
        .collect();
    if parts.len() != N {
        return Err(format!("expected {N} comma-separated counts, got `{s}`"));
    }
    let mut out = [0usize; N];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = p
            .parse::<usize>()
            .ok()
            .filter(|&v| v >= 1)
            .ok_or_else(|| format!("`{p}` is not a positive whole number"))?;
    }
    Ok(out)
}

const MAX_STARTS: usize = 10_000;
const MAX_ITERATIONS: u64 = 100_000_000;

/// Check the options and build the jobs.
pub fn validate(a: FitArgs, importer: &'static dyn BsdfImporter, seed: u64) -> Result<FitConfig> {
    let settings = settings(&a, seed)?;
    let rows = match &a.list {
        Some(path) => read_list(path)?,
        None => a
            .models
            .iter()
            .flat_map(|m| a.references.iter().map(move |r| [m.clone(), r.clone()]))
            .map(|[m, r]| Row {
                model: m,
                reference: r,
                output: None,
                name: None,
                line: 0,
            })
            .collect(),
    };
    if rows.is_empty() {
        return Err(Error::Usage("there is nothing to fit".into()));
    }
    let mut jobs = vec![];
    let mut labels = std::collections::HashMap::new();
    for row in rows {
        let label = match labels.get(&row.model) {
            Some(l) => String::clone(l),
            None => {
                let l = check_model(&row.model, importer, &settings.fixed)?;
                labels.insert(row.model.clone(), l.clone());
                l
            }
        };
        let output = row
            .output
            .clone()
            .or(a.output.clone())
            .map(|o| o.replace("{model}", &label));
        let template = row
            .name
            .clone()
            .or(a.name.clone())
            .unwrap_or_else(|| "{ref}".into());
        let name = material_name(&template, &row.reference, &label, row.line)?;
        jobs.push(FitJob {
            model: row.model,
            reference: row.reference,
            output: output.map(PathBuf::from),
            name,
        });
    }
    check_names(&jobs)?;
    Ok(FitConfig {
        jobs,
        settings,
        replace: a.replace,
        json: a.json,
    })
}

fn settings(a: &FitArgs, seed: u64) -> Result<FitSettings> {
    let compass = a.optimizer == OptimizerKind::Compass;
    let tolerance = a
        .tolerance
        .unwrap_or(if compass { f32::EPSILON as f64 } else { 1e-10 });
    let step = a.step.unwrap_or(if compass { 1.0 } else { 0.5 });
    let abs_tolerance = a
        .abs_tolerance
        .unwrap_or(crate::tools::fit::driver::DEFAULT_ABS_TOLERANCE);
    if !(abs_tolerance.is_finite() && abs_tolerance >= 0.0) {
        return Err(Error::Usage(format!(
            "--abs-tolerance must be a finite number ≥ 0, got {abs_tolerance}"
        )));
    }
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(Error::Usage(format!(
            "--tolerance must be a finite number ≥ 0, got {tolerance}"
        )));
    }
    if !(step.is_finite() && step > 0.0) {
        return Err(Error::Usage(format!(
            "--step must be a positive number, got {step}"
        )));
    }
    if !(1..=MAX_STARTS).contains(&a.starts) {
        return Err(Error::Usage(format!(
            "--starts must be from 1 to {MAX_STARTS}, got {}",
            a.starts
        )));
    }
    if !(1..=MAX_ITERATIONS).contains(&a.max_iterations) {
        return Err(Error::Usage(format!(
            "--max-iterations must be from 1 to {MAX_ITERATIONS}, got {}",
            a.max_iterations
        )));
    }
    if let Some(t) = a.max_theta {
        if !(t > 0.0 && t <= 90.0) {
            return Err(Error::Usage(format!(
                "--max-theta must be in (0, 90] degrees, got {t}"
            )));
        }
    }
    let s = FitSettings {
        loss: a.loss,
        directions: a.directions,
        bbm_in: a.bbm_in,
        bbm_out: a.bbm_out,
        merl_stride: a.merl_stride,
        strata: a.strata,
        max_theta: a.max_theta,
        optimizer: a.optimizer,
        starts: a.starts,
        options: OptOptions {
            max_iterations: a.max_iterations,
            tolerance,
            abs_tolerance,
            x_tolerance: f64::EPSILON,
            step,
        },
        closed_form: !a.no_closed_form,
        fixed: a.fix.clone(),
        seed,
    };
    for is_merl in [false, true] {
        let n = s.direction_set(is_merl).size();
        if n > MAX_SAMPLES as u128 {
            return Err(Error::Usage(format!(
                "the direction set ({}) has {n} pairs, more than {MAX_SAMPLES}",
                s.direction_set(is_merl).describe()
            )));
        }
    }
    if a.strata == 0 {
        return Err(Error::Usage("--strata must be at least 1".into()));
    }
    Ok(s)
}

/// One job as read from the command line or a list file.
struct Row {
    model: String,
    reference: String,
    output: Option<String>,
    name: Option<String>,
    line: usize,
}

fn read_list(path: &std::path::Path) -> Result<Vec<Row>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut rows = vec![];
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let cols: Vec<&str> = line.split('\t').map(str::trim).collect();
        if !(2..=4).contains(&cols.len()) || cols.iter().any(|c| c.is_empty()) {
            return Err(Error::Input(format!(
                "{}:{}: expected 2 to 4 non-empty tab-separated columns (MODEL, REFERENCE[, FILE.fit[, MATERIAL]]), got {}",
                path.display(),
                i + 1,
                cols.len()
            )));
        }
        rows.push(Row {
            model: cols[0].to_string(),
            reference: cols[1].to_string(),
            output: cols.get(2).map(|s| s.to_string()),
            name: cols.get(3).map(|s| s.to_string()),
            line: i + 1,
        });
    }
    Ok(rows)
}

/// Load a model and check that it has free parameters and knows the fixed names; its label.
fn check_model(
    model: &str,
    importer: &'static dyn BsdfImporter,
    fixed: &[String],
) -> Result<String> {
    let imported = crate::bsdf_arg::load_bsdf(model, importer)?;
    let tree = ModelTree::from_bsdf(imported.bsdf.as_ref())?;
    ParamSpace::new(tree, fixed).map_err(|e| match e {
        Error::Usage(m) => Error::Usage(format!("{m} (model `{model}`)")),
        e => e,
    })?;
    Ok(model_label(imported.bsdf.as_ref()))
}

fn material_name(template: &str, reference: &str, model: &str, line: usize) -> Result<String> {
    let mut name = template.replace("{model}", model);
    if name.contains("{ref}") {
        let Some(r) = reference_label(reference) else {
            let at = if line > 0 {
                format!(" (list line {line})")
            } else {
                String::new()
            };
            return Err(Error::Usage(format!(
                "cannot name the fit to `{reference}`{at}: only a Merl file or a FILE.fit:MATERIAL reference has a name; give --name"
            )));
        };
        name = name.replace("{ref}", &r);
    }
    fitfile::check_material_name(&name)?;
    Ok(name)
}

/// Two jobs must not write one material to one file.
fn check_names(jobs: &[FitJob]) -> Result<()> {
    let mut seen = std::collections::HashSet::new();
    for j in jobs {
        let Some(out) = &j.output else { continue };
        if !seen.insert((out.clone(), j.name.clone())) {
            return Err(Error::Usage(format!(
                "two fits would write the material `{}` to {}: name them apart (e.g. --name '{{ref}}-{{model}}' or -o '{{model}}.fit')",
                j.name,
                out.display()
            )));
        }
        if out.extension().and_then(|e| e.to_str()) != Some("fit") {
            return Err(Error::Usage(format!(
                "the output {} must end in .fit (so that `FILE.fit:MATERIAL` finds it)",
                out.display()
            )));
        }
    }
    Ok(())
}
