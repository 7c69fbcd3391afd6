//! The `reciprocity` check: f(i, o) = f(o, i) for Radiance and for Importance, over pairs
//! uniform on the sphere (both units on the same pairs, as BBM does).
//!
//! For a model with transmission (registry flag `transmission`), Veach's generalised
//! reciprocity (1997, eq. 5.14): f(i, o)/η(o)² = f(o, i)/η(i)² for radiance, η(d) the index on
//! the side of d (1 above, [`Bsdf::interior_ior`] below); the importance BSDF is the adjoint
//! f*(i, o) = f(o, i), so there f(i, o)/η(i)² = f(o, i)/η(o)².

use super::common::{evals, side_index, tag};
use super::symmetry::{diff_run, symmetry_criterion};
use super::{CheckResult, ReciprocityOptions};
use crate::bsdf::{to_bsdf_string, Bsdf, TransportMode};
use crate::format::{fmt_g, fmt_list, fmt_pair};
use crate::math::DVec3;
use crate::registry::{declared_reciprocal, declared_transmission};
use crate::spectrum::Spectrum;
use serde_json::json;

/// reciprocity: f(i, o) = f(o, i).
pub fn reciprocity(b: &dyn Bsdf, o: &ReciprocityOptions) -> CheckResult {
    let samples = o.samples.unwrap_or(100_000);
    let reciprocal = o.reciprocal.unwrap_or_else(|| declared_reciprocal(b));
    let transmission = declared_transmission(b);
    let accs = diff_run(samples, o.seed, tag::RECIPROCITY, &|wi, wo| {
        [TransportMode::Radiance, TransportMode::Importance]
            .map(|u| {
                let (mut a, mut c) = (evals(b, wi, wo, u), evals(b, wo, wi, u));
                if transmission {
                    generalise(b, wi, wo, u, &mut a, &mut c);
                }
                (a, c)
            })
            .into()
    });
    let (r, i) = (&accs[0], &accs[1]);
    let line = |label: &str, a: &super::symmetry::DiffAcc| {
        format!(
            "{label} average = {}, max = {} at {}",
            fmt_list(&a.average(samples)),
            fmt_list(&a.max),
            fmt_pair(a.max_pair)
        )
    };
    let lines = vec![
        format!("Reciprocity test with {samples} samples."),
        line("Radiance  ", r),
        line("Importance", i),
    ];
    let c = symmetry_criterion(
        "reciprocity",
        if transmission {
            "f(i, o)/η(o)² = f(o, i)/η(i)² (radiance), f(i, o)/η(i)² = f(o, i)/η(o)² (importance): generalised reciprocity"
        } else {
            "f(i, o) = f(o, i)"
        },
        reciprocal,
        &[("radiance", r), ("importance", i)],
    );
    CheckResult {
        check: "reciprocity",
        bsdf: to_bsdf_string(b),
        lines,
        summary: format!(
            "max rel. diff. {}{}",
            fmt_g(r.max_rel.max(i.max_rel)),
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

/// Divide f(i, o) and f(o, i) by the squared indices of generalised reciprocity (see the module
/// documentation): η(o)² and η(i)² for radiance, the other way round for importance.
fn generalise(
    b: &dyn Bsdf,
    wi: &[DVec3],
    wo: &[DVec3],
    unit: TransportMode,
    forward: &mut [Spectrum],
    backward: &mut [Spectrum],
) {
    for ((&i, &o), (f, g)) in wi
        .iter()
        .zip(wo)
        .zip(forward.iter_mut().zip(backward.iter_mut()))
    {
        let (ni, no) = (side_index(b, i), side_index(b, o));
        let (nf, nb) = match unit {
            TransportMode::Radiance => (no, ni),
            TransportMode::Importance => (ni, no),
        };
        *f /= nf * nf;
        *g /= nb * nb;
    }
}
