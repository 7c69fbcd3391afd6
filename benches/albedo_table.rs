//! The build of EnergyCompensated's albedo table (built once per process and NDF family):
//! the cost of one build, best and median of three after a warm-up.
//!
//! Run with `cargo bench --bench albedo_table`. (The tools' jobs are timed side by side with
//! the C++ BBM in `benches/vs_bbm.rs`.)

use std::time::{Duration, Instant};

fn main() {
    let build = || std::hint::black_box(bbm::models::albedotable::build_uncached_ggx_table());
    build();
    let mut t: Vec<Duration> = (0..3)
        .map(|_| {
            let s = Instant::now();
            build();
            s.elapsed()
        })
        .collect();
    t.sort();
    println!(
        "albedo table GGX/uncorrelated {}x{}: best {:.4} s, median {:.4} s",
        bbm::models::albedotable::ALPHAS,
        bbm::models::albedotable::MUS,
        t[0].as_secs_f64(),
        t[1].as_secs_f64()
    );
}
