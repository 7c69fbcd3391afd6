//! The `pdf` check: pdf ≥ 0, sample().pdf = pdf() of the sampled direction, and (with
//! `checkBelowHorizon`) no sampled direction below the horizon with non-zero pdf. For out
//! directions uniform on the hemisphere (sphere with `sampleSphere`), one sample each for
//! Radiance and Importance; the run stops after `maxError` failures, as in BBM.

use super::common::{
    ordered, out_direction, over_sphere, pdf_into, sample_into, tag, unit_count, unit_range,
};
use super::{CheckResult, Criterion, PdfOptions};
use crate::bsdf::{to_bsdf_string, Bsdf, BsdfSample, TransportMode};
use crate::format::{fmt_g, fmt_vec3};
use crate::math::DVec3;
use crate::registry::declared_transmission;
use crate::stream::{for_check, uniform_pair, unit_key};
use serde_json::json;

/// Relative difference accepted between `sample().pdf` and `pdf()`.
pub const PDF_TOLERANCE: f64 = 1e-6;

const UNITS: [TransportMode; 2] = [TransportMode::Radiance, TransportMode::Importance];

#[derive(Clone, Debug, Default)]
struct PdfAcc {
    examined: usize,
    none: [usize; 2],
    negative: [usize; 2],
    below: [usize; 2],
    below_with_pdf: [usize; 2],
    mismatch: [usize; 2],
    mismatch_sum: [f64; 2],
    worst_mismatch: f64,
    /// The first failures, in order (message).
    failures: Vec<String>,
    /// Failures counted for maxError.
    failure_count: usize,
}

impl PdfAcc {
    fn merge(&mut self, o: &PdfAcc) {
        self.examined += o.examined;
        for u in 0..2 {
            self.none[u] += o.none[u];
            self.negative[u] += o.negative[u];
            self.below[u] += o.below[u];
            self.below_with_pdf[u] += o.below_with_pdf[u];
            self.mismatch[u] += o.mismatch[u];
            self.mismatch_sum[u] += o.mismatch_sum[u];
        }
        self.worst_mismatch = self.worst_mismatch.max(o.worst_mismatch);
        self.failures.extend(o.failures.iter().cloned());
        self.failure_count += o.failure_count;
    }
    fn fail(&mut self, max_error: usize, msg: impl FnOnce() -> String) {
        self.failure_count += 1;
        if self.failures.len() < max_error {
            self.failures.push(msg());
        }
    }
}

/// One unit's queries: out directions, and per unit (radiance, importance) the samples and
/// pdf() of each sampled direction.
struct Queries {
    out: Vec<DVec3>,
    drawn: [Vec<Option<BsdfSample>>; 2],
    pdf: [Vec<f64>; 2],
}

fn queries(b: &dyn Bsdf, sphere: bool, seed: u64, u: usize, n: usize) -> Queries {
    let mut rng = for_check(seed, tag::PDF, unit_key(0, u));
    let mut out = Vec::with_capacity(n);
    let mut us = [Vec::with_capacity(n), Vec::with_capacity(n)];
    for _ in 0..n {
        out.push(out_direction(sphere, uniform_pair(&mut rng)));
        us[0].push(uniform_pair(&mut rng));
        us[1].push(uniform_pair(&mut rng));
    }
    let drawn = [0, 1].map(|k| {
        let mut d = vec![];
        sample_into(b, &out, &us[k], UNITS[k], &mut d);
        d
    });
    let pdf = [0, 1].map(|k| {
        let wi: Vec<DVec3> = drawn[k]
            .iter()
            .map(|s| s.map_or(DVec3::Z, |s| s.direction))
            .collect();
        let mut p = vec![];
        pdf_into(b, &wi, &out, UNITS[k], &mut p);
        p
    });
    Queries { out, drawn, pdf }
}

/// The rules applied to one unit's queries in order, stopping once `budget` failures are seen.
fn scan(q: &Queries, budget: usize, below_check: bool, max_error: usize) -> PdfAcc {
    let mut acc = PdfAcc::default();
    for j in 0..q.out.len() {
        if acc.failure_count >= budget {
            break;
        }
        acc.examined += 1;
        for k in 0..2 {
            match q.drawn[k][j] {
                Some(s) => judge(
                    &mut acc,
                    s,
                    q.pdf[k][j],
                    q.out[j],
                    k,
                    below_check,
                    max_error,
                ),
                None => acc.none[k] += 1,
            }
        }
    }
    acc
}

fn judge(
    acc: &mut PdfAcc,
    s: BsdfSample,
    p: f64,
    out: DVec3,
    k: usize,
    below_check: bool,
    max_error: usize,
) {
    let unit = UNITS[k].name();
    if s.direction.z < 0.0 {
        acc.below[k] += 1;
        if below_check && (s.pdf > 0.0 || p > 0.0) {
            acc.below_with_pdf[k] += 1;
            acc.fail(max_error, || {
                format!(
                    " Sampled direction {} below horizon for {} with pdf {} ({unit})",
                    fmt_vec3(s.direction),
                    fmt_vec3(out),
                    fmt_g(s.pdf)
                )
            });
        }
    }
    if p < 0.0 || s.pdf < 0.0 {
        acc.negative[k] += 1;
        acc.fail(max_error, || {
            format!(
                " Negative PDF ({}) for ({}, {}) ({unit})",
                fmt_g(p.min(s.pdf)),
                fmt_vec3(s.direction),
                fmt_vec3(out)
            )
        });
    }
    let d = (s.pdf - p).abs();
    acc.mismatch_sum[k] += if d.is_nan() { f64::INFINITY } else { d };
    let rel = if s.pdf == p {
        0.0
    } else if d.is_nan() {
        f64::INFINITY
    } else {
        d / s.pdf.abs().max(p.abs())
    };
    acc.worst_mismatch = acc.worst_mismatch.max(rel);
    if rel > PDF_TOLERANCE {
        acc.mismatch[k] += 1;
        acc.fail(max_error, || {
            format!(
                " PDF mismatch: sample {} vs pdf() {} for ({}, {}) ({unit})",
                fmt_g(s.pdf),
                fmt_g(p),
                fmt_vec3(s.direction),
                fmt_vec3(out)
            )
        });
    }
}

/// Whether directions below the horizon are failures: asked for (`checkBelowHorizon`), and
/// not a model with transmission (which samples there by design).
fn below_checked(b: &dyn Bsdf, o: &PdfOptions) -> bool {
    o.check_below_horizon && !declared_transmission(b)
}

/// Every unit in order, stopping at `max_error` failures exactly as a sequential run would:
/// (the merged figures, whether the run stopped early).
fn run(b: &dyn Bsdf, o: &PdfOptions, samples: usize, max_error: usize) -> (PdfAcc, bool) {
    let (sphere, below) = (over_sphere(b, o.sample_sphere), below_checked(b, o));
    let per_unit = |u: usize, budget: usize| {
        let q = queries(b, sphere, o.seed, u, unit_range(samples, u).len());
        scan(&q, budget, below, max_error)
    };
    let mut acc = PdfAcc::default();
    let mut stopped = false;
    ordered(
        unit_count(samples),
        |u| per_unit(u, usize::MAX),
        |u, part| {
            let remaining = max_error.saturating_sub(acc.failure_count);
            if max_error > 0 && part.failure_count >= remaining {
                // The stop lies in this unit: run it again with the remaining budget.
                acc.merge(&per_unit(u, remaining));
                stopped = acc.examined < samples;
                return false;
            }
            acc.merge(&part);
            true
        },
    );
    (acc, stopped)
}

/// pdf: pdf ≥ 0, sample().pdf = pdf(), and no sampled direction below the horizon with
/// non-zero pdf (with `checkBelowHorizon`).
pub fn pdf(b: &dyn Bsdf, o: &PdfOptions) -> CheckResult {
    let samples = o.samples.unwrap_or(100_000);
    let max_error = o.max_error.unwrap_or(10);
    let below_check = below_checked(b, o);
    let (acc, stopped) = run(b, o, samples, max_error);
    let mut lines = vec![format!("Testing PDF properties with {samples} samples.")];
    lines.extend(acc.failures.iter().cloned());
    if stopped {
        lines.push(format!(
            " Stopped after {} failures ({} of {samples} samples examined).",
            acc.failure_count, acc.examined
        ));
    }
    lines.extend(figure_lines(&acc, samples, below_check));
    let neg = acc.negative[0] + acc.negative[1];
    let mis = acc.mismatch[0] + acc.mismatch[1];
    let bel = acc.below_with_pdf[0] + acc.below_with_pdf[1];
    let n = samples as f64;
    CheckResult {
        check: "pdf",
        bsdf: to_bsdf_string(b),
        lines,
        summary: format!(
            "{neg} neg, {mis} mismatch (worst {}){}",
            fmt_g(acc.worst_mismatch),
            if below_check {
                format!(", {bel} below")
            } else {
                String::new()
            }
        ),
        criteria: criteria(&acc, below_check, declared_transmission(b)),
        figures: json!({
            "samples": samples, "examined": acc.examined,
            "negative": acc.negative, "mismatch": acc.mismatch,
            "average_difference": [acc.mismatch_sum[0] / n, acc.mismatch_sum[1] / n],
            "worst_relative_difference": acc.worst_mismatch,
            "below_horizon": acc.below, "below_horizon_with_pdf": acc.below_with_pdf,
            "no_sample": acc.none,
        }),
    }
}

/// BBM's summary line and bbm's counts.
fn figure_lines(acc: &PdfAcc, samples: usize, below_check: bool) -> Vec<String> {
    let n = samples as f64;
    let mut summary = format!(
        "PDF has {}/{} negative PDF values, ",
        acc.negative[0], acc.negative[1]
    );
    if below_check {
        summary.push_str(&format!(
            "{}/{} sampled directions below the horizon, ",
            acc.below[0], acc.below[1]
        ));
    }
    summary.push_str(&format!(
        "and {}/{} average difference between the PDF from the sample method and the corresponding PDF from the pdf-method (radiance/importance).",
        fmt_g(acc.mismatch_sum[0] / n),
        fmt_g(acc.mismatch_sum[1] / n)
    ));
    vec![
        summary,
        format!(
            "  {}/{} samples returned no direction; {}/{} sampled directions below the horizon with non-zero pdf.",
            acc.none[0], acc.none[1], acc.below_with_pdf[0], acc.below_with_pdf[1]
        ),
    ]
}

fn criteria(acc: &PdfAcc, below_check: bool, transmission: bool) -> Vec<Criterion> {
    let neg = acc.negative[0] + acc.negative[1];
    let mis = acc.mismatch[0] + acc.mismatch[1];
    let bel = acc.below_with_pdf[0] + acc.below_with_pdf[1];
    let mut criteria = vec![
        Criterion::new(
            "non-negative",
            neg == 0,
            "no negative pdf",
            format!("{neg} negative"),
            Some(neg as f64),
        ),
        Criterion::new(
            "sample pdf",
            mis == 0,
            format!("sample().pdf = pdf(sampled direction) within relative {PDF_TOLERANCE:e}"),
            format!(
                "{mis} mismatches, worst relative difference {}",
                fmt_g(acc.worst_mismatch)
            ),
            Some(acc.worst_mismatch),
        ),
    ];
    let below_all = acc.below[0] + acc.below[1];
    criteria.push(if below_check {
        Criterion::new(
            "below horizon",
            bel == 0,
            "no sampled direction below the horizon with non-zero pdf",
            format!("{bel} with non-zero pdf ({below_all} below the horizon in all)"),
            Some(bel as f64),
        )
    } else {
        Criterion::info(
            "below horizon",
            if transmission {
                "not checked (the model transmits: it samples below the horizon by design)"
            } else {
                "not checked (give checkBelowHorizon)"
            },
            format!("{below_all} below the horizon"),
        )
    });
    criteria
}
