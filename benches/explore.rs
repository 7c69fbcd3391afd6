//! `bbm explore`'s endpoints timed over the loopback address, as the page drives them: a
//! 256 × 256 directional sphere plus a polar plot (the answer to a slider move) of an
//! analytic model (target 50 ms) and of He (200 ms), and the first environment-lit image
//! (150 ms). Each request is new (the roughness changes), so nothing is cached.
//!
//! `cargo bench --bench explore` (BENCH_RUNS=N for more or fewer runs, default 20).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::time::Instant;

fn get(port: u16, target: &str) -> u16 {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    let req =
        format!("GET {target} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n");
    s.write_all(req.as_bytes()).unwrap();
    let mut out = Vec::new();
    s.read_to_end(&mut out).unwrap();
    String::from_utf8_lossy(&out[..12.min(out.len())])
        .split_whitespace()
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0)
}

/// (name, target, the request targets of run k).
type Case = (&'static str, &'static str, fn(usize) -> Vec<String>);

fn main() {
    let runs: usize = std::env::var("BENCH_RUNS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(20);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_bbm"))
        .args(["explore", "--no-browser", "-q"])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let rest = line
        .trim()
        .strip_prefix("http://127.0.0.1:")
        .unwrap()
        .to_string();
    let (port, token) = rest.split_once("/?token=").unwrap();
    let port: u16 = port.parse().unwrap();
    let cases: [Case; 3] = [
        ("GGX sphere 256² + polar", "50 ms", |k| {
            let s = format!("GGX(roughness%3D{:.4})", 0.1 + 0.001 * k as f64);
            vec![
                format!("/api/sphere?s={s}&size=256"),
                format!("/api/polar?s={s}&theta=45"),
            ]
        }),
        ("He sphere 256² + polar", "200 ms", |k| {
            let s = format!("He(roughness%3D{:.4})", 0.5 + 0.001 * k as f64);
            vec![
                format!("/api/sphere?s={s}&size=256"),
                format!("/api/polar?s={s}&theta=45"),
            ]
        }),
        ("first env image 256² (sky, 4 spp)", "150 ms", |k| {
            let s = format!("GGX(roughness%3D{:.4})", 0.2 + 0.001 * k as f64);
            vec![format!("/api/env?s={s}&size=256&map=1&pass=0")]
        }),
    ];
    println!("| endpoint | target | best | median |");
    println!("|---|---|---|---|");
    for (name, target, targets) in cases {
        let mut times = Vec::new();
        for k in 0..runs {
            let t = Instant::now();
            for q in targets(k) {
                let status = get(port, &format!("{q}&token={token}"));
                assert_eq!(status, 200, "{q}");
            }
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(|a, b| a.total_cmp(b));
        println!(
            "| {name} | {target} | {:.1} ms | {:.1} ms |",
            times[0],
            times[times.len() / 2]
        );
    }
    let _ = child.kill();
    let _ = child.wait();
}
