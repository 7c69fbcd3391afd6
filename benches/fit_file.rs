//! Reading and appending to fit files of 10^4, 10^5 and 10^6 materials (the size of the
//! fitting databases the Dask and Ray batches produce). It prints the time per material of
//! `FitFile::parse` and of one append (`fitfile::write_entry`, which re-reads, checks and
//! atomically rewrites the file) at each size: a constant time per material across the three
//! sizes is linear cost; a quadratic reader shows a ratio of ~10 per step. It asserts
//! nothing (these machines are shared: read the ratios of one run).
//!
//! Run with `cargo bench --bench fit_file` (BENCH_MAX=n stops at n materials; default 10^6).

use bbm::fits::FitFile;
use bbm::tools::fit::fitfile::{write_entry, Entry};
use std::borrow::Cow;
use std::time::Instant;

fn text_of(n: usize) -> String {
    let mut s = String::from("# benchmark fit file\n");
    for i in 0..n {
        s += &format!(
            "material-{i} = Aggregate(Lambertian(albedo = [0.1, 0.2, 0.3]), GGX(albedo = [0.5, 0.5, 0.5], roughness = 0.{:03}))\n",
            1 + i % 998
        );
    }
    s
}

fn main() {
    let max: usize = std::env::var("BENCH_MAX")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1_000_000);
    let dir = tempfile::tempdir().expect("temporary directory");
    println!(
        "{:>9}  {:>12}  {:>14}  {:>12}  {:>14}",
        "materials", "parse (s)", "parse/mat (ns)", "append (s)", "append/mat (ns)"
    );
    let mut first: Option<(f64, f64)> = None;
    for n in [10_000usize, 100_000, 1_000_000]
        .into_iter()
        .filter(|&n| n <= max)
    {
        let text = text_of(n);
        let t = Instant::now();
        let f = FitFile::parse("bench.fit", Cow::Owned(text.clone()), false).expect("parses");
        let parse = t.elapsed().as_secs_f64();
        assert_eq!(f.entries().len(), n);
        drop(f);
        let path = dir.path().join(format!("bench-{n}.fit"));
        std::fs::write(&path, &text).expect("write the file");
        let entry = Entry {
            material: "appended".into(),
            bsdf: "Lambertian(albedo = [0.5, 0.5, 0.5])".into(),
            comment: Some("bench".into()),
        };
        let t = Instant::now();
        write_entry(&path, &entry, false).expect("append");
        let append = t.elapsed().as_secs_f64();
        let per = (parse / n as f64 * 1e9, append / n as f64 * 1e9);
        let (p0, a0) = *first.get_or_insert(per);
        println!(
            "{n:>9}  {parse:>12.4}  {:>14.1}  {append:>12.4}  {:>14.1}   (per material x{:.2} / x{:.2} of 10^4)",
            per.0,
            per.1,
            per.0 / p0,
            per.1 / a0
        );
    }
}
