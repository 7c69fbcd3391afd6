//! `bbm::math::exp4` (within 2 ulp) and `exp4_deg9` (within 1e-11, the He series' terms)
//! against `f64::exp` on the same arguments, alternating, best of 7 rounds: the ratio is what
//! matters (the machines are noisy). Run with `cargo bench --bench exp4`.

use std::hint::black_box;
use std::time::Instant;

const N: usize = 1 << 16;

/// The AVX2 exponential inlined into a loop compiled for AVX2, as the He series uses it (a
/// call per four values from code without AVX2 would measure the call, not the function).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn avx2_loop(xs: &[f64], out: &mut [f64], deg9: bool) {
    use bbm::math::exp4::avx2;
    for (o, x) in out.chunks_exact_mut(4).zip(xs.chunks_exact(4)) {
        let x = [x[0], x[1], x[2], x[3]];
        // SAFETY: this function only runs where AVX2 is available.
        let y = unsafe {
            if deg9 {
                avx2::exp4_deg9(x)
            } else {
                avx2::exp4(x)
            }
        };
        o.copy_from_slice(&y);
    }
}

fn main() {
    let xs: Vec<f64> = (0..N)
        .map(|i| (i as f64 / N as f64) * 40.0 - 30.0)
        .collect();
    let mut out = vec![0.0; N];
    let mut best = [f64::INFINITY; 4];
    for _ in 0..7 {
        let t = Instant::now();
        for _ in 0..20 {
            for (o, &x) in out.iter_mut().zip(black_box(&xs)) {
                *o = x.exp();
            }
            black_box(&out);
        }
        best[0] = best[0].min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        for _ in 0..20 {
            for (o, x) in out.chunks_exact_mut(4).zip(black_box(&xs).chunks_exact(4)) {
                o.copy_from_slice(&bbm::math::exp4::exp4([x[0], x[1], x[2], x[3]]));
            }
            black_box(&out);
        }
        best[1] = best[1].min(t.elapsed().as_secs_f64());
        #[cfg(target_arch = "x86_64")]
        if bbm::math::exp4::has_avx2() {
            for (k, deg9) in [(2, false), (3, true)] {
                let t = Instant::now();
                for _ in 0..20 {
                    // SAFETY: the processor has AVX2 (checked above).
                    unsafe { avx2_loop(black_box(&xs), &mut out, deg9) };
                    black_box(&out);
                }
                best[k] = best[k].min(t.elapsed().as_secs_f64());
            }
        }
    }
    let per = |t: f64| t / (20 * N) as f64 * 1e9;
    println!("f64::exp        {:.2} ns/value", per(best[0]));
    println!(
        "exp4 (SSE2)     {:.2} ns/value  ({:.2}x)",
        per(best[1]),
        best[0] / best[1]
    );
    if best[2].is_finite() {
        println!(
            "exp4 (AVX2)     {:.2} ns/value  ({:.2}x)",
            per(best[2]),
            best[0] / best[2]
        );
        println!(
            "exp4_deg9 (AVX2) {:.2} ns/value  ({:.2}x)",
            per(best[3]),
            best[0] / best[3]
        );
    }
}
