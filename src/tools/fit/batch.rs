//! `bbm fit` over many (model, reference) pairs in one run: jobs are grouped by reference, so
//! that each reference is read and evaluated once; groups, the jobs of a group, the starts of a
//! fit and the loss's work units all run in parallel on one rayon pool. Each finished fit is
//! written at once (so an interrupted batch keeps what it finished); the failures are reported
//! together at the end.

use super::driver::{self, FitReport, FitSettings, Ticker};
use super::fitfile::{self, Entry};
use crate::error::{Error, Result};
use crate::tools::progress::Progress;
use crate::tools::Context;
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// One fit to run.
#[derive(Clone, Debug, PartialEq)]
pub struct FitJob {
    /// The model to fit (its values are the first start).
    pub model: String,
    /// What to fit it to.
    pub reference: String,
    /// The fit file to add the result to (`None`: only print it).
    pub output: Option<PathBuf>,
    /// The material name of the result.
    pub name: String,
}

/// A validated `bbm fit` run.
#[derive(Clone, Debug, PartialEq)]
pub struct FitConfig {
    pub jobs: Vec<FitJob>,
    pub settings: FitSettings,
    pub replace: bool,
    pub json: bool,
}

/// A short name for a reference argument: the material of `FILE:MATERIAL`, or the file stem of
/// `Merl("dir/alum-bronze.binary")`; `None` otherwise.
pub fn reference_label(arg: &str) -> Option<String> {
    if let Some((_, material)) = crate::fits::parse_reference(arg) {
        return Some(material.to_string());
    }
    let expr = crate::importer::string::parse(arg).ok()?;
    if expr.name != "Merl" {
        return None;
    }
    match &expr.args.first()?.value {
        crate::importer::ast::Expr::Text(t, _) => std::path::Path::new(t)
            .file_stem()
            .and_then(|s| s.to_str())
            .map(|s| s.trim_end_matches(".binary").to_string()),
        _ => None,
    }
}

/// A short name for a model: its name, or its children's joined by `+` for an aggregate
/// (`Lambertian+GGX`).
pub fn model_label(model: &dyn crate::bsdf::Bsdf) -> String {
    if model.children().is_empty() {
        model.name().to_string()
    } else {
        let names: Vec<String> = model
            .children()
            .iter()
            .map(|c| model_label(c.as_ref()))
            .collect();
        names.join("+")
    }
}

/// What can only be checked on this machine before the work: every fit file can be written
/// and takes the material (a malformed file or a taken name is refused now, not after hours of
/// fitting), and the direction pairs of the references fitted at once fit in memory.
pub fn preflight(config: &FitConfig, threads: usize) -> Result<()> {
    for j in &config.jobs {
        if let Some(out) = &j.output {
            fitfile::check_writable(out, &j.name, config.replace)?;
        }
    }
    let s = &config.settings;
    let pairs = s
        .direction_set(false)
        .size()
        .max(s.direction_set(true).size()) as u64;
    let references = config.jobs.len().min(threads.max(1)) as u64;
    // Per pair: two directions, a measure and the reference's values, about twice over
    // while a target is built; per reference being read, a MERL table at most.
    let per_reference = pairs.saturating_mul(200) + crate::models::merl::ENTRIES as u64 * 24;
    crate::limits::check_memory(
        "the fits' direction pairs",
        per_reference.saturating_mul(references),
        "use fewer pairs (--bbm-in, --bbm-out, --merl-stride, --strata) or fewer --threads",
    )
}

/// The outcome of one job.
struct Done {
    job: usize,
    result: Result<FitReport>,
}

/// Run every job; returns the exit code (0) or the failures as one error.
pub fn run(config: &FitConfig, ctx: &Context) -> Result<i32> {
    let s = &config.settings;
    let per_fit = s.starts.max(1) as u64 * s.options.max_iterations.max(1);
    let progress = Progress::new(per_fit * config.jobs.len() as u64, "fit", ctx.quiet);
    let bar = progress.ticker();
    let ticker = Ticker {
        on_tick: Arc::new(move |n, best| {
            bar.inc(n);
            if best.is_finite() {
                bar.set_message(format!("loss {best:.4e}"));
            }
        }),
    };
    let mut groups: Vec<(String, Vec<usize>)> = vec![];
    for (i, j) in config.jobs.iter().enumerate() {
        match groups.iter_mut().find(|g| g.0 == j.reference) {
            Some(g) => g.1.push(i),
            None => groups.push((j.reference.clone(), vec![i])),
        }
    }
    let mut done: Vec<Done> = groups
        .par_iter()
        .flat_map_iter(|(reference, jobs)| run_group(config, ctx, reference, jobs, &ticker))
        .collect();
    progress.finish();
    done.sort_by_key(|d| d.job);
    report(config, ctx, done)
}

fn run_group(
    config: &FitConfig,
    ctx: &Context,
    reference: &str,
    jobs: &[usize],
    ticker: &Ticker,
) -> Vec<Done> {
    let target = ctx
        .load_bsdf(reference)
        .and_then(|r| driver::target_for(r.bsdf.as_ref(), &config.settings));
    let target = match target {
        Ok(t) => t,
        Err(e) if jobs.len() == 1 => {
            return vec![Done {
                job: jobs[0],
                result: Err(e),
            }]
        }
        Err(e) => {
            let msg = e.to_string();
            return jobs
                .iter()
                .map(|&job| Done {
                    job,
                    result: Err(Error::Input(format!(
                        "the reference `{reference}` cannot be used: {msg}"
                    ))),
                })
                .collect();
        }
    };
    jobs.par_iter()
        .map(|&job| {
            let j = &config.jobs[job];
            let result = ctx.load_bsdf(&j.model).and_then(|m| {
                let rep = driver::fit(m.bsdf.as_ref(), &target, &config.settings, ticker)?;
                if let Some(out) = &j.output {
                    let entry = Entry {
                        material: j.name.clone(),
                        bsdf: rep.bsdf.clone(),
                        comment: Some(comment(&rep, reference)),
                    };
                    fitfile::write_entry(out, &entry, config.replace)?;
                }
                Ok(rep)
            });
            Done { job, result }
        })
        .collect()
}

fn comment(rep: &FitReport, reference: &str) -> String {
    let r: String = reference
        .chars()
        .map(|c| if c == '\n' || c == '\r' { ' ' } else { c })
        .collect();
    format!(
        "bbm fit: {} loss {:.6e} to {r}",
        rep.loss_kind.name(),
        rep.loss
    )
}

fn report(config: &FitConfig, ctx: &Context, done: Vec<Done>) -> Result<i32> {
    let mut failures = vec![];
    let mut fits = vec![];
    let mut failed_json = vec![];
    let mut out = crate::console::Stdout::new();
    for d in &done {
        let j = &config.jobs[d.job];
        match &d.result {
            Ok(rep) => {
                if config.json {
                    let mut v = rep.to_json();
                    v["name"] = serde_json::json!(j.name);
                    v["model"] = serde_json::json!(j.model);
                    v["reference"] = serde_json::json!(j.reference);
                    v["output"] =
                        serde_json::json!(j.output.as_ref().map(|p| p.display().to_string()));
                    fits.push(v);
                } else {
                    out.line(format_args!("{} = {}", j.name, rep.bsdf))?;
                    if !ctx.quiet {
                        crate::console::note(summary(j, rep));
                    }
                }
            }
            Err(e) => {
                failures.push(format!("fitting `{}` to `{}`: {e}", j.model, j.reference));
                failed_json.push(serde_json::json!({
                    "name": j.name, "model": j.model, "reference": j.reference,
                    "error": e.to_string(),
                }));
            }
        }
    }
    if config.json {
        let doc = serde_json::json!({"fits": fits, "failed": failed_json});
        out.line(serde_json::to_string_pretty(&doc).unwrap_or_default())?;
    }
    out.finish()?;
    let total = done.len();
    match failures.len() {
        0 => Ok(0),
        // One fit: its own error, with its own exit code.
        1 if total == 1 => Err(done
            .into_iter()
            .find_map(|d| d.result.err())
            .unwrap_or_else(|| Error::Input(failures.remove(0)))),
        n => Err(Error::Input(format!(
            "{n} of {total} fits failed:\n{}",
            failures.join("\n")
        ))),
    }
}

fn summary(j: &FitJob, rep: &FitReport) -> String {
    let to = j
        .output
        .as_ref()
        .map(|p| format!(" -> {}", p.display()))
        .unwrap_or_default();
    format!(
        "{}: {} loss {:.6e} (from {:.6e}; {}{}, best of {} starts, {} reached it, {} evaluations, {:.2} s){to}",
        j.name,
        rep.loss_kind.name(),
        rep.loss,
        rep.initial_loss,
        rep.optimizer.name(),
        match rep.gradients {
            "exact" => " with exact gradients",
            "central differences" => " with central-difference gradients",
            _ => "",
        },
        rep.starts.len(),
        rep.reached_best,
        rep.starts
            .iter()
            .map(|s| s.outcome.evaluations)
            .sum::<u64>(),
        rep.seconds
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_of_references_and_models() {
        assert_eq!(
            reference_label("Merl(\"data/alum-bronze.binary\")").as_deref(),
            Some("alum-bronze")
        );
        assert_eq!(
            reference_label("ngan_ward:gold-paint").as_deref(),
            Some("gold-paint")
        );
        assert_eq!(reference_label("GGX(roughness = 0.2)"), None);
        let m = crate::parse_bsdf("Aggregate(Lambertian(), GGX())").unwrap();
        assert_eq!(model_label(m.as_ref()), "Lambertian+GGX");
    }
}
