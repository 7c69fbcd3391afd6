//! The `pdfInt` check: the integral of pdf(·, out) over the sphere for `trials` random out
//! directions, by uniform Monte Carlo (BBM's estimate, for Radiance and Importance) and by the
//! deterministic adaptive cubature of the chi-square test; the mass lost (1 − ∫) and the
//! fraction of BSDF samples that end below the horizon or are rejected.

use super::common::{
    hemi_name, ordered, over_sphere, pdf_into, sample_into, tag, trial_directions, unit_count,
    unit_range, with_scratch, Stage, MIN_MC_SAMPLES,
};
use super::sample::{sphere_integrals, MASS_TOLERANCE};
use super::{CheckResult, Criterion, PdfIntOptions};
use crate::bsdf::{to_bsdf_string, Bsdf, TransportMode};
use crate::format::{fmt_g, fmt_vec3};
use crate::math::stats::{normal_quantile, sidak, MeanVar, ShiftedSums};
use crate::math::{warp, DVec3};
use crate::registry::declared_transmission;
use crate::stream::{for_check, uniform_pair, unit_key};
use serde_json::json;
use std::f64::consts::PI;

/// BSDF samples drawn per trial to measure the fraction lost.
const LOSS_SAMPLES: usize = 100_000;

/// The Monte Carlo integral of one trial, for Radiance and Importance: (estimates, the part
/// below the horizon as a sum over samples).
#[derive(Clone, Copy, Debug, Default)]
struct McIntegral {
    acc: [MeanVar; 2],
    below: [f64; 2],
}

/// Uniform-sphere Monte Carlo integrals of pdf(·, out) for each (trial, out), one
/// `pdf_batch` per unit and unit of transport.
fn mc_integrals(
    b: &dyn Bsdf,
    dirs: &[(usize, DVec3)],
    samples: usize,
    seed: u64,
    tag: u64,
) -> Vec<McIntegral> {
    let per = unit_count(samples);
    let mut out = vec![McIntegral::default(); dirs.len()];
    let job = |k: usize| {
        let (d, u) = (k / per, k % per);
        let (trial, wo) = dirs[d];
        let mut rng = for_check(seed, tag, unit_key(trial, u));
        let n = unit_range(samples, u).len();
        with_scratch(|s| {
            s.wi.clear();
            s.wi.extend((0..n).map(|_| warp::uniform_sphere(uniform_pair(&mut rng))));
            s.same_wo(wo, n);
            let mut part = [ShiftedSums::default(); 2];
            let mut below = [0.0; 2];
            for (k, unit) in [TransportMode::Radiance, TransportMode::Importance]
                .into_iter()
                .enumerate()
            {
                pdf_into(b, &s.wi, &s.wo, unit, &mut s.p);
                for (p, w) in s.p.iter().zip(&s.wi) {
                    let v = p * 4.0 * PI;
                    part[k].push(v);
                    if w.z < 0.0 {
                        below[k] += v;
                    }
                }
            }
            (part.map(|s| s.mean_var()), below)
        })
    };
    ordered(dirs.len() * per, job, |k, (acc, below)| {
        let m = &mut out[k / per];
        for u in 0..2 {
            m.acc[u].merge(&acc[u]);
            m.below[u] += below[u];
        }
        true
    });
    out
}

/// The fraction of BSDF samples lost (no direction, zero pdf or below the horizon) for each
/// out direction, from `n` samples.
fn lost_fractions(b: &dyn Bsdf, dirs: &[(usize, DVec3)], n: usize, seed: u64) -> Vec<f64> {
    // Below the horizon is lost only for a model without transmission.
    let floor = if declared_transmission(b) {
        f64::NEG_INFINITY
    } else {
        0.0
    };
    let per = unit_count(n);
    let mut lost = vec![0usize; dirs.len()];
    let job = |k: usize| {
        let (d, u) = (k / per, k % per);
        let (trial, wo) = dirs[d];
        let m = unit_range(n, u).len();
        with_scratch(|s| {
            s.uniforms(
                &mut for_check(seed, tag::PDF_INT_LOSS, unit_key(trial, u)),
                m,
            );
            s.same_wo(wo, m);
            sample_into(b, &s.wo, &s.u, TransportMode::Radiance, &mut s.s);
            s.s.iter()
                .filter(|d| !matches!(d, Some(d) if d.pdf > 0.0 && d.direction.z >= floor))
                .count()
        })
    };
    ordered(dirs.len() * per, job, |k, l| {
        lost[k / per] += l;
        true
    });
    lost.into_iter().map(|l| l as f64 / n as f64).collect()
}

/// Whether a Monte Carlo integral exceeds 1 by more than `z` standard errors (either unit).
fn exceeds(m: &McIntegral, z: f64) -> bool {
    m.acc
        .iter()
        .any(|a| a.mean.is_finite() && a.mean - 1.0 > z * a.std_error() + 1e-9)
}

/// pdfInt: ∫pdf ≤ 1, by Monte Carlo (two-stage rule) and by cubature.
pub fn pdf_int(b: &dyn Bsdf, o: &PdfIntOptions) -> CheckResult {
    let samples = o.samples.unwrap_or(100_000);
    let trials = o.trials.unwrap_or(10);
    let m = 2 * trials;
    let z = normal_quantile(1.0 - sidak(o.significance, m));
    let dirs: Vec<(usize, DVec3)> = trial_directions(
        o.seed,
        tag::PDF_INT_DIR,
        trials,
        over_sphere(b, o.sample_sphere),
    )
    .into_iter()
    .enumerate()
    .collect();
    let n = samples as f64;
    let mc = mc_integrals(b, &dirs, samples, o.seed, tag::PDF_INT);
    // Suspect trials are measured again on fresh samples.
    let suspect: Vec<(usize, DVec3)> = dirs
        .iter()
        .copied()
        .filter(|&(t, _)| exceeds(&mc[t], z))
        .collect();
    let again = mc_integrals(b, &suspect, samples, o.seed, tag::PDF_INT | tag::CONFIRM);
    let lost = lost_fractions(b, &dirs, samples.min(LOSS_SAMPLES), o.seed);
    let wo: Vec<DVec3> = dirs.iter().map(|d| d.1).collect();
    let cub = sphere_integrals(b, &wo, 10, 20, 8, n);
    let mut t = Tally::new(z);
    let mut lines = vec![format!(
        "Testing PDF integral with {samples} samples, for {trials} random directions sampled over the {}",
        hemi_name(over_sphere(b, o.sample_sphere))
    )];
    let mut trial_json = vec![];
    for (k, &(_, out)) in dirs.iter().enumerate() {
        let confirm = suspect.iter().position(|s| s.0 == k).map(|i| &again[i]);
        let stage = Stage::of(confirm.is_some(), || confirm.is_some_and(|c| exceeds(c, z)));
        t.add(&mc[k], stage, cub[k], lost[k]);
        lines.extend(trial_lines(out, &mc[k], confirm, cub[k], lost[k], n));
        let a = &mc[k].acc;
        trial_json.push(json!({
            "out": [out.x, out.y, out.z],
            "integral": [a[0].mean, a[1].mean], "std_error": [a[0].std_error(), a[1].std_error()],
            "confirm_integral": confirm.map(|c| [c.acc[0].mean, c.acc[1].mean]),
            "below_horizon": [mc[k].below[0] / n, mc[k].below[1] / n],
            "samples_lost": lost[k],
            "cubature": {"integral": cub[k].0, "error": cub[k].1, "below_horizon": cub[k].2},
        }));
    }
    CheckResult {
        check: "pdfInt",
        bsdf: to_bsdf_string(b),
        lines,
        summary: format!(
            "max ∫pdf {:.4} (cubature), {:.4} ({:+.1}σ, Monte Carlo)",
            t.cub_max.0,
            t.max_int,
            t.worst.0.max(-99.0)
        ),
        criteria: t.criteria(m, samples),
        figures: json!({ "samples": samples, "trials": trial_json }),
    }
}

fn trial_lines(
    out: DVec3,
    m: &McIntegral,
    confirm: Option<&McIntegral>,
    (cv, ce, cb): (f64, f64, f64),
    lost: f64,
    n: f64,
) -> Vec<String> {
    let (ir, ii) = (m.acc[0].mean, m.acc[1].mean);
    let mut lines = vec![format!(
        " Integral = {}/{} (radiance/importance) for {}",
        fmt_g(ir),
        fmt_g(ii),
        fmt_vec3(out)
    )];
    if let Some(c) = confirm {
        lines.push(format!(
            "   above 1: re-run on fresh samples {}/{} ± {}/{}",
            fmt_g(c.acc[0].mean),
            fmt_g(c.acc[1].mean),
            fmt_g(c.acc[0].std_error()),
            fmt_g(c.acc[1].std_error())
        ));
    }
    // Uniform Monte Carlo (BBM's estimate above) misses sharp lobes; the adaptive cubature
    // of the chi-square test finds them and bounds its error.
    lines.push(format!(
        "   cubature ∫pdf = {} ± {} (error bound), below the horizon {}",
        fmt_g(cv),
        fmt_g(ce),
        fmt_g(cb)
    ));
    lines.push(format!(
        "   ± {}/{} (standard error); part below the horizon {}; 1 − ∫ = {} (Monte Carlo); BSDF samples lost (none, zero pdf or below the horizon) {}%",
        fmt_g(m.acc[0].std_error()),
        fmt_g(m.acc[1].std_error()),
        fmt_g(m.below[0] / n),
        fmt_g(1.0 - ir),
        fmt_g(100.0 * lost)
    ));
    lines
}

/// The figures the criteria need, over the trials.
struct Tally {
    z: f64,
    ok: bool,
    finite: bool,
    /// (z, integral, standard error) of the largest excess.
    worst: (f64, f64, f64),
    max_int: f64,
    max_lost: f64,
    not_confirmed: usize,
    cub_ok: bool,
    /// (max ∫pdf, its error bound) of the cubature, and the largest mass lost 1 − ∫.
    cub_max: (f64, f64),
    cub_lost: f64,
}

impl Tally {
    fn new(z: f64) -> Tally {
        Tally {
            z,
            ok: true,
            finite: true,
            worst: (f64::NEG_INFINITY, 0.0, 0.0),
            max_int: f64::NEG_INFINITY,
            max_lost: 0.0,
            not_confirmed: 0,
            cub_ok: true,
            cub_max: (f64::NEG_INFINITY, 0.0),
            cub_lost: 0.0,
        }
    }

    fn add(&mut self, m: &McIntegral, stage: Stage, (cv, ce, _): (f64, f64, f64), lost: f64) {
        if cv.is_nan() || cv > 1.0 + MASS_TOLERANCE + 3.0 * ce {
            self.cub_ok = false;
        }
        if cv > self.cub_max.0 || cv.is_nan() {
            self.cub_max = (cv, ce);
        }
        self.cub_lost = self.cub_lost.max(1.0 - cv);
        self.ok &= !stage.fails();
        self.not_confirmed += usize::from(stage == Stage::NotConfirmed);
        for a in &m.acc {
            if !a.mean.is_finite() {
                self.finite = false;
                continue;
            }
            self.max_int = self.max_int.max(a.mean);
            let (se, excess) = (a.std_error(), a.mean - 1.0);
            let zs = if se > 0.0 {
                excess / se
            } else if excess > 1e-9 {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            };
            if zs > self.worst.0 {
                self.worst = (zs, a.mean, se);
            }
        }
        self.max_lost = self.max_lost.max(lost);
    }

    fn criteria(&self, m: usize, samples: usize) -> Vec<Criterion> {
        let mut criteria = vec![];
        if !self.finite {
            criteria.push(Criterion::new(
                "finite",
                false,
                "integral is finite",
                "NaN or infinite",
                None,
            ));
        }
        let rule = format!(
            "∫pdf <= 1 + {:.2} standard errors (one-sided, Šidák over {m}); a trial above is measured again on fresh samples and fails only if it is above again",
            self.z
        );
        let mut measured = format!(
            "max ∫pdf {} ± {} ({:.2} σ above 1)",
            fmt_g(self.worst.1),
            fmt_g(self.worst.2),
            self.worst.0
        );
        if self.not_confirmed > 0 {
            measured.push_str(&format!(
                "; {} trial(s) above 1 not confirmed on fresh samples",
                self.not_confirmed
            ));
        }
        criteria.push(if samples < MIN_MC_SAMPLES {
            Criterion::inconclusive(
                "integral",
                format!("{rule}; needs at least {MIN_MC_SAMPLES} samples"),
                measured,
            )
        } else {
            Criterion::new("integral", self.ok, rule, measured, Some(self.max_int))
        });
        criteria.push(Criterion::new(
            "cubature",
            self.cub_ok,
            format!(
                "deterministic ∫pdf <= 1 + {MASS_TOLERANCE} + 3 error bounds (adaptive cubature over 10 x 20 bins)"
            ),
            format!("max ∫pdf {} ± {}", fmt_g(self.cub_max.0), fmt_g(self.cub_max.1)),
            Some(self.cub_max.0),
        ));
        criteria.push(Criterion::info(
            "mass lost",
            "1 − ∫pdf (cubature) and the fraction of BSDF samples below the horizon or rejected (not judged)",
            format!(
                "up to {} of the mass and {}% of samples lost",
                fmt_g(self.cub_lost.max(0.0)),
                fmt_g(100.0 * self.max_lost)
            ),
        ));
        criteria
    }
}
