//! Every tool asks a model for whole batches (`eval_batch`, `pdf_batch`, `sample_batch`,
//! `reflectance_batch`), a fixed work unit at a time, never one query at a time: a model with
//! a high price per call (a Python BSDF, ~50-200 µs a call) must cost a few hundred calls per
//! check. A wrapper counts the calls; any single query fails the test, and so does a count
//! above the budget (which a per-sample loop would exceed by orders of magnitude).

use bbm::bsdf::{Bsdf, BsdfSample, Component, TransportMode};
use bbm::math::DVec3;
use bbm::params::ParamValue;
use bbm::tools::check::{run_check, AllOptions, CHECKS};
use bbm::tools::progress::Progress;
use bbm::Spectrum;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

/// A model that forwards to another and counts what it is asked.
#[derive(Debug)]
struct Counting {
    inner: Box<dyn Bsdf>,
    single: AtomicUsize,
    batches: AtomicUsize,
    queries: AtomicUsize,
}

impl Counting {
    fn new(s: &str) -> Counting {
        Counting {
            inner: bbm::parse_bsdf(s).unwrap(),
            single: AtomicUsize::new(0),
            batches: AtomicUsize::new(0),
            queries: AtomicUsize::new(0),
        }
    }
    fn batch(&self, n: usize) {
        self.batches.fetch_add(1, Relaxed);
        self.queries.fetch_add(n, Relaxed);
    }
    /// (batch calls, queries) since the last take; panics on any single query.
    fn take(&self, what: &str) -> (usize, usize) {
        assert_eq!(
            self.single.swap(0, Relaxed),
            0,
            "{what} made single queries"
        );
        (self.batches.swap(0, Relaxed), self.queries.swap(0, Relaxed))
    }
}

impl Bsdf for Counting {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    /// As a Python-defined model asks: the budgets below are for models whose calls cost.
    fn preferred_batch(&self) -> usize {
        1 << 16
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.inner.param_values()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> Spectrum {
        self.single.fetch_add(1, Relaxed);
        self.inner.eval(wi, wo, c, u)
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        self.single.fetch_add(1, Relaxed);
        self.inner.sample(wo, u, c, unit)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, u: TransportMode) -> f64 {
        self.single.fetch_add(1, Relaxed);
        self.inner.pdf(wi, wo, c, u)
    }
    fn reflectance(&self, wo: DVec3, c: Component, u: TransportMode) -> Spectrum {
        self.single.fetch_add(1, Relaxed);
        self.inner.reflectance(wo, c, u)
    }
    fn eval_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [Spectrum],
    ) {
        self.batch(wi.len());
        self.inner.eval_batch(wi, wo, c, u, out)
    }
    fn pdf_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [f64],
    ) {
        self.batch(wi.len());
        self.inner.pdf_batch(wi, wo, c, u, out)
    }
    fn sample_batch(
        &self,
        wo: &[DVec3],
        u: &[[f64; 2]],
        c: Component,
        unit: TransportMode,
        out: &mut [Option<BsdfSample>],
    ) {
        self.batch(wo.len());
        self.inner.sample_batch(wo, u, c, unit, out)
    }
    fn reflectance_batch(
        &self,
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [Spectrum],
    ) {
        self.batch(wo.len());
        self.inner.reflectance_batch(wo, c, u, out)
    }
}

/// Batch calls each check may make at its defaults (the sample check: one sample batch per
/// 16,384 samples of each trial, and the cubature's rounds over every bin of every trial at
/// once, 131,072 points a call). A per-sample loop would make millions.
fn budget(check: &str) -> usize {
    match check {
        "sample" => 250,
        "pdfInt" => 350,
        _ => 150,
    }
}

#[test]
fn checks_make_few_large_batch_calls() {
    let m = Counting::new("GGX()");
    let mut total = 0;
    for check in CHECKS {
        let o = AllOptions::default().for_all();
        let r = run_check(check, &m, &o).unwrap();
        let (calls, queries) = m.take(check);
        println!(
            "{check:<12} {calls:>4} batch calls, {queries:>9} queries, {}",
            r.summary
        );
        assert!(calls <= budget(check), "{check}: {calls} batch calls");
        assert!(queries >= 100_000, "{check}: only {queries} queries");
        total += calls;
    }
    println!("check all: {total} batch calls");
}

#[test]
fn a_confirmation_run_costs_a_few_calls_more() {
    // A suspect trial (the defect makes every trial fail) is re-sampled in one more batch per
    // work unit, not per sample.
    let m = Counting {
        inner: Box::new(bbm::tools::check::defects::Broken::new(
            bbm::parse_bsdf("GGX()").unwrap(),
            bbm::tools::check::defects::Defect::SampleFrom(
                bbm::parse_bsdf("GGX(roughness = 0.105)").unwrap(),
            ),
        )),
        single: AtomicUsize::new(0),
        batches: AtomicUsize::new(0),
        queries: AtomicUsize::new(0),
    };
    let r = run_check("sample", &m, &AllOptions::default()).unwrap();
    assert!(r.failed());
    let calls = m.batches.load(Relaxed);
    println!("sample with every trial confirmed: {calls} batch calls");
    assert!(calls <= budget("sample") + 80, "{calls}");
}

#[test]
fn render_plot_and_eval_make_few_large_batch_calls() {
    use bbm::tools::plot::{plot, PlotKind, PlotOptions};
    use bbm::tools::render::{render_sphere, RenderOptions};
    let m = Counting::new("GGX(roughness = 0.3)");
    let opts = RenderOptions {
        width: 1024,
        height: 1024,
        light: DVec3::new(0.3, 0.2, 1.0).normalize(),
    };
    render_sphere(&m, &opts, &Progress::hidden());
    let (calls, queries) = m.take("render-sphere");
    println!("render-sphere 1024 x 1024: {calls} calls, {queries} queries");
    assert!(calls <= 32 && queries <= 1024 * 1024, "{calls}");
    for (kind, samples, max) in [
        (PlotKind::Eval, 16, 32),
        (PlotKind::Pdf, 16, 32),
        (PlotKind::Sample, 16, 64),
    ] {
        let mut o = PlotOptions::new(kind);
        o.samples = samples;
        plot(&m, &o, &Progress::hidden());
        let (calls, queries) = m.take(kind.name());
        println!(
            "plot {} samples={samples}: {calls} calls, {queries} queries",
            kind.name()
        );
        assert!(calls <= max, "{}: {calls}", kind.name());
    }
    let input: String = (0..50_000)
        .map(|k| {
            format!(
                "0 0 1 {} 0 {}\n",
                (k as f64 * 1e-5).sin(),
                (k as f64 * 1e-5).cos()
            )
        })
        .collect();
    let mut out = Vec::new();
    bbm::tools::eval::eval_stream(
        &m,
        None,
        TransportMode::Radiance,
        Component::ALL,
        input.as_bytes(),
        &mut out,
    )
    .unwrap();
    let (calls, queries) = m.take("eval");
    println!("eval 50000 lines: {calls} calls, {queries} queries");
    assert!(calls <= 3 * 8 && queries == 3 * 50_000, "{calls} {queries}");
}
