//! Timing of the two workloads the C++ BBM is measured on (issue 2): a 1024 x 1024
//! CookTorrance sphere (BBM: about 0.16 s on this 2-core machine class) and
//! `plot=sample samples=16` of GGX at 512 x 256 (BBM: about 0.73 s); and the build of
//! EnergyCompensated's albedo table (once per process and NDF family).
//!
//! Run with `cargo bench --bench tools` (add `-- --threads N` to fix the pool size).
//! Models that are not registered on this build fall back to GGX, and the report says so.

use bbm::tools::plot::{plot, PlotKind, PlotOptions};
use bbm::tools::progress::Progress;
use bbm::tools::render::{render_sphere, RenderOptions};
use std::time::{Duration, Instant};

fn load(preferred: &str, fallback: &str) -> (String, Box<dyn bbm::Bsdf>) {
    match bbm::parse_bsdf(preferred) {
        Ok(b) => (preferred.to_string(), b),
        Err(_) => (
            format!("{fallback} (fallback: {preferred} is not registered)"),
            bbm::parse_bsdf(fallback).expect("fallback model"),
        ),
    }
}

/// Best and median of `runs` timings after one warm-up run.
fn time(runs: usize, mut f: impl FnMut()) -> (Duration, Duration) {
    f();
    let mut t: Vec<Duration> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed()
        })
        .collect();
    t.sort();
    (t[0], t[runs / 2])
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let threads = args
        .iter()
        .position(|a| a == "--threads")
        .and_then(|i| args.get(i + 1))
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let runs = 7;
    pool.install(|| {
        println!("threads: {}", rayon::current_num_threads());

        let (name, b) = load("CookTorrance(roughness = 0.2)", "GGX(roughness = 0.2)");
        let opts = RenderOptions {
            width: 1024,
            height: 1024,
            ..RenderOptions::default()
        };
        let (best, median) = time(runs, || {
            std::hint::black_box(render_sphere(b.as_ref(), &opts, &Progress::hidden()));
        });
        println!(
            "render-sphere 1024x1024 {name}: best {:.4} s, median {:.4} s (BBM 0.16 s)",
            best.as_secs_f64(),
            median.as_secs_f64()
        );

        let (name, b) = load("GGX()", "GGX()");
        let mut o = PlotOptions::new(PlotKind::Sample);
        o.samples = 16;
        let (best, median) = time(runs, || {
            std::hint::black_box(plot(b.as_ref(), &o, &Progress::hidden()));
        });
        println!(
            "plot sample samples=16 512x256 {name}: best {:.4} s, median {:.4} s (BBM 0.73 s)",
            best.as_secs_f64(),
            median.as_secs_f64()
        );

        // The albedo table of EnergyCompensated (built once per NDF and masking family and
        // cached for the process): the cost of one build, beside the sphere above.
        let (best, median) = time(3, || {
            std::hint::black_box(bbm::models::albedotable::build_uncached_ggx_table());
        });
        println!(
            "albedo table GGX/uncorrelated {}x{}: best {:.4} s, median {:.4} s",
            bbm::models::albedotable::ALPHAS,
            bbm::models::albedotable::MUS,
            best.as_secs_f64(),
            median.as_secs_f64()
        );
    });
}
