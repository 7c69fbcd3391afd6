//! The losses a fit minimises, and a [`Target`]: a reference evaluated once on a set of
//! direction pairs, against which models are scored.
//!
//! With f the model, r the reference (RGB, no cosine), c⁺ = max(cos θi, 0), Σ_c a sum over the
//! three channels and N the number of pairs:
//!
//! BBM's losses (`loss/cosine_weighted_l2.h`, `loss/cosine_weighted_log.h`; the mean over the
//! pairs of BBM's `sampledlossfunction`), weights W as in BBM:
//! - `l2` (BBM's `nganL2`): (1/N) Σ Σ_c ((f − r)·c⁺)² · sin θi sin θo
//! - `log` (BBM's `standardLog`): (1/N) Σ Σ_c (ln(1 + f c⁺) − ln(1 + r c⁺))² · sin θi sin θo
//! - `low-l2`, `low-log` (BBM's `lowL2`, `lowLog`): the same with W = sin θi
//! - `bieron-l2`, `bieron-log` (BBM's `bieronL2`, `bieronLog`): W = max(cos θo, 0) sin θi sin θo
//!
//! The published metrics, with w the solid-angle measure of each pair (see
//! [`super::directions`]):
//! - `ngan` (Ngan et al. 2005, the fits in `ngan_*.fit`), and `e1` (Löw et al. 2012's E1, which
//!   is Ngan et al.'s metric): √( Σ w Σ_c ((f − r)·c⁺)² / (3 Σ w) )
//! - `e2` (Löw et al. 2012's E2): √( Σ w Σ_c (ln(1 + f c⁺) − ln(1 + r c⁺))² / (3 Σ w) )
//!
//! Every L2-type loss is Σ q_k Σ_c (f − r)² for per-pair weights q_k (then normalised), so the
//! albedo-like parameters that scale a model linearly can be solved by linear least squares
//! ([`LossKind::quadratic_weight`]); the log losses have no such form.

use super::directions::{sin_theta, Samples};
use crate::bsdf::{Bsdf, Component, TransportMode};
use crate::error::{Error, Result};
use crate::grad::Differentiable;
use crate::math::DVec3;
use crate::spectrum::Spectrum;
use crate::stream::FIT_UNIT_PAIRS;
use rayon::prelude::*;

/// Which loss.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LossKind {
    /// BBM's nganL2: cosine-weighted L2, weighted by sin θi sin θo
    L2,
    /// BBM's standardLog: cosine-weighted log, weighted by sin θi sin θo
    Log,
    /// BBM's lowL2: cosine-weighted L2, weighted by sin θi
    LowL2,
    /// BBM's lowLog: cosine-weighted log, weighted by sin θi
    LowLog,
    /// BBM's bieronL2: cosine-weighted L2, weighted by cos θo sin θi sin θo
    BieronL2,
    /// BBM's bieronLog: cosine-weighted log, weighted by cos θo sin θi sin θo
    BieronLog,
    /// Ngan et al. 2005: RMS of the cosine-weighted difference over the solid angle
    Ngan,
    /// Löw et al. 2012's E1 (Ngan et al.'s metric)
    E1,
    /// Löw et al. 2012's E2: RMS of the difference of ln(1 + f cos θi)
    E2,
}

impl LossKind {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            LossKind::L2 => "l2",
            LossKind::Log => "log",
            LossKind::LowL2 => "low-l2",
            LossKind::LowLog => "low-log",
            LossKind::BieronL2 => "bieron-l2",
            LossKind::BieronLog => "bieron-log",
            LossKind::Ngan => "ngan",
            LossKind::E1 => "e1",
            LossKind::E2 => "e2",
        }
    }

    /// True for BBM's own losses (they sum over BBM's grid unless told otherwise).
    pub fn is_bbm(self) -> bool {
        !matches!(self, LossKind::Ngan | LossKind::E1 | LossKind::E2)
    }

    fn is_log(self) -> bool {
        matches!(
            self,
            LossKind::Log | LossKind::LowLog | LossKind::BieronLog | LossKind::E2
        )
    }

    /// The weight of a pair (BBM's W, or the pair's measure for the published metrics).
    fn weight(self, wi: DVec3, wo: DVec3, measure: f64) -> f64 {
        match self {
            LossKind::L2 | LossKind::Log => sin_theta(wi) * sin_theta(wo),
            LossKind::LowL2 | LossKind::LowLog => sin_theta(wi),
            LossKind::BieronL2 | LossKind::BieronLog => {
                wo.z.max(0.0) * sin_theta(wi) * sin_theta(wo)
            }
            LossKind::Ngan | LossKind::E1 | LossKind::E2 => measure,
        }
    }

    /// One pair's term of the sum.
    #[inline]
    pub fn term(self, wi: DVec3, wo: DVec3, measure: f64, f: Spectrum, r: Spectrum) -> f64 {
        let c = wi.z.max(0.0);
        let mut s = 0.0;
        for k in 0..3 {
            let d = if self.is_log() {
                (1.0 + f[k] * c).ln() - (1.0 + r[k] * c).ln()
            } else {
                (f[k] - r[k]) * c
            };
            s += d * d;
        }
        s * self.weight(wi, wo, measure)
    }

    /// One pair's term and its derivative with respect to each channel of f (the same
    /// arithmetic as [`LossKind::term`] for the term).
    #[inline]
    pub fn term_and_slope(
        self,
        wi: DVec3,
        wo: DVec3,
        measure: f64,
        f: Spectrum,
        r: Spectrum,
    ) -> (f64, [f64; 3]) {
        let c = wi.z.max(0.0);
        let w = self.weight(wi, wo, measure);
        let (mut s, mut slope) = (0.0, [0.0; 3]);
        for k in 0..3 {
            let (d, dd) = if self.is_log() {
                let d = (1.0 + f[k] * c).ln() - (1.0 + r[k] * c).ln();
                (d, c / (1.0 + f[k] * c))
            } else {
                ((f[k] - r[k]) * c, c)
            };
            s += d * d;
            slope[k] = 2.0 * d * dd * w;
        }
        (s * w, slope)
    }

    /// The loss and its gradient from the sum of the terms and the sum of their gradients.
    pub fn finish_gradient(
        self,
        sum: f64,
        grad: &[f64],
        n: usize,
        total_measure: f64,
    ) -> (f64, Vec<f64>) {
        let loss = self.finish(sum, n, total_measure);
        let scale = if self.is_bbm() {
            1.0 / n as f64
        } else if loss > 0.0 {
            // d√(S/(3M)) = dS / (2·3M·√(S/(3M))).
            1.0 / (6.0 * total_measure * loss)
        } else {
            0.0
        };
        (loss, grad.iter().map(|g| g * scale).collect())
    }

    /// The loss from the sum of the terms, the number of pairs and their total measure.
    pub fn finish(self, sum: f64, n: usize, total_measure: f64) -> f64 {
        if self.is_bbm() {
            sum / n as f64
        } else {
            (sum / (3.0 * total_measure)).sqrt()
        }
    }

    /// For an L2-type loss, q with term = q · Σ_c (f − r)²; `None` for a log loss.
    pub fn quadratic_weight(self, wi: DVec3, wo: DVec3, measure: f64) -> Option<f64> {
        if self.is_log() {
            return None;
        }
        let c = wi.z.max(0.0);
        Some(c * c * self.weight(wi, wo, measure))
    }

    /// The L2-type loss with the same weights as a log loss (`None` for an L2-type one): a log
    /// fit starts from the closed-form fit under it.
    pub fn paired_l2(self) -> Option<LossKind> {
        match self {
            LossKind::Log => Some(LossKind::L2),
            LossKind::LowLog => Some(LossKind::LowL2),
            LossKind::BieronLog => Some(LossKind::BieronL2),
            LossKind::E2 => Some(LossKind::E1),
            _ => None,
        }
    }

    /// True when minimising Σ terms minimises the loss and the terms are quadratic in f.
    pub fn allows_linear_least_squares(self) -> bool {
        !self.is_log()
    }
}

/// A reference evaluated on direction pairs.
#[derive(Debug)]
pub struct Target {
    pub samples: Samples,
    pub reference: Vec<Spectrum>,
    pub loss: LossKind,
    /// What the pairs are (for reports).
    pub description: String,
    total_measure: f64,
}

/// The half-open index ranges of the work units over `n` items.
pub fn chunks(n: usize) -> impl IndexedParallelIterator<Item = std::ops::Range<usize>> {
    (0..n.div_ceil(FIT_UNIT_PAIRS))
        .into_par_iter()
        .map(move |c| c * FIT_UNIT_PAIRS..((c + 1) * FIT_UNIT_PAIRS).min(n))
}

/// Evaluate a model on every pair, one batch call per work unit.
pub fn eval_all(model: &dyn Bsdf, samples: &Samples) -> Vec<Spectrum> {
    let parts: Vec<Vec<Spectrum>> = chunks(samples.len())
        .map(|r| {
            let mut out = vec![Spectrum::ZERO; r.len()];
            model.eval_batch(
                &samples.wi[r.clone()],
                &samples.wo[r],
                Component::ALL,
                TransportMode::Radiance,
                &mut out,
            );
            out
        })
        .collect();
    parts.concat()
}

fn describe_pair(wi: DVec3, wo: DVec3) -> String {
    format!(
        "wi = ({:.6}, {:.6}, {:.6}), wo = ({:.6}, {:.6}, {:.6})",
        wi.x, wi.y, wi.z, wo.x, wo.y, wo.z
    )
}

impl Target {
    /// Evaluate `reference` on `samples`. A non-finite or negative reference value, or an
    /// empty set, is an error naming the pair.
    pub fn new(reference: &dyn Bsdf, samples: Samples, loss: LossKind) -> Result<Target> {
        if samples.is_empty() {
            return Err(Error::Input(
                "no direction pair is left to fit (check --max-theta and the reference)".into(),
            ));
        }
        let values = eval_all(reference, &samples);
        if let Some(k) = values
            .iter()
            .position(|v| v.0.iter().any(|x| !x.is_finite()))
        {
            return Err(Error::Input(format!(
                "the reference cannot be evaluated: it gives {:?} at {}",
                values[k].0,
                describe_pair(samples.wi[k], samples.wo[k])
            )));
        }
        if let Some(k) = values.iter().position(|v| v.0.iter().any(|&x| x < 0.0)) {
            return Err(Error::Input(format!(
                "the reference cannot be evaluated as a reflectance: it gives the negative value {:?} at {}",
                values[k].0,
                describe_pair(samples.wi[k], samples.wo[k])
            )));
        }
        if values.iter().all(|v| v.0 == [0.0; 3]) {
            return Err(Error::Input(
                "the reference is zero at every direction pair: there is nothing to fit".into(),
            ));
        }
        let total_measure = samples.measure.iter().sum();
        Ok(Target {
            samples,
            reference: values,
            loss,
            description: String::new(),
            total_measure,
        })
    }

    /// The target without the pairs where the reference is 0 in every channel (a MERL
    /// table's missing measurements).
    pub fn without_missing(self) -> Result<Target> {
        let keep: Vec<bool> = self.reference.iter().map(|v| v.0 != [0.0; 3]).collect();
        let s = &self.samples;
        let mut samples = Samples {
            merl_index: s.merl_index.as_ref().map(|_| vec![]),
            ..Samples::default()
        };
        let mut reference = vec![];
        for (k, &kept) in keep.iter().enumerate() {
            if kept {
                samples.wi.push(s.wi[k]);
                samples.wo.push(s.wo[k]);
                samples.measure.push(s.measure[k]);
                if let (Some(dst), Some(src)) = (&mut samples.merl_index, &s.merl_index) {
                    dst.push(src[k]);
                }
                reference.push(self.reference[k]);
            }
        }
        let total_measure = samples.measure.iter().sum();
        Ok(Target {
            samples,
            reference,
            loss: self.loss,
            description: self.description,
            total_measure,
        })
    }

    /// The same pairs and reference values under another loss.
    pub fn with_loss(&self, loss: LossKind) -> Target {
        Target {
            samples: self.samples.clone(),
            reference: self.reference.clone(),
            loss,
            description: self.description.clone(),
            total_measure: self.total_measure,
        }
    }

    pub fn len(&self) -> usize {
        self.samples.len()
    }

    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// The loss of precomputed model values (one per pair).
    pub fn loss_of_values(&self, f: &[Spectrum]) -> f64 {
        let parts: Vec<f64> = chunks(self.len())
            .map(|r| self.partial(r.clone(), &f[r]))
            .collect();
        self.finish(parts.iter().sum())
    }

    /// The loss of a model.
    pub fn loss_of(&self, model: &dyn Bsdf) -> f64 {
        let parts: Vec<f64> = chunks(self.len())
            .map(|r| {
                let mut f = vec![Spectrum::ZERO; r.len()];
                model.eval_batch(
                    &self.samples.wi[r.clone()],
                    &self.samples.wo[r.clone()],
                    Component::ALL,
                    TransportMode::Radiance,
                    &mut f,
                );
                self.partial(r, &f)
            })
            .collect();
        self.finish(parts.iter().sum())
    }

    /// The sum of the terms of the pairs in `r`, given the model's values there.
    fn partial(&self, r: std::ops::Range<usize>, f: &[Spectrum]) -> f64 {
        let s = &self.samples;
        r.zip(f)
            .map(|(k, &fk)| {
                self.loss
                    .term(s.wi[k], s.wo[k], s.measure[k], fk, self.reference[k])
            })
            .sum()
    }

    fn finish(&self, sum: f64) -> f64 {
        self.loss.finish(sum, self.len(), self.total_measure)
    }

    /// The loss of a model and its gradient with respect to the model's parameter inputs
    /// (in the order of `d`, which must be the same model): exact, from the model's
    /// derivatives. Summed per work unit in order, so independent of the thread count.
    pub fn loss_and_gradient(&self, d: &Differentiable) -> Result<(f64, Vec<f64>)> {
        let p = d.parameter_count();
        let parts: Vec<(f64, Vec<f64>)> = chunks(self.len())
            .map(|r| self.partial_gradient(d, r))
            .collect::<Result<_>>()?;
        let mut sum = 0.0;
        let mut grad = vec![0.0; p];
        for (s, g) in &parts {
            sum += s;
            grad.iter_mut().zip(g).for_each(|(a, b)| *a += b);
        }
        Ok(self
            .loss
            .finish_gradient(sum, &grad, self.len(), self.total_measure))
    }

    /// The sum of the terms of the pairs in `r` and of their gradients.
    fn partial_gradient(
        &self,
        d: &Differentiable,
        r: std::ops::Range<usize>,
    ) -> Result<(f64, Vec<f64>)> {
        let (s, p) = (&self.samples, d.parameter_count());
        let mut f = vec![Spectrum::ZERO; r.len()];
        let mut df = vec![[0.0; 3]; r.len() * p];
        d.eval_parameters(
            &s.wi[r.clone()],
            &s.wo[r.clone()],
            Component::ALL,
            TransportMode::Radiance,
            &mut f,
            &mut df,
        )
        .map_err(|e| Error::Input(e.to_string()))?;
        let (mut sum, mut grad) = (0.0, vec![0.0; p]);
        for (j, k) in r.enumerate() {
            let (t, slope) =
                self.loss
                    .term_and_slope(s.wi[k], s.wo[k], s.measure[k], f[j], self.reference[k]);
            sum += t;
            for (g, dfj) in grad.iter_mut().zip(&df[j * p..(j + 1) * p]) {
                *g += slope[0] * dfj[0] + slope[1] * dfj[1] + slope[2] * dfj[2];
            }
        }
        Ok((sum, grad))
    }

    /// The first pair where a model's value or its loss term is not finite, for messages.
    pub fn first_non_finite(&self, model: &dyn Bsdf) -> Option<String> {
        let f = eval_all(model, &self.samples);
        let s = &self.samples;
        (0..f.len()).find_map(|k| {
            let term = self
                .loss
                .term(s.wi[k], s.wo[k], s.measure[k], f[k], self.reference[k]);
            let at = describe_pair(s.wi[k], s.wo[k]);
            if !f[k].is_finite() {
                Some(format!("the model gives {:?} at {at}", f[k].0))
            } else if !term.is_finite() {
                Some(format!(
                    "the {} loss is not a number where the model gives {:?}, at {at}",
                    self.loss.name(),
                    f[k].0
                ))
            } else {
                None
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse_bsdf;
    use crate::tools::fit::directions::DirectionSet;

    fn target(reference: &str, loss: LossKind, set: DirectionSet) -> Target {
        Target::new(parse_bsdf(reference).unwrap().as_ref(), set.samples(), loss).unwrap()
    }

    #[test]
    fn bbm_losses_match_their_definitions_term_by_term() {
        let (wi, wo) = (
            DVec3::new(0.3, 0.1, 0.9).normalize(),
            DVec3::new(-0.5, 0.2, 0.6).normalize(),
        );
        let (f, r) = (Spectrum([0.2, 0.3, 0.4]), Spectrum([0.25, 0.1, 0.4]));
        let (si, so, c) = (sin_theta(wi), sin_theta(wo), wi.z);
        let l2: f64 = (0..3).map(|k| ((f[k] - r[k]) * c).powi(2)).sum();
        let lg: f64 = (0..3)
            .map(|k| ((1.0 + f[k] * c).ln() - (1.0 + r[k] * c).ln()).powi(2))
            .sum();
        let close = |a: f64, b: f64| assert!((a - b).abs() <= 1e-15 * b.abs(), "{a} {b}");
        close(LossKind::L2.term(wi, wo, 7.0, f, r), l2 * si * so);
        close(LossKind::LowL2.term(wi, wo, 7.0, f, r), l2 * si);
        close(
            LossKind::BieronL2.term(wi, wo, 7.0, f, r),
            l2 * si * so * wo.z,
        );
        close(LossKind::Log.term(wi, wo, 7.0, f, r), lg * si * so);
        close(LossKind::LowLog.term(wi, wo, 7.0, f, r), lg * si);
        close(
            LossKind::BieronLog.term(wi, wo, 7.0, f, r),
            lg * si * so * wo.z,
        );
        close(LossKind::Ngan.term(wi, wo, 7.0, f, r), l2 * 7.0);
        close(LossKind::E2.term(wi, wo, 7.0, f, r), lg * 7.0);
        let q = LossKind::L2.quadratic_weight(wi, wo, 7.0).unwrap();
        let sq: f64 = (0..3).map(|k| (f[k] - r[k]).powi(2)).sum();
        close(LossKind::L2.term(wi, wo, 7.0, f, r), q * sq);
        assert!(LossKind::Log.quadratic_weight(wi, wo, 7.0).is_none());
    }

    #[test]
    fn a_model_scores_zero_against_itself_and_more_against_another() {
        let set = DirectionSet::Bbm {
            inc: [12, 8],
            out: [6, 5],
        };
        for loss in [LossKind::L2, LossKind::Log, LossKind::Ngan, LossKind::E2] {
            let t = target("GGX(roughness = 0.3)", loss, set.clone());
            assert_eq!(
                t.loss_of(parse_bsdf("GGX(roughness = 0.3)").unwrap().as_ref()),
                0.0
            );
            let other = t.loss_of(parse_bsdf("GGX(roughness = 0.4)").unwrap().as_ref());
            assert!(other > 0.0 && other.is_finite(), "{loss:?}: {other}");
        }
    }

    #[test]
    fn the_loss_does_not_depend_on_the_thread_count() {
        let t = target(
            "Aggregate(Lambertian(albedo = 0.2), GGX(roughness = 0.2))",
            LossKind::Log,
            DirectionSet::Stratified { n: 12, seed: 1 },
        );
        let m = parse_bsdf("GGX(roughness = 0.35)").unwrap();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| t.loss_of(m.as_ref()));
        let three = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap()
            .install(|| t.loss_of(m.as_ref()));
        assert_eq!(one.to_bits(), three.to_bits());
    }

    #[test]
    fn the_exact_gradient_of_every_loss_agrees_with_differences() {
        let set = DirectionSet::Stratified { n: 6, seed: 3 };
        let reference = "Aggregate(Lambertian(albedo = 0.2), GGX(roughness = 0.2, eta = 1.6))";
        let at = |rough: f64, eta: f64| {
            format!("Aggregate(Lambertian(albedo = 0.3), GGX(roughness = {rough}, eta = {eta}))")
        };
        for loss in [LossKind::L2, LossKind::Log, LossKind::Ngan, LossKind::E2] {
            let t = target(reference, loss, set.clone());
            let m = parse_bsdf(&at(0.3, 1.4)).unwrap();
            let d = Differentiable::new(m.as_ref()).unwrap();
            let (value, grad) = t.loss_and_gradient(&d).unwrap();
            assert_eq!(value.to_bits(), t.loss_of(m.as_ref()).to_bits(), "{loss:?}");
            let names = &d.inputs()[..d.parameter_count()];
            let k = names.iter().position(|n| n == "GGX.roughness").unwrap();
            let e = names.iter().position(|n| n == "GGX.eta").unwrap();
            let h = 1e-5;
            let diff = |a: &str, b: &str| {
                let f = |s: &str| t.loss_of(parse_bsdf(s).unwrap().as_ref());
                (f(a) - f(b)) / (2.0 * h)
            };
            let dk = diff(&at(0.3 + h, 1.4), &at(0.3 - h, 1.4));
            let de = diff(&at(0.3, 1.4 + h), &at(0.3, 1.4 - h));
            assert!(
                (grad[k] - dk).abs() <= 1e-5 * dk.abs(),
                "{loss:?}: {} vs {dk}",
                grad[k]
            );
            assert!(
                (grad[e] - de).abs() <= 1e-5 * de.abs(),
                "{loss:?}: {} vs {de}",
                grad[e]
            );
        }
    }

    #[test]
    fn a_reference_that_cannot_be_evaluated_is_an_error() {
        let set = DirectionSet::Stratified { n: 4, seed: 1 }.samples();
        let zero = parse_bsdf("Lambertian(albedo = 0)").unwrap();
        let e = Target::new(zero.as_ref(), set, LossKind::L2)
            .unwrap_err()
            .to_string();
        assert!(e.contains("zero at every direction pair"), "{e}");
    }
}
