//! Helpers of the integration tests only: reading BBM's reference tables (tests/data) and the
//! list of documented deviations, and comparing with them. Directions, parameter sets,
//! planted defects and numerical checks are `bbm::testing` (shared with the unit tests).
#![allow(dead_code)]

use bbm::math::DVec3;
use bbm::Spectrum;
use std::path::{Path, PathBuf};

pub fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

/// One row of `eval.tsv` / `fits.tsv`.
#[derive(Debug, Clone)]
pub struct RefRow {
    pub line: usize,
    pub bsdf: String,
    pub wi: DVec3,
    pub wo: DVec3,
    /// eval, diffuse, specular, importance; `None` for BBM's `ERR` rows.
    pub values: Option<[Spectrum; 4]>,
    pub pdf: Option<f64>,
    pub reflectance: Option<Spectrum>,
    pub tag: String,
}

pub const COLUMNS: [&str; 4] = ["eval", "diffuse", "specular", "importance"];

fn nums(s: &str) -> Option<Vec<f64>> {
    s.split_whitespace()
        .map(|t| t.parse::<f64>().ok())
        .collect()
}

fn spectrum(s: &str) -> Option<Spectrum> {
    let v = nums(s)?;
    (v.len() == 3).then(|| Spectrum::new(v[0], v[1], v[2]))
}

fn vec3(s: &str) -> DVec3 {
    let v = nums(s).expect("direction");
    DVec3::new(v[0], v[1], v[2])
}

pub fn read_reference(name: &str) -> Vec<RefRow> {
    let path = data_dir().join("bbm-cpp-0.5.1").join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .enumerate()
        .skip(1)
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            let c: Vec<&str> = l.split('\t').collect();
            let values = (|| {
                Some([
                    spectrum(c[3])?,
                    spectrum(c[4])?,
                    spectrum(c[5])?,
                    spectrum(c[6])?,
                ])
            })();
            RefRow {
                line: i + 1,
                bsdf: c[0].to_string(),
                wi: vec3(c[1]),
                wo: vec3(c[2]),
                values,
                pdf: c.get(7).and_then(|s| s.trim().parse().ok()),
                reflectance: c.get(8).and_then(|s| spectrum(s)),
                tag: c.get(9).map(|s| s.trim().to_string()).unwrap_or_default(),
            }
        })
        .collect()
}

/// The reference README's tolerance: relative 1e-4 or absolute 1e-6, whichever is larger.
pub fn close(ours: f64, theirs: f64) -> bool {
    (ours - theirs).abs() <= (1e-4 * theirs.abs()).max(1e-6)
}

pub fn close_spectrum(ours: Spectrum, theirs: Spectrum) -> bool {
    (0..3).all(|k| close(ours[k], theirs[k]))
}

/// A documented deviation from BBM: rows of `model` (and, if given, only rows whose BSDF
/// string contains `contains`) may differ in `columns`. Read from `tests/data/deviations/*.tsv`
/// (columns: model, contains or `*`, columns (comma list or `*`), reason); each entry must
/// also be explained in docs/deviations.md.
#[derive(Debug, Clone)]
pub struct Deviation {
    pub model: String,
    pub contains: Option<String>,
    pub columns: Vec<String>,
    pub reason: String,
    pub file: String,
}

impl Deviation {
    pub fn covers(&self, model: &str, bsdf: &str, column: &str) -> bool {
        self.model == model
            && self
                .contains
                .as_ref()
                .is_none_or(|c| bsdf.contains(c.as_str()))
            && (self.columns.iter().any(|c| c == "*" || c == column))
    }
}

pub fn read_deviations() -> Vec<Deviation> {
    let dir = data_dir().join("deviations");
    let mut out = vec![];
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .map(|d| d.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    files.sort();
    for f in files {
        if f.extension().and_then(|e| e.to_str()) != Some("tsv") {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        for l in text.lines() {
            if l.trim().is_empty() || l.starts_with('#') {
                continue;
            }
            let c: Vec<&str> = l.split('\t').collect();
            assert!(c.len() >= 4, "{}: bad deviation line `{l}`", f.display());
            out.push(Deviation {
                model: c[0].to_string(),
                contains: (c[1] != "*").then(|| c[1].to_string()),
                columns: c[2].split(',').map(|s| s.trim().to_string()).collect(),
                reason: c[3].to_string(),
                file: f.file_name().unwrap().to_string_lossy().into_owned(),
            });
        }
    }
    out
}

/// The model name a BSDF string starts with.
pub fn model_name(bsdf: &str) -> &str {
    bsdf.split('(').next().unwrap_or("").trim()
}

/// The innermost non-Aggregate model of a fit string, e.g. `NganWard` in
/// `Aggregate(Lambertian(...), NganWard(...))`.
pub fn specular_model_name(bsdf: &str) -> &str {
    bsdf.rsplit_once("), ")
        .map(|(_, r)| model_name(r))
        .unwrap_or_else(|| model_name(bsdf))
}

/// Optional restriction of the reference tests to some models, for work in progress:
/// `BBM_REF_MODELS=GGX,Lambertian cargo test --test reference_eval`.
pub fn model_filter() -> Option<Vec<String>> {
    std::env::var("BBM_REF_MODELS")
        .ok()
        .map(|s| s.split(',').map(|x| x.trim().to_string()).collect())
}

/// bbm's values for the four columns of a reference row ([`COLUMNS`]).
pub fn eval_columns(bsdf: &dyn bbm::Bsdf, wi: DVec3, wo: DVec3) -> [Spectrum; 4] {
    use bbm::{Component, TransportMode};
    [
        bsdf.eval(wi, wo, Component::ALL, TransportMode::Radiance),
        bsdf.eval(wi, wo, Component::DIFFUSE, TransportMode::Radiance),
        bsdf.eval(wi, wo, Component::SPECULAR, TransportMode::Radiance),
        bsdf.eval(wi, wo, Component::ALL, TransportMode::Importance),
    ]
}

/// The comparison of bbm with a reference table (`eval.tsv`, `fits.tsv`): every column must
/// be finite and match within the tolerance or be covered by a documented deviation; the
/// failures are collected per model and reported together by [`Comparison::finish`].
pub struct Comparison {
    deviations: Vec<Deviation>,
    pub failures: std::collections::BTreeMap<String, Vec<String>>,
    /// Values compared.
    pub checked: usize,
    /// Values that differ as a documented deviation allows.
    pub deviating: usize,
}

impl Comparison {
    pub fn new() -> Self {
        Comparison {
            deviations: read_deviations(),
            failures: Default::default(),
            checked: 0,
            deviating: 0,
        }
    }

    pub fn fail(&mut self, model: &str, message: String) {
        self.failures
            .entry(model.to_string())
            .or_default()
            .push(message);
    }

    /// Compare bbm's `bsdf` with the row's `expected` values. `label` names the row in
    /// messages; `detail` is appended to them.
    pub fn compare(
        &mut self,
        model: &str,
        row: &RefRow,
        bsdf: &dyn bbm::Bsdf,
        expected: &[Spectrum; 4],
        label: &str,
        detail: &str,
    ) {
        let ours = eval_columns(bsdf, row.wi, row.wo);
        for (k, col) in COLUMNS.iter().enumerate() {
            self.checked += 1;
            if !ours[k].is_finite() {
                self.fail(
                    model,
                    format!("{label}: {col} is not finite: {:?}{detail}", ours[k]),
                );
                continue;
            }
            // A reference NaN (BBM's own, ngan_lafortune) is no reference: only a deviation
            // can cover it.
            if expected[k].is_finite() && close_spectrum(ours[k], expected[k]) {
                continue;
            }
            if self
                .deviations
                .iter()
                .any(|d| d.covers(model, &row.bsdf, col))
            {
                self.deviating += 1;
                continue;
            }
            self.fail(
                model,
                format!(
                    "{label}: {col}: bbm {:?} vs BBM {:?}  wi={:?} wo={:?}{detail}",
                    ours[k].0, expected[k].0, row.wi, row.wo
                ),
            );
        }
    }

    /// Panic with the first mismatches of every model, if any.
    pub fn finish(&self, table: &str) {
        if self.failures.is_empty() {
            return;
        }
        let mut msg = String::new();
        for (m, f) in &self.failures {
            msg += &format!("\n== {m}: {} mismatches\n", f.len());
            for l in f.iter().take(6) {
                msg += &format!("   {l}\n");
            }
        }
        panic!("{table} mismatches:{msg}");
    }
}
