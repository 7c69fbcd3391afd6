//! The `adjoint` check: f(i, o, Radiance) = f(o, i, Importance), over pairs uniform on the
//! sphere.

use super::common::{evals, tag};
use super::symmetry::{diff_run, symmetry_criterion};
use super::{AdjointOptions, CheckResult};
use crate::bsdf::{to_bsdf_string, Bsdf, TransportMode};
use crate::format::{fmt_g, fmt_list, fmt_pair};
use crate::registry::declared_reciprocal;
use serde_json::json;

/// adjoint: f(i, o, Radiance) = f(o, i, Importance).
pub fn adjoint(b: &dyn Bsdf, o: &AdjointOptions) -> CheckResult {
    let samples = o.samples.unwrap_or(100_000);
    let reciprocal = o.reciprocal.unwrap_or_else(|| declared_reciprocal(b));
    let accs = diff_run(samples, o.seed, tag::ADJOINT, &|wi, wo| {
        vec![(
            evals(b, wi, wo, TransportMode::Radiance),
            evals(b, wo, wi, TransportMode::Importance),
        )]
    });
    let a = &accs[0];
    let avg = a.average(samples);
    let lines = vec![
        format!("Adjoint test with {samples} samples."),
        format!(
            "Adjoint difference average = {}, max = {} at {}",
            fmt_list(&avg),
            fmt_list(&a.max),
            fmt_pair(a.max_pair)
        ),
    ];
    let c = symmetry_criterion(
        "adjoint",
        "f(i, o, radiance) = f(o, i, importance)",
        reciprocal,
        &[("adjoint", a)],
    );
    CheckResult {
        check: "adjoint",
        bsdf: to_bsdf_string(b),
        lines,
        summary: format!(
            "max rel. diff. {}{}",
            fmt_g(a.max_rel),
            if reciprocal { "" } else { " (by design)" }
        ),
        criteria: vec![c],
        figures: json!({
            "samples": samples,
            "average": avg, "max": a.max, "max_relative": a.max_rel,
        }),
    }
}
