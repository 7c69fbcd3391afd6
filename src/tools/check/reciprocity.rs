//! The `reciprocity` check: f(i, o) = f(o, i) for Radiance and for Importance, over pairs
//! uniform on the sphere (both units on the same pairs, as BBM does).

use super::common::{declared_reciprocal, evals, gv, pair, tag};
use super::symmetry::{diff_run, symmetry_criterion};
use super::{g6, CheckReport, Options};
use crate::bsdf::{to_bsdf_string, Bsdf, Unit};
use serde_json::json;

/// reciprocity: f(i, o) = f(o, i).
pub fn reciprocity(b: &dyn Bsdf, o: &Options) -> CheckReport {
    let samples = o.samples.unwrap_or(100_000);
    let reciprocal = o.reciprocal.unwrap_or_else(|| declared_reciprocal(b));
    let accs = diff_run(samples, o.seed, tag::RECIPROCITY, &|wi, wo| {
        [Unit::Radiance, Unit::Importance]
            .map(|u| (evals(b, wi, wo, u), evals(b, wo, wi, u)))
            .into()
    });
    let (r, i) = (&accs[0], &accs[1]);
    let line = |label: &str, a: &super::symmetry::DiffAcc| {
        format!(
            "{label} average = {}, max = {} at {}",
            gv(&a.average(samples)),
            gv(&a.max),
            pair(a.max_pair)
        )
    };
    let lines = vec![
        format!("Reciprocity test with {samples} samples."),
        line("Radiance  ", r),
        line("Importance", i),
    ];
    let c = symmetry_criterion(
        "reciprocity",
        "f(i, o) = f(o, i)",
        reciprocal,
        &[("radiance", r), ("importance", i)],
    );
    CheckReport {
        check: "reciprocity",
        bsdf: to_bsdf_string(b),
        lines,
        summary: format!(
            "max rel. diff. {}{}",
            g6(r.max_rel.max(i.max_rel)),
            if reciprocal { "" } else { " (by design)" }
        ),
        criteria: vec![c],
        figures: json!({
            "samples": samples,
            "reciprocal_by_design": reciprocal,
            "radiance": {"average": r.average(samples), "max": r.max, "max_relative": r.max_rel},
            "importance": {"average": i.average(samples), "max": i.max, "max_relative": i.max_rel},
        }),
    }
}
