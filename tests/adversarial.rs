//! Adversarial inputs, one or more per class of issue 8, through the real binary: each run
//! under a 4 GB address-space limit (`ulimit -v`) and a time limit, in a directory holding a
//! precious file that a failed run must leave as it was, and no other file behind.
//!
//! Every run must end by itself with a clear error (exit 2) or a success: no panic (exit
//! 101), no abort or stack overflow (a signal), no runaway memory or time, a bounded message
//! on stderr and nothing left in its directory.
#![cfg(unix)]

#[path = "cli_support/mod.rs"]
mod support;

use std::io::{Read, Write};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use support::BBM;

/// The address-space limit of every run, in KiB (4 GB).
const ADDRESS_SPACE_KIB: u64 = 4 << 20;
/// The time limit of one run.
const TIME_LIMIT: Duration = Duration::from_secs(60);
/// Longest stderr a failed run may print.
const MAX_MESSAGE: usize = 8 * 1024;
const PRECIOUS: &[u8] = b"precious: a failed run must not touch this file\n";

/// A run of bbm under the limits, in its own directory with a precious file `out.pfm`.
struct Run {
    dir: tempfile::TempDir,
    cmd: Command,
    stdin: Vec<u8>,
}

/// How a run ended (its directory lives as long as the outcome).
struct Outcome {
    dir: tempfile::TempDir,
    code: Option<i32>,
    signal: Option<i32>,
    stdout: Vec<u8>,
    stderr: String,
    elapsed: Duration,
    left: Vec<String>,
    precious_intact: bool,
    what: String,
}

fn bbm(args: &[&str]) -> Run {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("out.pfm"), PRECIOUS).unwrap();
    let mut cmd = Command::new("sh");
    cmd.arg("-c")
        .arg(format!(
            "ulimit -v {ADDRESS_SPACE_KIB} && exec \"$0\" \"$@\""
        ))
        .arg(BBM)
        .args(args)
        .current_dir(dir.path())
        .env_remove("BBM_DEFAULT_BSDF_IMPORTER")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    Run {
        dir,
        cmd,
        stdin: vec![],
    }
}

impl Run {
    fn stdin(mut self, input: impl Into<Vec<u8>>) -> Self {
        self.stdin = input.into();
        self
    }
    fn stdout_to(mut self, path: &str) -> Self {
        self.cmd.stdout(std::fs::File::create(path).unwrap());
        self
    }
    fn stderr_to(mut self, path: &str) -> Self {
        self.cmd.stderr(std::fs::File::create(path).unwrap());
        self
    }
    fn stdin_from(mut self, path: &str) -> Self {
        self.cmd.stdin(std::fs::File::open(path).unwrap());
        self
    }
    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    fn start(&mut self) -> Child {
        let mut child = self.cmd.spawn().expect("spawn");
        if let Some(mut input) = child.stdin.take() {
            let data = std::mem::take(&mut self.stdin);
            // The reader may stop early (an error on its first line): ignore a broken pipe.
            std::thread::spawn(move || {
                let _ = input.write_all(&data);
            });
        }
        child
    }

    fn run(mut self) -> Outcome {
        let what = format!("{:?}", self.cmd);
        let start = Instant::now();
        let mut child = self.start();
        let mut out = child.stdout.take();
        let mut err = child.stderr.take();
        let reader = std::thread::spawn(move || {
            let mut o = vec![];
            let mut e = vec![];
            if let Some(s) = out.as_mut() {
                let _ = s.read_to_end(&mut o);
            }
            if let Some(s) = err.as_mut() {
                let _ = s.take(1 << 20).read_to_end(&mut e);
            }
            (o, e)
        });
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if start.elapsed() > TIME_LIMIT {
                let _ = child.kill();
                panic!("{what}: still running after {TIME_LIMIT:?}");
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        let elapsed = start.elapsed();
        let (stdout, stderr) = reader.join().unwrap();
        self.finish(status, stdout, stderr, elapsed, what)
    }

    fn finish(
        self,
        status: std::process::ExitStatus,
        stdout: Vec<u8>,
        stderr: Vec<u8>,
        elapsed: Duration,
        what: String,
    ) -> Outcome {
        let left = listing(self.dir.path())
            .into_iter()
            .filter(|n| n != "out.pfm" && !n.starts_with("input"))
            .collect();
        let precious_intact = std::fs::read(self.path("out.pfm")).ok().as_deref() == Some(PRECIOUS);
        Outcome {
            dir: self.dir,
            code: status.code(),
            signal: status.signal(),
            stdout,
            stderr: String::from_utf8_lossy(&stderr).into_owned(),
            elapsed,
            left,
            precious_intact,
            what,
        }
    }
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

impl Outcome {
    /// A clean refusal: exit 2, a short message containing `needle`, nothing touched.
    fn refused(&self, needle: &str) -> &Self {
        assert_eq!(
            (self.code, self.signal),
            (Some(2), None),
            "{}\nstderr: {}",
            self.what,
            clip(&self.stderr)
        );
        assert!(
            self.stderr.contains(needle),
            "{}: stderr lacks `{needle}`:\n{}",
            self.what,
            clip(&self.stderr)
        );
        self.tidy()
    }
    /// No message longer than [`MAX_MESSAGE`], the precious file intact, nothing left behind.
    fn tidy(&self) -> &Self {
        assert!(
            self.stderr.len() <= MAX_MESSAGE,
            "{}: {} bytes on stderr:\n{}",
            self.what,
            self.stderr.len(),
            clip(&self.stderr)
        );
        assert!(
            self.precious_intact,
            "{}: the precious file changed",
            self.what
        );
        assert!(
            self.left.is_empty(),
            "{}: left behind {:?}",
            self.what,
            self.left
        );
        self
    }
    fn succeeded(&self) -> &Self {
        assert_eq!(
            (self.code, self.signal),
            (Some(0), None),
            "{}\nstderr: {}",
            self.what,
            clip(&self.stderr)
        );
        self
    }
    fn quick(&self, limit: Duration) -> &Self {
        assert!(
            self.elapsed < limit,
            "{}: took {:?}",
            self.what,
            self.elapsed
        );
        self
    }
}

fn clip(s: &str) -> String {
    s.chars().take(2000).collect()
}

fn nested(open: &str, inner: &str, close: &str, n: usize) -> String {
    format!("{}{inner}{}", open.repeat(n), close.repeat(n))
}

const PAIR: &str = "0 0 1 0.6 0 0.8\n";

// 1. Crashes.

#[test]
fn deep_nesting_is_refused_at_parse_time() {
    let agg = nested("Aggregate(", "Lambertian()", ")", 1500);
    bbm(&["eval", &agg])
        .stdin(PAIR)
        .run()
        .refused("nests more than 100 levels");
    let lists = format!("Lambertian({})", nested("[", "0.5", "]", 5000));
    bbm(&["eval", &lists])
        .stdin(PAIR)
        .run()
        .refused("nests more than 100 levels");
    let json = nested(
        r#"{"model": "Aggregate", "models": ["#,
        r#"{"model": "Lambertian"}"#,
        "]}",
        2000,
    );
    let o = bbm(&["--importer", "json", "eval", &json])
        .stdin(PAIR)
        .run();
    o.refused("nests more than 100 levels");
    // Through a file too, and the render and plot tools.
    let r = bbm(&["render-sphere", "--bsdf", "@input.bsdf", "-o", "out.pfm"]);
    std::fs::write(r.path("input.bsdf"), &agg).unwrap();
    r.run().refused("nests more than 100 levels");
    // Just below the limit works and is fast (composite models cost linear time).
    let ok = nested("Aggregate(", "Lambertian()", ")", 48);
    let o = bbm(&["eval", &ok]).stdin(PAIR.repeat(100)).run();
    o.succeeded().quick(Duration::from_secs(20));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 100);
}

#[test]
fn a_full_stdout_is_an_error_and_a_full_stderr_is_ignored() {
    for args in [
        &["list"][..],
        &["check", "pdf", "Lambertian()", "--samples", "1000"],
        &["eval", "Lambertian()"],
        &["--help"],
    ] {
        let o = bbm(args).stdin(PAIR).stdout_to("/dev/full").run();
        o.refused("standard output");
    }
    // A successful render with stderr on a full device succeeds, and writes its image.
    let r = bbm(&[
        "render-sphere",
        "--bsdf",
        "GGX()",
        "-o",
        "new.png",
        "--width",
        "32",
        "--height",
        "32",
    ]);
    let o = r.stderr_to("/dev/full").run();
    o.succeeded();
    let image = o.dir.path().join("new.png");
    assert!(std::fs::metadata(&image).is_ok_and(|m| m.len() > 0));
}

#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    let mut r = bbm(&["eval", "Lambertian()"]).stdin(PAIR.repeat(200_000));
    let start = Instant::now();
    let mut child = r.start();
    drop(child.stdout.take()); // the reader goes away at once
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(0), "{err}");
    assert!(err.is_empty(), "{err}");
    assert!(start.elapsed() < TIME_LIMIT);
}

// 2. Memory proportional to a user's number.

#[test]
fn memory_beyond_the_limit_is_refused_with_the_amount() {
    // 2^28 pixels (the pixel cap) of f64 RGB need 6.4 GB, beyond the 4 GB limit.
    let o = bbm(&[
        "render-sphere",
        "--bsdf",
        "Lambertian()",
        "-o",
        "out.pfm",
        "--width",
        "16384",
        "--height",
        "16384",
    ])
    .run();
    o.refused("needs about").quick(Duration::from_secs(10));
    assert!(o.stderr.contains("GB"), "{}", o.stderr);
    let o = bbm(&[
        "plot", "--plot", "sample", "--bsdf", "GGX()", "-o", "out.pfm", "--width", "16384",
        "--height", "16384",
    ])
    .run();
    o.refused("needs about");
    // An endless line on stdin is cut at the line bound.
    let o = bbm(&["eval", "GGX()"]).stdin_from("/dev/zero").run();
    o.refused("input line 1: longer than 4096 bytes")
        .quick(Duration::from_secs(10));
}

#[test]
fn a_large_sample_plot_fits_the_address_space_or_is_refused() {
    // 8192 x 4096 pixels: 268 MB per sample-count histogram. Rayon's free splitting made one
    // histogram per stolen piece, beyond the estimate, and the run aborted with "memory
    // allocation of 268435456 bytes failed" under the 4 GB limit. With 4 workers it fits;
    // with 64 the estimate refuses it.
    let args = |threads: &'static str| {
        [
            "--threads",
            threads,
            "-q",
            "plot",
            "--plot",
            "sample",
            "--bsdf",
            "GGX()",
            "-o",
            "out.pfm",
            "--width",
            "8192",
            "--height",
            "4096",
            "--samples",
            "1",
        ]
    };
    let o = bbm(&args("4")).run();
    o.succeeded();
    let o = bbm(&args("64")).run();
    o.refused("needs about");
}

// 3. Runaway time.

#[test]
fn absurd_counts_are_refused_before_any_work() {
    bbm(&["--threads", "1000000000000", "eval", "GGX()"])
        .stdin(PAIR)
        .run()
        .refused("--threads");
    for kind in ["eval", "pdf", "sample"] {
        let o = bbm(&[
            "plot",
            "--plot",
            kind,
            "--bsdf",
            "GGX()",
            "-o",
            "out.pfm",
            "--samples",
            "18446744073709551615",
        ])
        .run();
        o.refused("BSDF queries").quick(Duration::from_secs(10));
    }
}

#[test]
fn outputs_are_checked_before_the_work() {
    // Minutes of plotting, then a missing directory: refused at once instead.
    let heavy = ["--samples", "100000", "--width", "512", "--height", "256"];
    for out in ["no/such/dir/p.pfm", "out.jpg", "."] {
        let mut args = vec!["plot", "--plot", "pdf", "--bsdf", "GGX()", "-o", out];
        args.extend(heavy);
        let o = bbm(&args).run();
        assert_eq!(o.code, Some(2), "{out}: {}", o.stderr);
        o.tidy().quick(Duration::from_secs(10));
    }
    let o = bbm(&[
        "render-sphere",
        "--bsdf",
        "GGX()",
        "-o",
        "/dev/null.d/x.png",
    ])
    .run();
    o.refused("does not exist");
    let o = bbm(&["check", "sample", "GGX()", "--plot", "no/dir/c.png"]).run();
    o.refused("does not exist").quick(Duration::from_secs(10));
}

#[test]
fn sampling_a_nested_aggregate_costs_linear_time() {
    // 99 levels of nesting (the limit) around one Lambertian: every draw walks the tree once.
    let chain = nested("Aggregate(", "Lambertian()", ")", 99);
    let o = bbm(&[
        "plot",
        "--plot",
        "sample",
        "--bsdf",
        &chain,
        "-o",
        "s.pfm",
        "--width",
        "64",
        "--height",
        "32",
        "--samples",
        "8",
        "-q",
    ])
    .run();
    o.succeeded().quick(Duration::from_secs(30));
}

// 4. Files left behind.

#[test]
fn a_signal_during_the_write_leaves_no_temporary_file() {
    for signal in ["TERM", "INT", "HUP"] {
        let mut caught = false;
        for size in ["2500", "3500", "4500"] {
            let mut r = bbm(&[
                "render-sphere",
                "--bsdf",
                "Lambertian()",
                "-o",
                "out.pfm",
                "--width",
                size,
                "--height",
                size,
                "-q",
            ]);
            let dir = r.dir.path().to_path_buf();
            let mut child = r.start();
            // Wait for the temporary file, then signal.
            let start = Instant::now();
            let mut seen = false;
            while child.try_wait().unwrap().is_none() && start.elapsed() < TIME_LIMIT {
                if listing(&dir).iter().any(|n| n.contains(".bbm-")) {
                    seen = true;
                    Command::new("kill")
                        .args([format!("-{signal}"), child.id().to_string()])
                        .status()
                        .unwrap();
                    break;
                }
                std::thread::sleep(Duration::from_micros(200));
            }
            let status = child.wait().unwrap();
            let o = r.finish(
                status,
                vec![],
                vec![],
                start.elapsed(),
                format!("SIG{signal} at {size}"),
            );
            if !seen {
                // The write was over before we saw it: a larger image.
                o.succeeded();
                continue;
            }
            if o.signal.is_some() {
                assert_eq!(o.left, Vec::<String>::new(), "SIG{signal}: left behind");
                assert!(o.precious_intact, "SIG{signal}: destination changed");
            } else {
                // The rename won the race: the image is complete and nothing is left.
                assert_eq!(o.left, Vec::<String>::new());
            }
            caught = true;
            break;
        }
        assert!(
            caught,
            "SIG{signal}: never caught a render while it was writing"
        );
    }
}

#[test]
fn install_links_creates_nothing_when_a_name_is_taken() {
    let r = bbm(&["install-links", "bin"]);
    std::fs::create_dir(r.path("bin")).unwrap();
    std::fs::write(r.path("bin/plotBsdf"), b"mine").unwrap();
    let o = r.run();
    assert_eq!(o.code, Some(2), "{}", o.stderr);
    assert!(
        o.stderr.contains("plotBsdf") && o.stderr.contains("nothing was created"),
        "{}",
        o.stderr
    );
    assert_eq!(listing(&o.dir.path().join("bin")), ["plotBsdf"]);
}

#[test]
fn a_long_valid_file_name_works() {
    let name = format!("{}.pfm", "n".repeat(250));
    let r = bbm(&[
        "render-sphere",
        "--bsdf",
        "Lambertian()",
        "-o",
        &name,
        "--width",
        "8",
        "--height",
        "8",
    ]);
    let o = r.run();
    o.succeeded();
    assert!(o.dir.path().join(&name).exists());
}

// 5. Messages.

#[test]
fn messages_quote_a_window_and_escape_what_cannot_be_seen() {
    // A 10 MB description with an error at its end.
    let mut r = bbm(&["eval", "@input.bsdf"]);
    let mut big = format!("Aggregate({}", "Lambertian(), ".repeat(700_000));
    big.push_str("Lambertian(oops = 1))");
    std::fs::write(r.path("input.bsdf"), &big).unwrap();
    r.stdin = PAIR.into();
    r.run().refused("unknown parameter `oops`");
    // A 100,000-character model name.
    let name = format!("{}()", "G".repeat(100_000));
    bbm(&["eval", &name])
        .stdin(PAIR)
        .run()
        .refused("unknown model");
    // Invisible characters, escaped and named.
    let o = bbm(&["eval", "GGX(\u{200b}roughness = 0.2)"])
        .stdin(PAIR)
        .run();
    o.refused("\\u{200b}");
    let r = bbm(&["eval", "@input.bsdf"]).stdin(PAIR);
    std::fs::write(r.path("input.bsdf"), "GGX(rough\0ness = 0.2)").unwrap();
    let o = r.run();
    o.refused("\\0");
    assert!(!o.stderr.contains('\0'));
    // Say what to do.
    bbm(&["render-sphere", "bsdfmodel=@", "filename=out.pfm"])
        .run()
        .refused("needs a file name");
    bbm(&["eval", "ngan_ward:"])
        .stdin(PAIR)
        .run()
        .refused("which material");
    let o = bbm(&["eval", "Lambertian()"])
        .stdin(&b"0 0 1 0 0 1\n0 0 1 0 \xff 1\n"[..])
        .run();
    o.refused("input line 2: not UTF-8");
}

// 6. Silent nonsense.

#[test]
fn extreme_and_malformed_vectors_are_read_right_or_refused() {
    let o = bbm(&[
        "render-sphere",
        "bsdfmodel=Lambertian()",
        "filename=lit.pfm",
        "light=[1e308,1e308,1e308]",
        "width=8",
        "height=8",
    ])
    .run();
    o.succeeded();
    assert!(o.stderr.contains("lit from [0.57735"), "{}", o.stderr);
    bbm(&[
        "render-sphere",
        "bsdfmodel=GGX()",
        "filename=out.pfm",
        "light=[0,,0,1]",
    ])
    .run()
    .refused("empty component");
    bbm(&["eval", "Lambertian()"])
        .stdin("0 0 0 0 0 0\n")
        .run()
        .refused("not a unit vector");
}
