//! `bbm check all --all-models`: every check on every registered model, at its defaults and at
//! parameter sets derived from its parameter table (a sharp and a rough setting of its
//! roughness parameters, and an anisotropic one where it has a 2-vector roughness), and the
//! validation report (Markdown or JSON) built from the results.

use super::options::ALL_THETA;
use super::{AllOptions, CheckResult, Outcome, Status, CHECKS};
use crate::bsdf::{to_bsdf_string, Bsdf};
use crate::error::{Error, Result};
use crate::format::fmt_g;
use crate::math::stats::sidak;
use crate::params::{ParamFlags, ParamKind, ParamSpec, ParamValue, Params};
use crate::registry::{ModelRegistration, Registry};
use crate::tools::wasted::{self, Waste};
use serde_json::json;
use std::path::Path;

/// One model instance to check.
#[derive(Debug)]
pub struct ModelConfig {
    pub model: &'static str,
    /// `default`, `sharp`, `rough`, `anisotropic`.
    pub label: String,
    pub bsdf: Box<dyn Bsdf>,
}

/// A model left out, and why.
#[derive(Clone, Debug)]
pub struct Skipped {
    pub model: String,
    pub label: String,
    pub reason: String,
}

/// The statistical checks (those with a significance level).
pub const STATISTICAL: [&str; 3] = ["reflectance", "pdfInt", "sample"];

fn first(v: &Option<ParamValue>) -> Option<f64> {
    v.as_ref().and_then(|v| v.numbers().first().copied())
}

/// (sharp, rough) values of a roughness parameter, derived from its default, bounds and
/// typical range. A parameter whose default exceeds 2 is an exponent-like sharpness (Phong's
/// n: large is sharp); otherwise a roughness (GGX's α: small is sharp).
pub fn sharp_and_rough(spec: &ParamSpec) -> Option<(f64, f64)> {
    let d = first(&spec.default)?;
    if !(d.is_finite() && d > 0.0) {
        return None;
    }
    let (mut lo, mut hi) = (first(&spec.lower)?, first(&spec.upper)?);
    if let Some((tl, th)) = spec.typical {
        lo = lo.max(tl);
        hi = hi.min(th);
    }
    let clamp = |v: f64| v.clamp(lo, hi);
    let (sharp, rough) = if d > 2.0 {
        (clamp(d * 10.0), clamp(d / 8.0))
    } else {
        let rough = if hi <= 2.0 {
            (4.0 * d).max(0.5 * hi)
        } else {
            4.0 * d
        };
        (clamp(d / 4.0), clamp(rough))
    };
    let distinct = |v: f64| v > 0.0 && (v - d).abs() > 1e-12 * d;
    (distinct(sharp) || distinct(rough)).then_some((sharp, rough))
}

fn roughness_params(reg: &ModelRegistration) -> Vec<(usize, &'static ParamSpec, (f64, f64))> {
    reg.params
        .iter()
        .enumerate()
        .filter(|(_, s)| {
            s.flags.contains(ParamFlags::ROUGHNESS)
                && !s.flags.contains(ParamFlags::DEPENDENT)
                && matches!(s.kind, ParamKind::Scalar | ParamKind::Vec2)
        })
        .filter_map(|(i, s)| sharp_and_rough(s).map(|v| (i, s, v)))
        .collect()
}

fn set_value(values: &mut [ParamValue], i: usize, spec: &ParamSpec, v: [f64; 2]) {
    values[i] = match spec.kind {
        ParamKind::Vec2 => ParamValue::Vec2(v),
        _ => ParamValue::Scalar(v[0]),
    };
}

/// The parameter sets of one model: (label, values).
pub fn parameter_sets(reg: &'static ModelRegistration) -> Vec<(String, Vec<ParamValue>)> {
    let Some(defaults): Option<Vec<ParamValue>> =
        reg.params.iter().map(|s| s.default.clone()).collect()
    else {
        return vec![];
    };
    let mut sets = vec![("default".to_string(), defaults.clone())];
    // A switch that is off by default is also checked on (EnergyCompensated's furnace).
    for (i, s) in reg.params.iter().enumerate() {
        if s.default == Some(ParamValue::Bool(false)) {
            let mut v = defaults.clone();
            v[i] = ParamValue::Bool(true);
            sets.push((s.name.to_string(), v));
        }
    }
    let rp = roughness_params(reg);
    if rp.is_empty() {
        return sets;
    }
    for (label, pick) in [("sharp", 0usize), ("rough", 1)] {
        let mut v = defaults.clone();
        for &(i, s, (sh, ro)) in &rp {
            let x = if pick == 0 { sh } else { ro };
            set_value(&mut v, i, s, [x, x]);
        }
        sets.push((label.to_string(), v));
    }
    // Anisotropic: a 2-vector roughness with unequal components, or two scalar roughness
    // parameters of an anisotropic model set apart.
    let geo = |d: f64, x: f64| (d * x).sqrt();
    let d_of = |s: &ParamSpec| first(&s.default).unwrap_or(1.0);
    if let Some(&(i, s, (sh, ro))) = rp.iter().find(|(_, s, _)| s.kind == ParamKind::Vec2) {
        let mut v = defaults.clone();
        let d = d_of(s);
        set_value(&mut v, i, s, [geo(d, sh), geo(d, ro)]);
        sets.push(("anisotropic".to_string(), v));
    } else if reg.anisotropic && rp.len() >= 2 {
        let mut v = defaults.clone();
        let (i0, s0, (sh0, _)) = rp[0];
        let (i1, s1, (_, ro1)) = rp[1];
        set_value(&mut v, i0, s0, [geo(d_of(s0), sh0); 2]);
        set_value(&mut v, i1, s1, [geo(d_of(s1), ro1); 2]);
        sets.push(("anisotropic".to_string(), v));
    }
    sets
}

/// The children a composite is checked with: those of its registered example, else a
/// Lambertian and a GGX.
fn children_for(registry: &Registry, reg: &ModelRegistration) -> Result<Vec<Box<dyn Bsdf>>> {
    if !reg.example.is_empty() {
        let example =
            crate::importer::build_example(reg).map_err(|e| Error::Usage(e.to_string()))?;
        return example
            .children()
            .iter()
            .map(|c| crate::importer::parse_bsdf(&c.to_string()).map_err(Error::Import))
            .collect();
    }
    let mut v = vec![];
    for name in ["Lambertian", "GGX"] {
        if let Some(r) = registry.get(name) {
            v.push(r.build_default()?);
        }
    }
    Ok(v)
}

/// Every model instance the catalogue run checks, and the models skipped.
pub fn configs(
    registry: &Registry,
    data_file: Option<&str>,
) -> Result<(Vec<ModelConfig>, Vec<Skipped>)> {
    let mut out = vec![];
    let mut skipped = vec![];
    for &reg in registry.models() {
        let needs_file = reg.params.iter().any(|s| s.default.is_none());
        // `--merl` is Merl's file; another model reading data (Rgl) needs its own format.
        let takes_merl = reg.name == "Merl";
        if needs_file && (data_file.is_none() || !takes_merl) {
            let reason = if takes_merl {
                "needs a data file (give --merl FILE)"
            } else {
                "needs a data file of its own format (--merl gives Merl's)"
            };
            skipped.push(Skipped {
                model: reg.name.into(),
                label: "default".into(),
                reason: reason.into(),
            });
            continue;
        }
        let sets = if needs_file {
            let v: Vec<ParamValue> = reg
                .params
                .iter()
                .map(|s| match (&s.default, s.kind) {
                    (Some(d), _) => d.clone(),
                    (None, _) => ParamValue::Text(data_file.unwrap_or_default().to_string().into()),
                })
                .collect();
            vec![("default".to_string(), v)]
        } else {
            parameter_sets(reg)
        };
        for (label, values) in sets {
            let params = Params::new(reg.params, values);
            let children = if reg.takes_children {
                children_for(registry, reg)?
            } else {
                vec![]
            };
            match (reg.build)(&params, children) {
                Ok(bsdf) => out.push(ModelConfig {
                    model: reg.name,
                    label,
                    bsdf,
                }),
                // The data file was given for these: that it does not work is an error.
                Err(e) if needs_file => {
                    return Err(Error::Usage(format!(
                        "{}: cannot build {} from it: {e}",
                        data_file.unwrap_or_default(),
                        reg.name
                    )))
                }
                Err(e) => skipped.push(Skipped {
                    model: reg.name.into(),
                    label,
                    reason: format!("cannot be built: {e}"),
                }),
            }
        }
    }
    Ok((out, skipped))
}

/// The options of a validation report (`check all --all-models`, or `check all BSDF
/// --report`).
#[derive(Clone, Debug, PartialEq)]
pub struct CatalogueOptions {
    /// The checks' options, before `all`'s own defaults; their seed and significance are
    /// replaced by the two below.
    pub checks: AllOptions,
    /// The seed of every check.
    pub seed: u64,
    /// The overall significance: each statistical criterion of a catalogue run gets its
    /// Šidák share.
    pub significance: f64,
    /// Data file for the models that need one (Merl); without it they are skipped.
    pub data_file: Option<String>,
}

impl Default for CatalogueOptions {
    fn default() -> Self {
        CatalogueOptions {
            checks: AllOptions::default(),
            seed: 0,
            significance: super::options::DEFAULT_SIGNIFICANCE,
            data_file: None,
        }
    }
}

impl CatalogueOptions {
    /// The significance, then every check's bounds at the catalogue's options, before any
    /// work.
    pub fn validate(&self) -> Result<()> {
        super::options::check_significance(self.significance)?;
        self.checks.for_all().check_bounds()
    }
}

/// The results of a catalogue run: the validation report (Markdown or JSON).
#[derive(Clone, Debug)]
pub struct CatalogueReport {
    pub seed: u64,
    /// Overall significance and the per-criterion level after Šidák over the catalogue.
    pub significance: f64,
    pub per_criterion: f64,
    /// The options the checks ran with (before the catalogue correction).
    pub options: AllOptions,
    pub rows: Vec<Row>,
    pub skipped: Vec<Skipped>,
}

#[derive(Clone, Debug)]
pub struct Row {
    pub model: String,
    pub label: String,
    pub bsdf: String,
    pub reports: Vec<CheckResult>,
    /// Wasted samples at the report's views (crate::tools::wasted).
    pub wasted: Vec<Waste>,
}

impl Row {
    pub fn outcome(&self) -> Outcome {
        Outcome::of(self.reports.iter().map(|r| r.outcome()))
    }
    pub fn passed(&self) -> bool {
        self.outcome() == Outcome::Pass
    }
}

impl CatalogueReport {
    /// A catalogue of one model (for `bbm check all BSDF --report`).
    pub fn single(
        bsdf: &str,
        model: &str,
        opts: &CatalogueOptions,
        reports: Vec<CheckResult>,
    ) -> Self {
        CatalogueReport {
            seed: opts.seed,
            significance: opts.significance,
            per_criterion: opts.significance,
            options: opts.checks.clone(),
            rows: vec![Row {
                model: model.into(),
                label: "given".into(),
                bsdf: bsdf.into(),
                reports,
                wasted: vec![],
            }],
            skipped: vec![],
        }
    }

    pub fn outcome(&self) -> Outcome {
        Outcome::of(self.rows.iter().map(|r| r.outcome()))
    }

    pub fn passed(&self) -> bool {
        self.outcome() == Outcome::Pass
    }

    pub fn json(&self) -> serde_json::Value {
        json!({
            "seed": self.seed,
            "significance": self.significance,
            "significance_per_criterion": self.per_criterion,
            "passed": self.passed(),
            "outcome": self.outcome(),
            "results": self.rows.iter().map(|r| json!({
                "model": r.model, "label": r.label, "bsdf": r.bsdf, "passed": r.passed(),
                "outcome": r.outcome(),
                "checks": r.reports.iter().map(|c| c.json()).collect::<Vec<_>>(),
                "wasted_samples": wasted::json(&r.wasted),
            })).collect::<Vec<_>>(),
            "skipped": self.skipped.iter().map(|s| json!({
                "model": s.model, "label": s.label, "reason": s.reason,
            })).collect::<Vec<_>>(),
        })
    }

    /// Plain-text table for the terminal.
    pub fn table(&self) -> String {
        let mut s = format!("{:<28} {:<12}", "model", "parameters");
        for c in CHECKS {
            s.push_str(&format!(" {c:<12}"));
        }
        s.push('\n');
        for r in &self.rows {
            s.push_str(&format!("{:<28} {:<12}", r.model, r.label));
            for c in &r.reports {
                s.push_str(&format!(" {:<12}", c.outcome().label()));
            }
            s.push('\n');
        }
        for k in &self.skipped {
            s.push_str(&format!(
                "{:<28} {:<12} skipped: {}\n",
                k.model, k.label, k.reason
            ));
        }
        let count = |o: Outcome| self.rows.iter().filter(|r| r.outcome() == o).count();
        s.push_str(&format!(
            "{} model configurations, {} with a failure, {} inconclusive, {} skipped.\n",
            self.rows.len(),
            count(Outcome::Fail),
            count(Outcome::Inconclusive),
            self.skipped.len()
        ));
        s
    }

    /// The Markdown report (docs/validation.md).
    pub fn markdown(&self) -> String {
        let mut s = self.markdown_header();
        s.push_str(&self.markdown_table());
        s.push_str("\n## Parameter sets\n\n");
        for r in &self.rows {
            s.push_str(&format!("- {} ({}): `{}`\n", r.model, r.label, r.bsdf));
        }
        s.push_str(&self.markdown_failures());
        s.push_str(&self.markdown_by_design());
        s.push_str(&wasted::markdown(
            self.rows
                .iter()
                .map(|r| (r.model.as_str(), r.label.as_str(), &r.wasted[..])),
        ));
        if !self.skipped.is_empty() {
            s.push_str("\n## Skipped\n\n");
            for k in &self.skipped {
                s.push_str(&format!("- {} ({}): {}\n", k.model, k.label, k.reason));
            }
        }
        s.push_str(BBM_NOTE);
        s
    }

    /// The title, how the report was made, the strength and significance, the count passing.
    fn markdown_header(&self) -> String {
        let mut s = String::new();
        s.push_str("# Validation report: every check on every model\n\n");
        s.push_str(&format!(
            "Generated by `bbm check all --all-models --report docs/validation.md` (bbm {}, seed {}). \
             Do not edit by hand: re-run the command. How each check works and what it accepts: \
             [checks.md](checks.md).\n\n",
            env!("CARGO_PKG_VERSION"),
            self.seed
        ));
        s.push_str(&format!(
            "Strength: {}. Significance: overall {} over the {} statistical criteria of the run \
             (Šidák), that is {} per criterion, before each check's own correction over its \
             trials and directions. Reciprocity, adjoint and pdf are deterministic rules \
             (round-off tolerances). Parameter sets: `default` is the model's defaults; `sharp` \
             and `rough` move every roughness parameter (flag ROUGHNESS) of the model's \
             parameter table towards a sharp and a rough setting; `anisotropic` gives a \
             2-vector roughness unequal components.\n\n",
            strength_text(&self.options),
            fmt_g(self.significance),
            STATISTICAL.len() * self.rows.len(),
            fmt_g(self.per_criterion)
        ));
        let passed = self.rows.iter().filter(|r| r.passed()).count();
        s.push_str(&format!(
            "**{passed} of {} model configurations pass every check.**\n\n",
            self.rows.len()
        ));
        s
    }

    /// One row per model configuration, one column per check: verdict and key figure.
    fn markdown_table(&self) -> String {
        let mut s = String::from("| model | parameters |");
        for c in CHECKS {
            s.push_str(&format!(" {c} |"));
        }
        s.push_str("\n|---|---|");
        for _ in CHECKS {
            s.push_str("---|");
        }
        s.push('\n');
        for r in &self.rows {
            s.push_str(&format!("| {} | {} |", r.model, r.label));
            for c in &r.reports {
                let label = match c.outcome() {
                    Outcome::Fail => "**FAIL**",
                    o => o.label(),
                };
                s.push_str(&format!(" {label} {} |", c.summary.replace('|', "\\|")));
            }
            s.push('\n');
        }
        s
    }

    /// The FAIL and INCONCLUSIVE rows, each with its failed or unjudged criteria.
    fn markdown_failures(&self) -> String {
        let failing: Vec<&Row> = self.rows.iter().filter(|r| !r.passed()).collect();
        if failing.is_empty() {
            return String::new();
        }
        let mut s = String::from("\n## Failures\n\n");
        for r in failing {
            s.push_str(&format!(
                "### {} ({})\n\n`{}`\n\n",
                r.model, r.label, r.bsdf
            ));
            if let Some(k) = known_failure(&r.model, &r.label) {
                s.push_str(&format!("Known and explained: {}\n\n", k.reason));
            }
            for c in &r.reports {
                let judged = c
                    .criteria
                    .iter()
                    .filter(|k| matches!(k.status, Status::Fail | Status::Inconclusive));
                for f in judged {
                    s.push_str(&format!(
                        "- {}: {} {}: {}; measured {}\n",
                        c.check,
                        f.status.label(),
                        f.name,
                        f.rule,
                        f.measured
                    ));
                }
            }
            s.push('\n');
        }
        s
    }

    /// The models whose non-reciprocity is by design (an INFO criterion saying so).
    fn markdown_by_design(&self) -> String {
        let notes: Vec<(&Row, &CheckResult, &super::Criterion)> = self
            .rows
            .iter()
            .flat_map(|r| {
                r.reports.iter().flat_map(move |c| {
                    c.criteria
                        .iter()
                        .filter(|k| k.status == Status::Info && k.measured.contains("by design"))
                        .map(move |k| (r, c, k))
                })
            })
            .collect();
        if notes.is_empty() {
            return String::new();
        }
        let mut s = String::from("\n## Non-reciprocal by design\n\n");
        for (r, c, k) in notes {
            s.push_str(&format!(
                "- {} ({}), {}: {}\n",
                r.model, r.label, c.check, k.measured
            ));
        }
        s
    }
}

/// A model configuration that fails a check for a reason that lies in the model as BBM
/// defines it (and bbm reproduces), not in bbm's code. The test suite requires exactly these to
/// fail, so the list cannot go stale, and the report explains them.
#[derive(Debug, Clone, Copy)]
pub struct KnownFailure {
    pub model: &'static str,
    pub label: &'static str,
    pub check: &'static str,
    pub reason: &'static str,
}

/// The explained failures of `bbm check all --all-models` at its parameter sets: none (the He
/// family follows He et al.'s eq. 78 and HeHolzschuch sums its series to convergence; see
/// docs/deviations.md). A model whose definition makes a check fail would be listed here.
pub const KNOWN_FAILURES: &[KnownFailure] = &[];

/// The known failure of a model configuration, if any.
pub fn known_failure(model: &str, label: &str) -> Option<&'static KnownFailure> {
    KNOWN_FAILURES
        .iter()
        .find(|k| k.model == model && k.label == label)
}

/// How BBM 0.5.1 itself fares where its sampling is known to be wrong (the spec's §8).
const BBM_NOTE: &str = "
## How BBM 0.5.1 fares

BBM's own `checkBsdf sample` integrates each bin by Monte Carlo, keeps bins by their observed
count, pools nothing, miscounts degrees of freedom and corrects for nothing, and its
documentation calls the test unreliable. Read with the rigorous test above, BBM's sampling is
wrong in these places (bbm's models follow the papers instead; see deviations.md):

- Beckmann visible-normal sampling uses exp(−cos²θ) instead of exp(−cot²θ) in its CDF
  normalisation, so CookTorrance, LowCookTorrance, CookTorranceWalter, CookTorranceHeitz and
  NganCookTorrance draw samples that do not follow their pdf (they fail chi-square in BBM).
- CookTorrance and LowCookTorrance feed the unnormalised Beckmann D into the visible-normal pdf:
  the pdf integrates to about π (it fails pdfInt and the mass criterion in BBM).
- The tabulated ndf_sampler (He, HeWestin, HeHolzschuch, NganHe, Merl) uses the Jacobian
  constant π²/4 instead of √(2π): the pdf is 1.589% too large (a scale error the mass
  criterion and the chi-square test catch), and is zero for θ_h below about 7.8e-5 rad.
- AshikhminShirleyFull returns a sample pdf that mixes the pdfs of two different directions,
  so sample().pdf differs from pdf() (it fails the pdf check in BBM).
- RibardiereAnisotropic samples its anisotropic Student-t NDF with the wrong radial scale, and
  GGXHeitz's anisotropic G1 uses αx·αy instead of the projected roughness: both fail
  chi-square in BBM at anisotropic settings.

Its values fail the energy check in these places (bbm follows the papers; see deviations.md):

- He and HeHolzschuch drop the wave number from the exponent of He et al.'s eq. 78, so the
  lobe is 4π²/λ² wider than its normalisation assumes: He() reflects up to ~6 times the
  incident light. HeHolzschuch's 10 series terms leave rough surfaces near 0 and their
  sampling table empty, and the adaptive series of the others stops on the smallest
  channel's term (blue cut by up to 35 %).
- Bagher takes its dependent K, Λ, c, θ0, k as fixed defaults (K = 7.5, no masking), so
  Bagher(alpha = 0.4) reflects more light than it receives.
";

fn strength_text(o: &AllOptions) -> String {
    let samples = |s: Option<usize>| s.unwrap_or(100_000);
    format!(
        "reflectance {} samples at {} out directions; reciprocity and adjoint {} pairs; pdf {} \
         samples (checkBelowHorizon); pdfInt {} samples x {} trials; sample {} samples x {} \
         trials, {} x {} bins, {} pdf evaluations per bin at least",
        samples(o.reflectance.samples),
        o.reflectance.directions.unwrap_or(ALL_THETA),
        samples(o.reciprocity.samples),
        samples(o.pdf.samples),
        samples(o.pdf_int.samples),
        o.pdf_int.trials.unwrap_or(10),
        samples(o.sample.samples),
        o.sample.trials.unwrap_or(10),
        o.sample.theta_bins.unwrap_or(10),
        o.sample.phi_bins.unwrap_or(20),
        o.sample.pdf_samples.unwrap_or(4096)
    )
}

/// Every check on one model with the `all` options ([`AllOptions::for_all`]).
pub fn run_model(bsdf: &dyn Bsdf, opts: &AllOptions) -> Result<Vec<CheckResult>> {
    let all = opts.for_all();
    CHECKS
        .iter()
        .map(|c| super::run_check(c, bsdf, &all))
        .collect()
}

/// Run the whole catalogue: each statistical criterion at the Šidák share of
/// `opts.significance`, no plots.
pub fn run_catalogue(opts: &CatalogueOptions, quiet: bool) -> Result<CatalogueReport> {
    let registry = Registry::global()?;
    let (cfgs, skipped) = configs(registry, opts.data_file.as_deref())?;
    let per = sidak(opts.significance, (STATISTICAL.len() * cfgs.len()).max(1));
    let mut o = opts
        .checks
        .clone()
        .with_seed_and_significance(opts.seed, per);
    o.sample.plot = None;
    let mut rows = vec![];
    for c in &cfgs {
        let reports = run_model(c.bsdf.as_ref(), &o)?;
        let row = Row {
            model: c.model.into(),
            label: c.label.clone(),
            bsdf: to_bsdf_string(c.bsdf.as_ref()),
            reports,
            wasted: wasted::wasted_at_views(
                c.bsdf.as_ref(),
                opts.checks.sample.samples.unwrap_or(100_000),
                opts.seed,
            ),
        };
        if !quiet {
            let fails: Vec<String> = row
                .reports
                .iter()
                .filter(|r| !r.passed())
                .map(|r| format!("{} {}", r.outcome().label(), r.check))
                .collect();
            crate::console::note(format_args!(
                "{:<28} {:<12} {}",
                row.model,
                row.label,
                if fails.is_empty() {
                    "PASS".to_string()
                } else {
                    fails.join(", ")
                }
            ));
        }
        rows.push(row);
    }
    Ok(CatalogueReport {
        seed: opts.seed,
        significance: opts.significance,
        per_criterion: per,
        options: opts.checks.clone(),
        rows,
        skipped,
    })
}

/// The format of a report path, by extension: Markdown or JSON.
fn report_format(path: &Path) -> Result<bool> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("md") | Some("markdown") => Ok(true),
        Some("json") => Ok(false),
        _ => Err(Error::Usage(format!(
            "{}: unknown report format (use .md or .json)",
            path.display()
        ))),
    }
}

/// Refuse a report path before any work: an unknown format, a directory, a missing folder.
pub fn check_report_path(path: &Path) -> Result<()> {
    report_format(path)?;
    if path.is_dir() {
        return Err(Error::Usage(format!(
            "{}: is a directory (give the report file's name)",
            path.display()
        )));
    }
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() && !d.is_dir() => Err(Error::Usage(format!(
            "{}: the folder {} does not exist",
            path.display(),
            d.display()
        ))),
        _ => Ok(()),
    }
}

/// Refuse a data file (`--merl`) that cannot be read, before any work.
pub fn check_data_file(file: &str) -> Result<()> {
    let path = Path::new(file);
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => Ok(()),
        Ok(_) => Err(Error::Usage(format!(
            "{file}: not a file (--merl takes a data file)"
        ))),
        Err(e) => Err(Error::io(path, e)),
    }
}

/// Write a report: `.md` Markdown, `.json` JSON (to a temporary file, then renamed; nothing
/// is left behind on failure).
pub fn write_report(cat: &CatalogueReport, path: &Path) -> Result<()> {
    check_report_path(path)?;
    let text = if report_format(path)? {
        cat.markdown()
    } else {
        serde_json::to_string_pretty(&cat.json()).expect("json") + "\n"
    };
    crate::image::write_atomic(path, |f| std::io::Write::write_all(f, text.as_bytes()))
}
