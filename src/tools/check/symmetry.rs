//! What the reciprocity and adjoint checks share: pairs of directions uniform on the sphere,
//! two values per pair that must be equal, and the accumulator of their differences.

use super::common::{ordered, unit_count, unit_range};
use super::{Criterion, Status};
use crate::format::{fmt_g, fmt_list, fmt_pair};
use crate::math::{warp, DVec3};
use crate::spectrum::Spectrum;
use crate::stream::{for_check, uniform_pair, unit_key};

/// Relative difference accepted as f64 round-off by the reciprocity and adjoint checks.
pub const RECIPROCITY_TOLERANCE: f64 = 1e-10;

/// Differences |a − b| of value pairs: sums, the largest (by channel sum) and the largest
/// relative difference, with the direction pairs where they occur.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct DiffAcc {
    pub sum: [f64; 3],
    pub max: [f64; 3],
    pub max_pair: (DVec3, DVec3),
    pub max_rel: f64,
    pub rel_pair: (DVec3, DVec3),
    pub rel_values: ([f64; 3], [f64; 3]),
}

impl DiffAcc {
    #[inline]
    fn push(&mut self, a: [f64; 3], b: [f64; 3], i: DVec3, o: DVec3) {
        let mut d = [0.0; 3];
        let mut rel: f64 = 0.0;
        for c in 0..3 {
            d[c] = (a[c] - b[c]).abs();
            let r = if a[c] == b[c] {
                0.0
            } else if d[c].is_nan() {
                f64::INFINITY
            } else {
                d[c] / a[c].abs().max(b[c].abs())
            };
            rel = rel.max(r);
            self.sum[c] += if d[c].is_nan() { f64::INFINITY } else { d[c] };
        }
        if d.iter().sum::<f64>() > self.max.iter().sum::<f64>() {
            self.max = d;
            self.max_pair = (i, o);
        }
        if rel > self.max_rel {
            self.max_rel = rel;
            self.rel_pair = (i, o);
            self.rel_values = (a, b);
        }
    }
    fn merge(&mut self, o: &DiffAcc) {
        for c in 0..3 {
            self.sum[c] += o.sum[c];
        }
        if o.max.iter().sum::<f64>() > self.max.iter().sum::<f64>() {
            self.max = o.max;
            self.max_pair = o.max_pair;
        }
        if o.max_rel > self.max_rel {
            self.max_rel = o.max_rel;
            self.rel_pair = o.rel_pair;
            self.rel_values = o.rel_values;
        }
    }
    /// The average difference per channel over `n` pairs.
    pub fn average(&self, n: usize) -> [f64; 3] {
        self.sum.map(|s| s / n as f64)
    }
}

/// Values for a batch of pairs: `(wi, wo) -> [(a, b)]` as one array per comparison.
pub(crate) type Compare<'a> =
    dyn Fn(&[DVec3], &[DVec3]) -> Vec<(Vec<Spectrum>, Vec<Spectrum>)> + Sync + 'a;

/// Over `samples` pairs (i, o) uniform on the sphere, one unit of pairs at a time: the
/// differences of every comparison `compare` returns for the unit's pairs.
pub(crate) fn diff_run(samples: usize, seed: u64, tag: u64, compare: &Compare) -> Vec<DiffAcc> {
    let mut total: Vec<DiffAcc> = vec![];
    let job = |u: usize| {
        let mut rng = for_check(seed, tag, unit_key(0, u));
        let n = unit_range(samples, u).len();
        let (mut wi, mut wo) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for _ in 0..n {
            wi.push(warp::uniform_sphere(uniform_pair(&mut rng)));
            wo.push(warp::uniform_sphere(uniform_pair(&mut rng)));
        }
        compare(&wi, &wo)
            .into_iter()
            .map(|(a, b)| {
                let mut acc = DiffAcc::default();
                for k in 0..n {
                    acc.push(a[k].0, b[k].0, wi[k], wo[k]);
                }
                acc
            })
            .collect::<Vec<_>>()
    };
    ordered(unit_count(samples), job, |_, accs| {
        total.resize(accs.len(), DiffAcc::default());
        for (t, a) in total.iter_mut().zip(&accs) {
            t.merge(a);
        }
        true
    });
    total
}

/// The criterion: the worst relative difference within round-off, not judged for a model
/// that is non-reciprocal by design.
pub(crate) fn symmetry_criterion(
    name: &str,
    what: &str,
    reciprocal: bool,
    accs: &[(&str, &DiffAcc)],
) -> Criterion {
    let (worst_name, worst) = accs
        .iter()
        .max_by(|a, b| a.1.max_rel.total_cmp(&b.1.max_rel))
        .expect("non-empty");
    let measured = format!(
        "worst relative difference {} ({}) at {}: {} vs {}",
        fmt_g(worst.max_rel),
        worst_name,
        fmt_pair(worst.rel_pair),
        fmt_list(&worst.rel_values.0),
        fmt_list(&worst.rel_values.1)
    );
    let rule = format!("{what}: relative difference <= {RECIPROCITY_TOLERANCE:e} (f64 round-off)");
    if !reciprocal {
        return Criterion::with_status(
            name,
            Status::Info,
            format!("{rule}; not judged: non-reciprocal by design"),
            format!("non-reciprocal by design, {measured}"),
            Some(worst.max_rel),
        );
    }
    Criterion::new(
        name,
        worst.max_rel <= RECIPROCITY_TOLERANCE,
        rule,
        measured,
        Some(worst.max_rel),
    )
}
