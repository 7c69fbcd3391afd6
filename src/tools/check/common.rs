//! What the checks share: work units and their random streams, the parallel loop that merges
//! unit results in a fixed order, out directions, the registry flags the checks read, the
//! two-stage rule for Monte Carlo verdicts, and number formatting.
//!
//! A work unit is [`CHECK_UNIT`] samples. Each has its own xoshiro256++ stream, derived from the run's
//! seed, the stream's purpose (a [`tag`]) and the unit's key (trial or direction, and unit
//! index), and asks the model one batch per kind of query (`sample_batch`, `eval_batch`, ...):
//! a model with a fixed price per call (a Python BSDF) pays it per 16,384 samples. Units run in
//! parallel; their results are merged in unit order, so every figure is bit-identical for any
//! thread count. The streams and the unit's size are src/stream.rs's.

use crate::bsdf::{Bsdf, BsdfSample, Component, TransportMode};
use crate::math::{warp, DVec3};
/// The registry flags the checks read.
use crate::registry::declared_transmission;
use crate::spectrum::Spectrum;
use rayon::prelude::*;
use std::ops::Range;

/// The checks' work unit and streams, under the names the checks use.
use crate::stream::{for_check, uniform_pair, CHECK_UNIT};

/// The number of units of `n` samples.
pub(crate) fn unit_count(n: usize) -> usize {
    n.div_ceil(CHECK_UNIT)
}

/// The samples of unit `k` of `n`.
pub(crate) fn unit_range(n: usize, k: usize) -> Range<usize> {
    k * CHECK_UNIT..((k + 1) * CHECK_UNIT).min(n)
}

/// Stream tags (one per use). A confirmation run of a suspect result uses its tag with
/// [`tag::CONFIRM`] set: fresh samples, independent of the first run's.
pub(crate) mod tag {
    pub const REFLECTANCE_COS: u64 = 0x100;
    pub const REFLECTANCE_IMP: u64 = 0x200;
    pub const RECIPROCITY: u64 = 0x300;
    pub const ADJOINT: u64 = 0x400;
    pub const PDF: u64 = 0x500;
    pub const PDF_INT_DIR: u64 = 0x600;
    pub const PDF_INT: u64 = 0x700;
    pub const PDF_INT_LOSS: u64 = 0x800;
    pub const SAMPLE_DIR: u64 = 0x900;
    pub const SAMPLE: u64 = 0xA00;
    pub const CONFIRM: u64 = 0x1_0000;
}

/// Run `job(k)` for every k in 0..count in parallel and pass the results to `merge` in order
/// of k. Only a few results wait at a time (memory does not grow with `count`). `merge`
/// returns false to stop: later jobs are then not run.
pub(crate) fn ordered<T: Send>(
    count: usize,
    job: impl Fn(usize) -> T + Sync,
    mut merge: impl FnMut(usize, T) -> bool,
) {
    let block = 32 * rayon::current_num_threads().clamp(1, 64);
    let mut start = 0;
    while start < count {
        let end = (start + block).min(count);
        let results: Vec<T> = (start..end).into_par_iter().map(&job).collect();
        for (k, r) in (start..end).zip(results) {
            if !merge(k, r) {
                return;
            }
        }
        start = end;
    }
}

/// `eval_batch` of all components into `out` (resized).
pub(crate) fn eval_into(
    b: &dyn Bsdf,
    wi: &[DVec3],
    wo: &[DVec3],
    unit: TransportMode,
    out: &mut Vec<Spectrum>,
) {
    out.clear();
    out.resize(wi.len(), Spectrum::ZERO);
    b.eval_batch(wi, wo, Component::ALL, unit, out);
}

/// `pdf_batch` of all components into `out` (resized).
pub(crate) fn pdf_into(
    b: &dyn Bsdf,
    wi: &[DVec3],
    wo: &[DVec3],
    unit: TransportMode,
    out: &mut Vec<f64>,
) {
    out.clear();
    out.resize(wi.len(), 0.0);
    b.pdf_batch(wi, wo, Component::ALL, unit, out);
}

/// `sample_batch` of all components into `out` (resized).
pub(crate) fn sample_into(
    b: &dyn Bsdf,
    wo: &[DVec3],
    u: &[[f64; 2]],
    unit: TransportMode,
    out: &mut Vec<Option<BsdfSample>>,
) {
    out.clear();
    out.resize(wo.len(), None);
    b.sample_batch(wo, u, Component::ALL, unit, out);
}

/// `eval_batch` of all components into a new vector.
pub(crate) fn evals(
    b: &dyn Bsdf,
    wi: &[DVec3],
    wo: &[DVec3],
    unit: TransportMode,
) -> Vec<Spectrum> {
    let mut out = vec![];
    eval_into(b, wi, wo, unit, &mut out);
    out
}

pub(crate) use crate::tools::scratch::{with_scratch, Scratch};

/// Out direction from two uniform numbers: the hemisphere, or the sphere with `sphere`.
pub(crate) fn out_direction(sphere: bool, u: [f64; 2]) -> DVec3 {
    if sphere {
        warp::uniform_sphere(u)
    } else {
        warp::uniform_hemisphere(u)
    }
}

pub(crate) fn hemi_name(sphere: bool) -> &'static str {
    if sphere {
        "sphere"
    } else {
        "hemisphere"
    }
}

/// The `count` random out directions of a check's trials (one stream per trial).
pub(crate) fn trial_directions(seed: u64, tag: u64, count: usize, sphere: bool) -> Vec<DVec3> {
    (0..count)
        .map(|t| out_direction(sphere, uniform_pair(&mut for_check(seed, tag, t as u64))))
        .collect()
}

/// Out directions over the sphere: asked for (`sampleSphere`), or a model with transmission.
pub(crate) fn over_sphere(b: &dyn Bsdf, sample_sphere: bool) -> bool {
    sample_sphere || declared_transmission(b)
}

/// The index of refraction on the side of `d`: 1 above the surface, the model's
/// [`Bsdf::interior_ior`] below.
pub(crate) fn side_index(b: &dyn Bsdf, d: DVec3) -> f64 {
    if d.z >= 0.0 {
        1.0
    } else {
        b.interior_ior()
    }
}

/// Samples below which a Monte Carlo estimate is too uncertain to judge (its standard error
/// is itself unreliable): such criteria report INCONCLUSIVE.
pub const MIN_MC_SAMPLES: usize = 1000;

/// The verdict of a statistical comparison under the two-stage rule: a comparison that fails
/// at its level is measured again on fresh samples, and only a confirmed failure fails.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stage {
    /// Passed the first run.
    Pass,
    /// Failed the first run, passed on fresh samples.
    NotConfirmed,
    /// Failed both runs.
    Confirmed,
}

impl Stage {
    pub fn of(first_fails: bool, second_fails: impl FnOnce() -> bool) -> Stage {
        match (first_fails, first_fails && second_fails()) {
            (false, _) => Stage::Pass,
            (true, false) => Stage::NotConfirmed,
            (true, true) => Stage::Confirmed,
        }
    }
    pub fn fails(self) -> bool {
        self == Stage::Confirmed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_per_unit_and_repeat() {
        let a: [f64; 2] = uniform_pair(&mut for_check(1, 2, 3));
        let b: [f64; 2] = uniform_pair(&mut for_check(1, 2, 3));
        let c: [f64; 2] = uniform_pair(&mut for_check(1, 2, 4));
        let d: [f64; 2] = uniform_pair(&mut for_check(1, 2 | tag::CONFIRM, 3));
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }

    #[test]
    fn ordered_merges_in_order_and_stops() {
        let mut seen = vec![];
        ordered(
            1000,
            |k| k * 2,
            |k, v| {
                seen.push((k, v));
                k < 700
            },
        );
        assert_eq!(seen.len(), 701);
        assert!(seen
            .iter()
            .enumerate()
            .all(|(i, &(k, v))| i == k && v == 2 * k));
    }

    #[test]
    fn units_cover_the_samples() {
        assert_eq!(unit_count(0), 0);
        assert_eq!(unit_count(CHECK_UNIT + 1), 2);
        assert_eq!(unit_range(CHECK_UNIT + 1, 1), CHECK_UNIT..CHECK_UNIT + 1);
    }
}
