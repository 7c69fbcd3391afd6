//! A model under watch: every value it gives a tool (eval, pdf, a sample's direction and pdf,
//! reflectance) is checked to be finite and not negative, and what is not is counted, with
//! the offending queries. The checks fail a model on it (the `values` criterion,
//! `check/values.rs`); renders and plots report the counts and `--strict` (Python:
//! `strict=True`) makes them an error.
//!
//! The counts are sums and the examples kept are the smallest under a fixed order of the
//! queries, so both are the same for any thread count as long as the same queries are asked.
//! A watcher that stops ([`Watched::stopping`]) answers every query after the first batch with
//! an invalid value with zeros (no sample) without asking the model: a check stops at the first
//! invalid batch (a model defined in Python is not called again), and the counts are then
//! those of the batches asked before the stop (with several threads, more than one may be).

use crate::bsdf::{Bsdf, BsdfSample, Component, MicrofacetLobeOf, TransportMode};
use crate::format::{fmt_g, fmt_vec3};
use crate::math::DVec3;
use crate::params::ParamValue;
use crate::spectrum::Spectrum;
use std::fmt;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

/// Offending queries kept for the report.
pub const EXAMPLES: usize = 3;

/// What kind of query gave a value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Query {
    Eval,
    Pdf,
    Sample,
    Reflectance,
}

impl Query {
    pub fn name(self) -> &'static str {
        match self {
            Query::Eval => "eval",
            Query::Pdf => "pdf",
            Query::Sample => "sample",
            Query::Reflectance => "reflectance",
        }
    }
}

/// One offending query: its inputs and the value it gave.
#[derive(Clone, Debug, PartialEq)]
pub struct Example {
    pub query: Query,
    /// `wi` of eval and pdf (none for sample and reflectance).
    pub wi: Option<DVec3>,
    pub wo: DVec3,
    /// The random numbers of a sample.
    pub u: Option<[f64; 2]>,
    /// The value in words, e.g. `[-0.1, 0.2, 0.2]` or `pdf NaN`.
    pub value: String,
}

impl Example {
    /// The fixed order in which examples are kept (by query, then the inputs' bits).
    fn key(&self) -> (Query, [u64; 8]) {
        let b = |v: f64| v.to_bits();
        let wi = self.wi.unwrap_or(DVec3::ZERO);
        let u = self.u.unwrap_or([0.0; 2]);
        let k = [
            b(self.wo.x),
            b(self.wo.y),
            b(self.wo.z),
            b(wi.x),
            b(wi.y),
            b(wi.z),
            b(u[0]),
            b(u[1]),
        ];
        (self.query, k)
    }

    /// The example in words: `eval(in = [..], out = [..]) = [..]`.
    pub fn text(&self) -> String {
        let args = match (self.wi, self.u) {
            (Some(wi), _) => format!("in = {}, out = {}", fmt_vec3(wi), fmt_vec3(self.wo)),
            (None, Some(u)) => format!(
                "out = {}, u = [{}, {}]",
                fmt_vec3(self.wo),
                fmt_g(u[0]),
                fmt_g(u[1])
            ),
            (None, None) => format!("out = {}", fmt_vec3(self.wo)),
        };
        format!("{}({args}) = {}", self.query.name(), self.value)
    }

    pub fn json(&self) -> serde_json::Value {
        let v = |d: DVec3| [d.x, d.y, d.z];
        serde_json::json!({
            "query": self.query.name(),
            "in": self.wi.map(v),
            "out": v(self.wo),
            "u": self.u,
            "value": self.value,
        })
    }
}

/// The counts of a watch.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    /// Values looked at (an RGB value counts once).
    pub values: u64,
    /// Values with a negative number (and no NaN or infinity).
    pub negative: u64,
    /// Values with a NaN or an infinity.
    pub non_finite: u64,
    /// The first offending queries in the fixed order, at most [`EXAMPLES`].
    pub examples: Vec<Example>,
    /// The watch stopped the run at an invalid batch.
    pub stopped: bool,
}

impl Tally {
    /// Every value was finite and not negative.
    pub fn clean(&self) -> bool {
        self.negative == 0 && self.non_finite == 0
    }

    /// `3 of 1000 values negative, 1 non-finite (first: eval(...) = ...)`.
    pub fn text(&self) -> String {
        let mut s = format!(
            "{} negative and {} non-finite of {} values",
            self.negative, self.non_finite, self.values
        );
        if !self.examples.is_empty() {
            let e: Vec<String> = self.examples.iter().map(Example::text).collect();
            s.push_str(&format!(" (at {})", e.join("; ")));
        }
        if self.stopped {
            s.push_str("; stopped at the first invalid batch");
        }
        s
    }

    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "values": self.values,
            "negative": self.negative,
            "non_finite": self.non_finite,
            "examples": self.examples.iter().map(Example::json).collect::<Vec<_>>(),
            "stopped": self.stopped,
        })
    }

    /// The error of a strict run (`--strict`, Python `strict=True`) that met invalid values.
    pub fn strict_error(&self, what: &str) -> crate::error::Error {
        crate::error::Error::Input(format!(
            "{what}: the BSDF gave {}; a strict run refuses negative and non-finite values",
            self.text()
        ))
    }

    /// The warning line of a run that met invalid values.
    pub fn warning(&self, what: &str) -> String {
        format!("warning: {what}: the BSDF gave {}", self.text())
    }
}

/// How a number, a spectrum or a sample fares.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Verdict {
    Fine,
    Negative,
    NonFinite,
}

fn verdict_of(v: &[f64]) -> Verdict {
    if v.iter().any(|x| !x.is_finite()) {
        Verdict::NonFinite
    } else if v.iter().any(|&x| x < 0.0) {
        Verdict::Negative
    } else {
        Verdict::Fine
    }
}

fn spectrum_text(s: Spectrum) -> String {
    format!("[{}, {}, {}]", fmt_g(s.0[0]), fmt_g(s.0[1]), fmt_g(s.0[2]))
}

/// A model whose values are checked (see the module's documentation).
pub struct Watched<'a> {
    inner: &'a dyn Bsdf,
    stop: bool,
    halted: AtomicBool,
    values: AtomicU64,
    negative: AtomicU64,
    non_finite: AtomicU64,
    examples: Mutex<Vec<Example>>,
}

impl<'a> Watched<'a> {
    /// Count only: every query goes to the model.
    pub fn counting(inner: &'a dyn Bsdf) -> Self {
        Watched {
            inner,
            stop: false,
            halted: AtomicBool::new(false),
            values: AtomicU64::new(0),
            negative: AtomicU64::new(0),
            non_finite: AtomicU64::new(0),
            examples: Mutex::new(vec![]),
        }
    }

    /// Count, and answer with zeros once a batch had an invalid value.
    pub fn stopping(inner: &'a dyn Bsdf) -> Self {
        Watched {
            stop: true,
            ..Watched::counting(inner)
        }
    }

    /// Whether the watch has stopped the run.
    pub fn halted(&self) -> bool {
        self.halted.load(Ordering::Acquire)
    }

    /// The counts so far.
    pub fn tally(&self) -> Tally {
        Tally {
            values: self.values.load(Ordering::Relaxed),
            negative: self.negative.load(Ordering::Relaxed),
            non_finite: self.non_finite.load(Ordering::Relaxed),
            examples: self
                .examples
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .clone(),
            stopped: self.halted(),
        }
    }

    /// Record one batch: `verdicts` yields each value's verdict and, for an offending one,
    /// the example it makes.
    fn record(&self, n: usize, bad: impl Iterator<Item = (Verdict, Example)>) {
        self.values.fetch_add(n as u64, Ordering::Relaxed);
        let (mut neg, mut nonfinite) = (0u64, 0u64);
        let mut found: Vec<Example> = vec![];
        for (v, e) in bad {
            match v {
                Verdict::Negative => neg += 1,
                Verdict::NonFinite => nonfinite += 1,
                Verdict::Fine => continue,
            }
            if found.len() < EXAMPLES || e.key() < found[EXAMPLES - 1].key() {
                found.push(e);
                found.sort_by_key(Example::key);
                found.truncate(EXAMPLES);
            }
        }
        if neg + nonfinite == 0 {
            return;
        }
        self.negative.fetch_add(neg, Ordering::Relaxed);
        self.non_finite.fetch_add(nonfinite, Ordering::Relaxed);
        let mut g = self.examples.lock().unwrap_or_else(|p| p.into_inner());
        g.extend(found);
        g.sort_by_key(Example::key);
        g.dedup_by(|a, b| a.key() == b.key());
        g.truncate(EXAMPLES);
        if self.stop {
            self.halted.store(true, Ordering::Release);
        }
    }

    fn record_pairs(&self, q: Query, wi: &[DVec3], wo: &[DVec3], out: &[Spectrum]) {
        let bad = out.iter().enumerate().filter_map(|(k, f)| {
            let v = verdict_of(&f.0);
            (v != Verdict::Fine).then(|| {
                let e = Example {
                    query: q,
                    wi: (q != Query::Reflectance).then(|| wi[k]),
                    wo: wo[k],
                    u: None,
                    value: spectrum_text(*f),
                };
                (v, e)
            })
        });
        self.record(out.len(), bad);
    }
}

impl Watched<'_> {
    fn record_pdfs(&self, wi: &[DVec3], wo: &[DVec3], out: &[f64]) {
        let bad = out.iter().enumerate().filter_map(|(k, &p)| {
            let v = verdict_of(&[p]);
            (v != Verdict::Fine).then(|| {
                let e = Example {
                    query: Query::Pdf,
                    wi: Some(wi[k]),
                    wo: wo[k],
                    u: None,
                    value: fmt_g(p),
                };
                (v, e)
            })
        });
        self.record(out.len(), bad);
    }

    fn record_samples(&self, wo: &[DVec3], u: &[[f64; 2]], out: &[Option<BsdfSample>]) {
        let bad = out.iter().enumerate().filter_map(|(k, s)| {
            let s = s.as_ref()?;
            let d = s.direction;
            let v = verdict_of(&[d.x.abs(), d.y.abs(), d.z.abs(), s.pdf]);
            (v != Verdict::Fine).then(|| {
                let e = Example {
                    query: Query::Sample,
                    wi: None,
                    wo: wo[k],
                    u: Some(u[k]),
                    value: format!("in {} with pdf {}", fmt_vec3(d), fmt_g(s.pdf)),
                };
                (v, e)
            })
        });
        self.record(out.len(), bad);
    }
}

impl fmt::Debug for Watched<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Watched({:?})", self.inner)
    }
}

impl Bsdf for Watched<'_> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.inner.param_values()
    }
    // The single queries stay single queries of the model (a tool's batching is its own).
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        if self.halted() {
            return Spectrum::ZERO;
        }
        let f = self.inner.eval(wi, wo, c, unit);
        self.record_pairs(Query::Eval, &[wi], &[wo], &[f]);
        f
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        if self.halted() {
            return None;
        }
        let s = self.inner.sample(wo, u, c, unit);
        self.record_samples(&[wo], &[u], &[s]);
        s
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> f64 {
        if self.halted() {
            return 0.0;
        }
        let p = self.inner.pdf(wi, wo, c, unit);
        self.record_pdfs(&[wi], &[wo], &[p]);
        p
    }
    fn reflectance(&self, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        if self.halted() {
            return Spectrum::ZERO;
        }
        let r = self.inner.reflectance(wo, c, unit);
        self.record_pairs(Query::Reflectance, &[wo], &[wo], &[r]);
        r
    }
    fn eval_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        unit: TransportMode,
        out: &mut [Spectrum],
    ) {
        if self.halted() {
            return out.fill(Spectrum::ZERO);
        }
        self.inner.eval_batch(wi, wo, c, unit, out);
        self.record_pairs(Query::Eval, wi, wo, out);
    }
    fn pdf_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        unit: TransportMode,
        out: &mut [f64],
    ) {
        if self.halted() {
            return out.fill(0.0);
        }
        self.inner.pdf_batch(wi, wo, c, unit, out);
        self.record_pdfs(wi, wo, out);
    }
    fn sample_batch(
        &self,
        wo: &[DVec3],
        u: &[[f64; 2]],
        c: Component,
        unit: TransportMode,
        out: &mut [Option<BsdfSample>],
    ) {
        if self.halted() {
            return out.fill(None);
        }
        self.inner.sample_batch(wo, u, c, unit, out);
        self.record_samples(wo, u, out);
    }
    fn reflectance_batch(
        &self,
        wo: &[DVec3],
        c: Component,
        unit: TransportMode,
        out: &mut [Spectrum],
    ) {
        if self.halted() {
            return out.fill(Spectrum::ZERO);
        }
        self.inner.reflectance_batch(wo, c, unit, out);
        self.record_pairs(Query::Reflectance, wo, wo, out);
    }
    fn interior_ior(&self) -> f64 {
        self.inner.interior_ior()
    }
    fn microfacet_lobe(&self) -> Option<&dyn MicrofacetLobeOf<f64>> {
        self.inner.microfacet_lobe()
    }
    fn children(&self) -> &[Box<dyn Bsdf>] {
        self.inner.children()
    }
    fn preferred_batch(&self) -> usize {
        self.inner.preferred_batch()
    }
    fn write_string(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.inner.write_string(f)
    }
}

/// Run `job` on `b` under a counting watch: its result and the counts.
pub fn counted<T>(b: &dyn Bsdf, job: impl FnOnce(&dyn Bsdf) -> T) -> (T, Tally) {
    let w = Watched::counting(b);
    let r = job(&w);
    (r, w.tally())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tools::check::defects::{Broken, Defect};

    fn lambertian() -> Box<dyn Bsdf> {
        crate::importer::parse_bsdf("Lambertian()").unwrap()
    }

    #[test]
    fn a_clean_model_counts_every_value_and_nothing_else() {
        let m = lambertian();
        let w = Watched::counting(m.as_ref());
        let wi = [DVec3::Z, DVec3::new(0.6, 0.0, 0.8), -DVec3::Z];
        let mut f = [Spectrum::ZERO; 3];
        w.eval_batch(&wi, &wi, Component::ALL, TransportMode::Radiance, &mut f);
        let t = w.tally();
        assert_eq!((t.values, t.negative, t.non_finite), (3, 0, 0));
        assert!(t.clean() && t.examples.is_empty());
    }

    #[test]
    fn negative_and_non_finite_values_are_counted_with_their_queries() {
        for (k, neg, nonfinite) in [(-1.0, 1, 0), (f64::NAN, 0, 1), (f64::INFINITY, 0, 1)] {
            let m = Broken::new(lambertian(), Defect::EvalScale(k));
            let w = Watched::counting(&m);
            let f = w.eval(DVec3::Z, DVec3::Z, Component::ALL, TransportMode::Radiance);
            assert!(
                !(f.0[0] >= 0.0 && f.0[0].is_finite()),
                "{f:?}: the value is kept"
            );
            let t = w.tally();
            assert_eq!((t.negative, t.non_finite), (neg, nonfinite), "{k}");
            assert!(
                t.text().contains("eval(in = [0, 0, 1], out = [0, 0, 1])"),
                "{}",
                t.text()
            );
            assert!(!t.stopped);
        }
    }

    #[test]
    fn a_stopping_watch_asks_nothing_after_an_invalid_batch() {
        let m = Broken::new(lambertian(), Defect::EvalScale(-1.0));
        let w = Watched::stopping(&m);
        fn q(w: &Watched) -> Spectrum {
            w.eval(DVec3::Z, DVec3::Z, Component::ALL, TransportMode::Radiance)
        }
        assert!(q(&w).0[0] < 0.0);
        assert_eq!(q(&w), Spectrum::ZERO);
        assert_eq!(
            w.pdf(DVec3::Z, DVec3::Z, Component::ALL, TransportMode::Radiance),
            0.0
        );
        let t = w.tally();
        assert!(t.stopped && t.values == 1 && t.negative == 1, "{t:?}");
    }

    #[test]
    fn examples_are_the_first_in_a_fixed_order() {
        let m = Broken::new(lambertian(), Defect::EvalScale(-1.0));
        let dirs: Vec<DVec3> = (0..10)
            .map(|k| DVec3::new(0.0, 0.1 * k as f64, 1.0).normalize())
            .collect();
        let (a, b) = (Watched::counting(&m), Watched::counting(&m));
        let mut f = vec![Spectrum::ZERO; 5];
        let rev: Vec<DVec3> = dirs.iter().rev().copied().collect();
        for chunk in dirs.chunks(5) {
            a.eval_batch(
                chunk,
                chunk,
                Component::ALL,
                TransportMode::Radiance,
                &mut f,
            );
        }
        for chunk in rev.chunks(5) {
            b.eval_batch(
                chunk,
                chunk,
                Component::ALL,
                TransportMode::Radiance,
                &mut f,
            );
        }
        assert_eq!(a.tally(), b.tally());
        assert_eq!(a.tally().examples.len(), EXAMPLES);
    }
}
