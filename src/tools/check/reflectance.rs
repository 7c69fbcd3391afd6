//! The `reflectance` check: the directional albedo a(o) = ∫ f(i, o) i.z di for out directions
//! at θ = k·(π/2)/theta, φ = 0, estimated three ways: cosine-weighted hemisphere sampling
//! (BBM's estimate), BSDF sampling, and a deterministic adaptive cubature over 8 x 16 bins of
//! the hemisphere that BSDF samples guide to narrow peaks. What it judges: `docs/checks.md`.
//!
//! A model with transmission (registry flag `transmission`) is measured as the energy it
//! scatters, ∫ f*(i, o) |i.z| di over the whole sphere with the importance BSDF f* (Veach's
//! adjoint; for radiance a refracted ray's value carries (ηo/ηi)² and its albedo may exceed 1),
//! at the out directions above and their mirror images below (light from inside), and the
//! reflected (i on o's side) and transmitted parts are reported apart: their sum is at most 1.

use super::common::{
    eval_into, ordered, sample_into, tag, unit_count, unit_range, with_scratch, Scratch, Stage,
    MIN_MC_SAMPLES,
};
use super::sample::cubature_queries;
use super::{CheckResult, Criterion, ReflectanceOptions};
use crate::bsdf::{to_bsdf_string, Bsdf, Component, TransportMode};
use crate::format::{fmt_g, fmt_list, fmt_vec3};
use crate::math::cubature::{integrate, Integral, Point, Tolerance};
use crate::math::stats::{normal_quantile, sidak, MeanVar3, ShiftedSums3};
use crate::math::{spherical, DVec3};
use crate::registry::{declared_samples_eval, declared_transmission};
use crate::spectrum::Spectrum;
use crate::stream::{for_check, uniform_pair, unit_key};
use serde_json::json;
use std::f64::consts::PI;

const Q_THETA: usize = 8;
const Q_PHI: usize = 16;
const Q_BINS: usize = Q_THETA * Q_PHI;

/// The mirror image of `d` below (or above) the surface.
fn mirror(d: DVec3) -> DVec3 {
    DVec3::new(d.x, d.y, -d.z)
}

/// Bin of the albedo cubature: the upper hemisphere's, then (`sphere`) the mirror images of
/// those below (θ by comparing z with the bins' cosines, φ by the sector of (x, y): no
/// inverse trigonometry per sample).
fn q_bin(d: DVec3, sphere: bool) -> Option<usize> {
    if sphere && d.z < 0.0 {
        return q_bin(mirror(d), false).map(|k| k + Q_BINS);
    }
    if !(d.z >= 0.0 && d.is_finite()) {
        return None;
    }
    // cos(t·π/16) for t = 1..8: z above the t-th is in a bin below t.
    const COS: [f64; Q_THETA] = [
        0.980_785_280_403_230_4,
        0.923_879_532_511_286_7,
        0.831_469_612_302_545_2,
        std::f64::consts::FRAC_1_SQRT_2,
        0.555_570_233_019_602_2,
        0.382_683_432_365_089_8,
        0.195_090_322_016_128_3,
        0.0,
    ];
    let z = d.z / d.length();
    let t = COS.iter().position(|&c| z > c).unwrap_or(Q_THETA - 1);
    Some(t * Q_PHI + phi_sector(d.x, d.y))
}

/// The 22.5° sector of the azimuth of (x, y), 0..16 counter-clockwise from +x (0 at the pole).
fn phi_sector(x: f64, y: f64) -> usize {
    const TAN_22_5: f64 = 0.414_213_562_373_095_03;
    // Rotate the quadrant [q·90°, (q + 1)·90°) onto [0°, 90°), then split it in four.
    let (q, a, b) = if x > 0.0 && y >= 0.0 {
        (0, x, y)
    } else if x <= 0.0 && y > 0.0 {
        (1, y, -x)
    } else if x < 0.0 && y <= 0.0 {
        (2, -x, -y)
    } else if y < 0.0 {
        (3, -y, x)
    } else {
        return 0;
    };
    let s = if b < a * TAN_22_5 {
        0
    } else if b < a {
        1
    } else if a > b * TAN_22_5 {
        2
    } else {
        3
    };
    q * 4 + s
}

/// The Monte Carlo estimates of one out direction.
#[derive(Clone, Debug, Default)]
struct Estimates {
    cos: MeanVar3,
    imp: MeanVar3,
    /// The transmitted parts (directions on the other side of the surface from the out
    /// direction) of `cos` and `imp`; zero without transmission.
    cos_t: MeanVar3,
    imp_t: MeanVar3,
    /// Per cubature bin: the BSDF-sampled contribution (summed over RGB) and the sample count.
    bins: Vec<(f64, u32)>,
}

/// How a model is measured: over the hemisphere in radiance, or (with transmission) over the
/// sphere in importance.
#[derive(Clone, Copy, Debug)]
struct Domain {
    sphere: bool,
    unit: TransportMode,
}

impl Domain {
    fn of(b: &dyn Bsdf) -> Domain {
        let sphere = declared_transmission(b);
        Domain {
            sphere,
            unit: if sphere {
                TransportMode::Importance
            } else {
                TransportMode::Radiance
            },
        }
    }
    /// Cubature bins.
    fn bins(self) -> usize {
        if self.sphere {
            2 * Q_BINS
        } else {
            Q_BINS
        }
    }
    fn estimates(self) -> Estimates {
        Estimates {
            bins: vec![(0.0, 0); self.bins()],
            ..Estimates::default()
        }
    }
}

/// A cosine-weighted direction by Malley's method: a point uniform in the unit disk (by
/// rejection from the square, no trigonometry) lifted to the hemisphere. The reference of
/// [`cosine_directions`], which the check uses.
#[cfg(test)]
fn cosine_direction(rng: &mut rand_xoshiro::Xoshiro256PlusPlus) -> DVec3 {
    loop {
        let [a, b] = uniform_pair(rng);
        let (x, y) = (2.0 * a - 1.0, 2.0 * b - 1.0);
        let r2 = x * x + y * y;
        if r2 < 1.0 {
            return DVec3::new(x, y, (1.0 - r2).sqrt());
        }
    }
}

/// `n` directions of [`cosine_direction`] from `rng` into `out`, the same ones: every
/// candidate of the rejection is written and the index advances past the accepted ones (no
/// branch to mispredict on a 79% acceptance), then a second pass lifts them to the
/// hemisphere (one the compiler vectorises).
fn cosine_directions(rng: &mut rand_xoshiro::Xoshiro256PlusPlus, n: usize, out: &mut Vec<DVec3>) {
    out.clear();
    out.resize(n, DVec3::ZERO);
    let mut k = 0;
    while k < n {
        let [a, b] = uniform_pair(rng);
        let (x, y) = (2.0 * a - 1.0, 2.0 * b - 1.0);
        let r2 = x * x + y * y;
        out[k] = DVec3::new(x, y, r2);
        k += usize::from(r2 < 1.0);
    }
    for d in out.iter_mut() {
        d.z = (1.0 - d.z).sqrt();
    }
}

/// The cosine-weighted estimate of one unit: the mean of π·f(i, o) for cosine-distributed i
/// (over the sphere: π·(f(i, o) + f(i', o)) with i' the mirror image of i), and its
/// transmitted part.
fn cosine_unit(
    b: &dyn Bsdf,
    out: DVec3,
    rng: &mut rand_xoshiro::Xoshiro256PlusPlus,
    n: usize,
    s: &mut Scratch,
    dom: Domain,
) -> (MeanVar3, MeanVar3) {
    cosine_directions(rng, n, &mut s.wi);
    if !dom.sphere {
        s.same_wo(out, n);
        eval_into(b, &s.wi, &s.wo, dom.unit, &mut s.f);
        let all = ShiftedSums3::of(s.f.iter().map(|v| v.0)).scaled(PI);
        return (all.mean_var(), MeanVar3::default());
    }
    for k in 0..n {
        let d = mirror(s.wi[k]);
        s.wi.push(d);
    }
    s.same_wo(out, 2 * n);
    eval_into(b, &s.wi, &s.wo, dom.unit, &mut s.f);
    let (up, down) = s.f.split_at(n);
    let transmitted = if out.z >= 0.0 { down } else { up };
    let all = ShiftedSums3::of(up.iter().zip(down).map(|(a, c)| (*a + *c).0)).scaled(PI);
    let t = ShiftedSums3::of(transmitted.iter().map(|v| v.0)).scaled(PI);
    (all.mean_var(), t.mean_var())
}

/// The BSDF-sampled estimate of one unit (from the uniform numbers in `s.u`): the mean of
/// f(i, o)·i.z/pdf for i from sample(o) (no sample or pdf 0 adds 0; over the sphere |i.z|),
/// its transmitted part, and each sample's contribution per cubature bin.
fn bsdf_unit(b: &dyn Bsdf, out: DVec3, s: &mut Scratch, dom: Domain) -> BsdfUnit {
    s.same_wo(out, s.u.len());
    sample_into(b, &s.wo, &s.u, dom.unit, &mut s.s);
    s.wi.clear();
    s.wi.extend(s.s.iter().map(|d| d.map_or(DVec3::Z, |d| d.direction)));
    eval_into(b, &s.wi, &s.wo, dom.unit, &mut s.f);
    let mut acc = ShiftedSums3::default();
    let mut acc_t = ShiftedSums3::default();
    let mut bins = vec![(0.0, 0u32); dom.bins()];
    for (d, v) in s.s.iter().zip(&s.f) {
        let (x, across) = match d {
            Some(d) if d.pdf > 0.0 => {
                let z = if dom.sphere {
                    d.direction.z.abs()
                } else {
                    d.direction.z
                };
                let x = *v * (z / d.pdf);
                if let Some(k) = q_bin(d.direction, dom.sphere) {
                    bins[k].0 += x.sum();
                    bins[k].1 += 1;
                }
                (x, dom.sphere && d.direction.z * out.z < 0.0)
            }
            _ => (Spectrum::ZERO, false),
        };
        acc.push(x.0);
        if dom.sphere {
            acc_t.push(if across { x.0 } else { [0.0; 3] });
        }
    }
    (acc.mean_var(), acc_t.mean_var(), bins)
}

/// A BSDF-sampled unit: the estimate, its transmitted part, the per-bin contributions.
type BsdfUnit = (MeanVar3, MeanVar3, Vec<(f64, u32)>);

/// Samples of the BSDF-sampled estimate when BBM's printed estimate is the cosine-weighted
/// one: all up to 100,000, then one in 32. Its standard error is usually far below the
/// cosine-weighted one (it samples the lobe), so the agreement test loses little, and a
/// sample of a costly sampler (four times an eval here) is not paid `samples` times.
pub fn bsdf_samples(samples: usize, importance_sampling: bool) -> usize {
    if importance_sampling {
        samples
    } else {
        samples.min((samples / 32).max(100_000))
    }
}

/// Both estimates for every (index, out direction), from `counts` samples (cosine, BSDF)
/// with the streams of `tags`: the units of every direction and estimator in parallel.
fn estimates(
    b: &dyn Bsdf,
    dirs: &[(usize, DVec3)],
    counts: [usize; 2],
    seed: u64,
    tags: [u64; 2],
    dom: Domain,
) -> Vec<Estimates> {
    // Jobs: (direction, estimator, unit).
    let jobs: Vec<(usize, usize, usize)> = (0..dirs.len())
        .flat_map(|d| {
            (0..2).flat_map(move |kind| (0..unit_count(counts[kind])).map(move |u| (d, kind, u)))
        })
        .collect();
    let mut out = vec![dom.estimates(); dirs.len()];
    let job = |k: usize| {
        let (d, kind, u) = jobs[k];
        let (index, wo) = dirs[d];
        let mut rng = for_check(seed, tags[kind], unit_key(index, u));
        let n = unit_range(counts[kind], u).len();
        with_scratch(|s| {
            if kind == 0 {
                let (all, t) = cosine_unit(b, wo, &mut rng, n, s, dom);
                (all, t, vec![])
            } else {
                s.uniforms(&mut rng, n);
                bsdf_unit(b, wo, s, dom)
            }
        })
    };
    ordered(jobs.len(), job, |k, (acc, acc_t, bins)| {
        let (d, kind, _) = jobs[k];
        let e = &mut out[d];
        if kind == 0 {
            e.cos.merge(&acc);
            e.cos_t.merge(&acc_t);
        } else {
            e.imp.merge(&acc);
            e.imp_t.merge(&acc_t);
            for (x, y) in e.bins.iter_mut().zip(&bins) {
                x.0 += y.0;
                x.1 += y.1;
            }
        }
        true
    });
    out
}

/// The θ and φ range of cubature bin `k` (bins from [`Q_BINS`] on: the mirror images below).
fn q_bounds(k: usize) -> ([f64; 2], [f64; 2]) {
    if k >= Q_BINS {
        let ([t0, t1], p) = q_bounds(k - Q_BINS);
        return ([PI - t1, PI - t0], p);
    }
    let (t, p) = ((k / Q_PHI) as f64, (k % Q_PHI) as f64);
    let (dt, dp) = (0.5 * PI / Q_THETA as f64, 2.0 * PI / Q_PHI as f64);
    ([t * dt, (t + 1.0) * dt], [p * dp, (p + 1.0) * dp])
}

/// ∫ f(i, out) i.z di per channel over the listed (direction, bin) pairs, from a
/// `grid` x `grid` start: one `eval_batch` per batch of points.
fn bin_albedos(
    b: &dyn Bsdf,
    dirs: &[DVec3],
    list: &[(usize, usize)],
    grid: usize,
    unit: TransportMode,
) -> Vec<crate::math::cubature::Estimate<3>> {
    let tol = Tolerance {
        grid,
        abs: 1e-8,
        rel: 1e-7,
        max_evals: 60_000,
    };
    let integrals: Vec<Integral> = list
        .iter()
        .map(|&(_, k)| {
            let (x, y) = q_bounds(k);
            Integral { x, y, tol }
        })
        .collect();
    let f = |pts: &[Point], out: &mut [[f64; 3]]| {
        with_scratch(|s| {
            cubature_queries(pts, &|k| dirs[list[k].0], s);
            eval_into(b, &s.wi, &s.wo, unit, &mut s.f);
            for (((o, v), w), sin) in out.iter_mut().zip(&s.f).zip(&s.wi).zip(&s.p2) {
                *o = (*v * (w.z.abs() * sin)).0;
            }
        })
    };
    integrate(&integrals, &f)
}

/// A cubature albedo: value and error estimate per channel.
type Albedo = ([f64; 3], [f64; 3]);

/// Deterministic directional albedos for every direction: value and error estimate per
/// channel, and the transmitted part of the value. Adaptive cubature over 8 x 16 bins of the
/// hemisphere (and of its mirror image, with transmission); a bin where the BSDF-sampled
/// estimate is far above the cubature is integrated again on finer grids (a peak narrower
/// than the first grid).
fn albedo_cubature(
    b: &dyn Bsdf,
    dirs: &[DVec3],
    est: &[Estimates],
    dom: Domain,
) -> (Vec<Albedo>, Vec<[f64; 3]>) {
    let nb = dom.bins();
    let all: Vec<(usize, usize)> = (0..dirs.len() * nb).map(|k| (k / nb, k % nb)).collect();
    let mut q = bin_albedos(b, dirs, &all, 3, dom.unit);
    let mut grid = 3;
    for _ in 0..2 {
        grid *= 4;
        let redo: Vec<(usize, usize)> = all
            .iter()
            .copied()
            .filter(|&(d, k)| {
                let v: f64 = q[d * nb + k].value.iter().sum();
                let (is, count) = est[d].bins[k];
                let n = est[d].imp.0[0].n.max(1.0);
                count >= 5 && (is / n > 2.0 * v + 1e-12 || v.is_nan())
            })
            .collect();
        if redo.is_empty() {
            break;
        }
        for (&(d, k), e) in redo.iter().zip(bin_albedos(b, dirs, &redo, grid, dom.unit)) {
            q[d * nb + k] = e;
        }
    }
    let mut transmitted = vec![[0.0; 3]; dirs.len()];
    let totals = q
        .chunks(nb)
        .zip(dirs)
        .zip(&mut transmitted)
        .map(|((bins, out), t)| {
            let mut v = [0.0; 3];
            let mut e = [0.0; 3];
            for (k, x) in bins.iter().enumerate() {
                let across = (k >= Q_BINS) == (out.z >= 0.0);
                for ch in 0..3 {
                    v[ch] += x.value[ch];
                    e[ch] += x.error[ch];
                    if dom.sphere && across {
                        t[ch] += x.value[ch];
                    }
                }
            }
            (v, e)
        })
        .collect();
    (totals, transmitted)
}

/// The first-stage tests of one direction's estimates (energy by cosine sampling, agreement
/// of the estimators), per channel.
struct Tests {
    z_one: f64,
    z_two: f64,
}

impl Tests {
    fn energy_mc(&self, e: &Estimates, ch: usize) -> bool {
        let (cm, cs) = (e.cos.mean()[ch], e.cos.std_error()[ch]);
        cm - 1.0 > self.z_one * cs + 1e-12
    }
    fn disagree(&self, e: &Estimates, q: &([f64; 3], [f64; 3]), ch: usize) -> bool {
        let (cm, cs) = (e.cos.mean()[ch], e.cos.std_error()[ch]);
        let (im, is) = (e.imp.mean()[ch], e.imp.std_error()[ch]);
        let (qm, qe) = (q.0[ch], q.1[ch]);
        let se = (cs * cs + is * is).sqrt();
        let slack = 1e-9 * cm.abs().max(im.abs());
        // The BSDF-sampled estimate must agree with the cosine-sampled one, or (where cosine
        // sampling misses a narrow peak) with the deterministic cubature.
        let slack_q = 3.0 * qe + 1e-9 * qm.abs().max(im.abs());
        (cm - im).abs() > self.z_two * se + slack && (qm - im).abs() > self.z_two * is + slack_q
    }
    /// (energy suspect, agreement suspect) of a direction.
    fn suspect(&self, e: &Estimates, q: &([f64; 3], [f64; 3])) -> (bool, bool) {
        let finite = |ch: usize| e.cos.mean()[ch].is_finite() && e.imp.mean()[ch].is_finite();
        let chans = (0..3).filter(|&c| finite(c));
        let (mut energy, mut agree) = (false, false);
        for ch in chans {
            energy |= self.energy_mc(e, ch);
            agree |= self.disagree(e, q, ch);
        }
        (energy, agree)
    }
}

/// reflectance: albedo ≤ 1 and agreement of the estimators, with the two-stage rule for the
/// Monte Carlo comparisons.
pub fn reflectance(b: &dyn Bsdf, o: &ReflectanceOptions) -> CheckResult {
    let samples = o.samples.unwrap_or(100_000);
    let ntheta = o.directions.unwrap_or(1);
    let dom = Domain::of(b);
    let ndirs = if dom.sphere { 2 * ntheta } else { ntheta };
    let m = 3 * ndirs;
    let tests = Tests {
        z_one: normal_quantile(1.0 - sidak(o.significance, m)),
        z_two: normal_quantile(1.0 - 0.5 * sidak(o.significance, m)),
    };
    // With transmission, the mirror images below follow (light from inside).
    let dirs: Vec<(usize, DVec3)> = (0..ndirs)
        .map(|t| {
            let d = spherical::from_angles(0.0, (t % ntheta) as f64 * 0.5 * PI / ntheta as f64);
            (t, if t < ntheta { d } else { mirror(d) })
        })
        .collect();
    let wo: Vec<DVec3> = dirs.iter().map(|d| d.1).collect();
    let tags = [tag::REFLECTANCE_COS, tag::REFLECTANCE_IMP];
    let counts = [samples, bsdf_samples(samples, o.importance_sampling)];
    let est = estimates(b, &dirs, counts, o.seed, tags, dom);
    let mut refl = vec![Spectrum::ZERO; ndirs];
    b.reflectance_batch(&wo, Component::ALL, dom.unit, &mut refl);
    let (cub, cub_t) = albedo_cubature(b, &wo, &est, dom);
    // Suspect directions are measured again on fresh samples.
    let flags: Vec<(bool, bool)> = est
        .iter()
        .zip(&cub)
        .map(|(e, q)| tests.suspect(e, q))
        .collect();
    let suspect: Vec<(usize, DVec3)> = dirs
        .iter()
        .copied()
        .filter(|&(t, _)| flags[t].0 || flags[t].1)
        .collect();
    let again = estimates(
        b,
        &suspect,
        counts,
        o.seed,
        tags.map(|t| t | tag::CONFIRM),
        dom,
    );
    let mut tally = Tally::new(o.importance_sampling, samples, dom.sphere);
    for (t, &(_, out)) in dirs.iter().enumerate() {
        let confirm = suspect.iter().position(|s| s.0 == t).map(|i| &again[i]);
        let redo = confirm.map(|c| tests.suspect(c, &cub[t]));
        let stages = (
            Stage::of(flags[t].0, || redo.is_some_and(|r| r.0)),
            Stage::of(flags[t].1, || redo.is_some_and(|r| r.1)),
        );
        tally.add(out, &est[t], confirm, (&cub[t], cub_t[t]), refl[t], stages);
    }
    let samples_eval = declared_samples_eval(b);
    CheckResult {
        check: "reflectance",
        bsdf: to_bsdf_string(b),
        summary: format!(
            "albedo {:.4}, estimators {:.1}σ apart",
            tally.max_q, tally.worst_agree.0
        ),
        criteria: tally.criteria(&tests, m, samples_eval),
        lines: std::iter::once(format!(
            "Reflectance test with {ndirs} directions and {samples} samples ({} for the BSDF-sampled estimate){}.",
            counts[1],
            if dom.sphere {
                "; the model transmits: the energy it scatters (importance) over the sphere, out directions above and below"
            } else {
                ""
            }
        ))
        .chain(tally.lines.drain(..))
        .collect(),
        figures: json!({ "samples": samples, "bsdf_samples": counts[1], "directions": tally.dirs }),
    }
}

/// The figures and verdicts over the directions.
struct Tally {
    importance_sampling: bool,
    /// Reflected and transmitted parts are reported (a model with transmission).
    transmission: bool,
    samples: usize,
    lines: Vec<String>,
    dirs: Vec<serde_json::Value>,
    finite: bool,
    energy: Stage,
    energy_cubature: bool,
    agree: Stage,
    /// (excess/se, albedo, se, θ) of the cosine-sampled estimate closest to exceeding 1.
    worst_energy: (f64, f64, f64, f64),
    /// (z, cosine, BSDF-sampled, their standard errors, θ) of the largest disagreement.
    worst_agree: (f64, f64, f64, f64, f64, f64),
    worst_gap: (f64, f64),
    max_albedo: f64,
    max_q: f64,
}

fn worse_stage(a: Stage, b: Stage) -> Stage {
    let rank = |s: Stage| match s {
        Stage::Pass => 0,
        Stage::NotConfirmed => 1,
        Stage::Confirmed => 2,
    };
    if rank(b) > rank(a) {
        b
    } else {
        a
    }
}

impl Tally {
    fn new(importance_sampling: bool, samples: usize, transmission: bool) -> Tally {
        Tally {
            importance_sampling,
            transmission,
            samples,
            lines: vec![],
            dirs: vec![],
            finite: true,
            energy: Stage::Pass,
            energy_cubature: true,
            agree: Stage::Pass,
            worst_energy: (f64::NEG_INFINITY, 0.0, 0.0, 0.0),
            worst_agree: (f64::NEG_INFINITY, 0.0, 0.0, 0.0, 0.0, 0.0),
            worst_gap: (0.0, 0.0),
            max_albedo: f64::NEG_INFINITY,
            max_q: f64::NEG_INFINITY,
        }
    }

    fn add(
        &mut self,
        out: DVec3,
        e: &Estimates,
        confirm: Option<&Estimates>,
        (q, q_t): (&([f64; 3], [f64; 3]), [f64; 3]),
        refl: Spectrum,
        (energy, agree): (Stage, Stage),
    ) {
        let theta = spherical::theta(out);
        let (cm, cs, im, is) = (
            e.cos.mean(),
            e.cos.std_error(),
            e.imp.mean(),
            e.imp.std_error(),
        );
        let (qm, qe) = *q;
        let shown = if self.importance_sampling { im } else { cm };
        self.lines.push(format!(
            " out = {} => Estimate: {} vs. {}",
            fmt_vec3(out),
            fmt_list(&shown),
            fmt_list(&refl.0)
        ));
        self.lines.push(format!(
            "   cosine-weighted {} ± {}, BSDF-sampled {} ± {} (standard errors), cubature {} ± {}",
            fmt_list(&cm),
            fmt_list(&cs),
            fmt_list(&im),
            fmt_list(&is),
            fmt_list(&qm),
            fmt_list(&qe)
        ));
        if self.transmission {
            let minus = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            let (ct, it) = (e.cos_t.mean(), e.imp_t.mean());
            self.lines.push(format!(
                "   reflected {} / {} / {}, transmitted {} ± {} / {} ± {} / {} (cosine-weighted / BSDF-sampled / cubature)",
                fmt_list(&minus(cm, ct)),
                fmt_list(&minus(im, it)),
                fmt_list(&minus(qm, q_t)),
                fmt_list(&ct),
                fmt_list(&e.cos_t.std_error()),
                fmt_list(&it),
                fmt_list(&e.imp_t.std_error()),
                fmt_list(&q_t)
            ));
        }
        if let Some(c) = confirm {
            self.lines.push(format!(
                "   suspect: re-run on fresh samples cosine-weighted {} ± {}, BSDF-sampled {} ± {} ({})",
                fmt_list(&c.cos.mean()),
                fmt_list(&c.cos.std_error()),
                fmt_list(&c.imp.mean()),
                fmt_list(&c.imp.std_error()),
                if energy.fails() || agree.fails() { "confirmed" } else { "not confirmed" }
            ));
        }
        self.energy = worse_stage(self.energy, energy);
        self.agree = worse_stage(self.agree, agree);
        for ch in 0..3 {
            self.channel(ch, theta, e, q, refl);
        }
        self.dirs.push(json!({
            "out": [out.x, out.y, out.z],
            "cosine": cm, "cosine_se": cs, "cubature": qm, "cubature_error": qe,
            "importance": im, "importance_se": is,
            "transmitted": self.transmission.then(|| json!({
                "cosine": e.cos_t.mean(), "cosine_se": e.cos_t.std_error(),
                "importance": e.imp_t.mean(), "importance_se": e.imp_t.std_error(),
                "cubature": q_t,
            })),
            "confirm": confirm.map(|c| json!({
                "cosine": c.cos.mean(), "cosine_se": c.cos.std_error(),
                "importance": c.imp.mean(), "importance_se": c.imp.std_error(),
            })),
            "reflectance": refl.0,
        }));
    }

    fn channel(
        &mut self,
        ch: usize,
        theta: f64,
        e: &Estimates,
        q: &([f64; 3], [f64; 3]),
        refl: Spectrum,
    ) {
        let (cm, cs) = (e.cos.mean()[ch], e.cos.std_error()[ch]);
        let (im, is) = (e.imp.mean()[ch], e.imp.std_error()[ch]);
        let (qm, qe) = (q.0[ch], q.1[ch]);
        if !(cm.is_finite() && im.is_finite()) {
            self.finite = false;
            return;
        }
        if qm - 1.0 > 3.0 * qe + 1e-9 {
            self.energy_cubature = false;
        }
        self.max_albedo = self.max_albedo.max(cm).max(qm);
        self.max_q = self.max_q.max(qm);
        let excess = cm - 1.0;
        let zs = if cs > 0.0 {
            excess / cs
        } else if excess > 1e-12 {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        };
        if zs > self.worst_energy.0 || self.worst_energy.0 == f64::NEG_INFINITY {
            self.worst_energy = (zs, cm, cs, theta);
        }
        let se = (cs * cs + is * is).sqrt();
        let d = (cm - im).abs();
        let za = if se > 0.0 {
            d / se
        } else if d > 1e-9 * cm.abs().max(im.abs()) {
            f64::INFINITY
        } else {
            0.0
        };
        if za > self.worst_agree.0 {
            self.worst_agree = (za, cm, im, cs, is, theta);
        }
        let gap = (cm - refl.0[ch]).abs();
        if gap > self.worst_gap.0 {
            self.worst_gap = (gap, gap / cm.abs().max(1e-300));
        }
    }

    fn criteria(&self, tests: &Tests, m: usize, samples_eval: bool) -> Vec<Criterion> {
        let mut criteria = vec![];
        if !self.finite {
            criteria.push(Criterion::new(
                "finite",
                false,
                "estimates are finite",
                "NaN or infinite estimate",
                None,
            ));
        }
        criteria.push(self.energy_criterion(tests.z_one, m));
        criteria.push(self.agreement_criterion(tests.z_two, m, samples_eval));
        criteria.push(Criterion::info(
            "reflectance()",
            "gap between the estimate and the model's reflectance() approximation (not judged)",
            format!(
                "max |gap| {} ({}%)",
                fmt_g(self.worst_gap.0),
                fmt_g(100.0 * self.worst_gap.1)
            ),
        ));
        criteria
    }

    fn confirmation(stage: Stage) -> &'static str {
        match stage {
            Stage::Pass => "",
            Stage::NotConfirmed => "; above the limit once, not confirmed on fresh samples",
            Stage::Confirmed => "; confirmed on fresh samples",
        }
    }

    fn energy_criterion(&self, z_one: f64, m: usize) -> Criterion {
        let rule = format!(
            "albedo <= 1: cosine-sampled within {z_one:.2} standard errors (one-sided, Šidák over {m}; a direction above is measured again on fresh samples and fails only if above again), cubature within 3 error estimates"
        );
        let (_, albedo, se, theta) = self.worst_energy;
        let measured = format!(
            "max albedo {} ± {} (cosine-sampled) at θ = {}°, {} (cubature){}",
            fmt_g(albedo),
            fmt_g(se),
            fmt_g(theta.to_degrees()),
            fmt_g(self.max_q),
            Self::confirmation(self.energy)
        );
        if !self.energy_cubature {
            return Criterion::new("energy", false, rule, measured, Some(self.max_albedo));
        }
        if self.samples < MIN_MC_SAMPLES {
            return Criterion::inconclusive(
                "energy",
                format!("{rule}; the Monte Carlo part needs at least {MIN_MC_SAMPLES} samples"),
                measured,
            );
        }
        Criterion::new(
            "energy",
            !self.energy.fails(),
            rule,
            measured,
            Some(self.max_albedo),
        )
    }

    fn agreement_criterion(&self, z_two: f64, m: usize, samples_eval: bool) -> Criterion {
        let rule = format!(
            "|cosine − BSDF-sampled| <= {z_two:.2} combined standard errors (Šidák over {m}), or BSDF-sampled within {z_two:.2} standard errors of the cubature; a direction outside both is measured again on fresh samples and fails only if outside again"
        );
        let w = self.worst_agree;
        let measured = format!(
            "worst {} vs {} (± {}, ± {}), {} σ at θ = {}°{}",
            fmt_g(w.1),
            fmt_g(w.2),
            fmt_g(w.3),
            fmt_g(w.4),
            fmt_g(w.0),
            fmt_g(w.5.to_degrees()),
            Self::confirmation(self.agree)
        );
        if !samples_eval {
            return Criterion::info(
                "agreement",
                format!(
                    "{rule} (not judged: placeholder sampling, importance_samples_eval = false)"
                ),
                measured,
            );
        }
        if self.samples < MIN_MC_SAMPLES {
            return Criterion::inconclusive(
                "agreement",
                format!("{rule}; needs at least {MIN_MC_SAMPLES} samples"),
                measured,
            );
        }
        Criterion::new("agreement", !self.agree.fails(), rule, measured, Some(w.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::warp;

    #[test]
    fn bins_agree_with_the_angles() {
        let mut rng = for_check(3, 4, 5);
        for _ in 0..20_000 {
            let d = warp::uniform_hemisphere(uniform_pair(&mut rng));
            let t = ((spherical::theta(d) / (0.5 * PI) * Q_THETA as f64) as usize).min(Q_THETA - 1);
            let p = ((spherical::phi(d) / (2.0 * PI) * Q_PHI as f64) as usize).min(Q_PHI - 1);
            assert_eq!(q_bin(d, false), Some(t * Q_PHI + p), "{d:?}");
            assert_eq!(
                q_bin(mirror(d), true),
                Some(Q_BINS + t * Q_PHI + p),
                "{d:?}"
            );
        }
        assert_eq!(q_bin(DVec3::new(0.0, 0.0, -1.0), false), None);
        assert_eq!(q_bin(DVec3::Z, false), Some(0));
    }

    #[test]
    fn cosine_directions_are_those_of_cosine_direction() {
        use rand::SeedableRng;
        let mut a = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let mut b = a.clone();
        let mut batch = vec![];
        for n in [0, 1, 17, 5000] {
            cosine_directions(&mut a, n, &mut batch);
            let one: Vec<DVec3> = (0..n).map(|_| cosine_direction(&mut b)).collect();
            assert_eq!(batch, one);
        }
        assert_eq!(a, b, "the same numbers drawn");
    }

    #[test]
    fn cosine_directions_have_the_cosine_density() {
        // E[z] = 2/3 and E[z²] = 1/2 under cos θ/π; the azimuth is uniform.
        let mut rng = for_check(1, 2, 3);
        let n = 400_000;
        let (mut z1, mut z2, mut x) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let d = cosine_direction(&mut rng);
            assert!((d.length() - 1.0).abs() < 1e-12 && d.z > 0.0);
            z1 += d.z;
            z2 += d.z * d.z;
            x += d.x;
        }
        let n = n as f64;
        assert!((z1 / n - 2.0 / 3.0).abs() < 3e-3 && (z2 / n - 0.5).abs() < 3e-3);
        assert!((x / n).abs() < 3e-3);
    }
}
