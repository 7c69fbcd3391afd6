//! Side-by-side timing of bbm against the C++ BBM 0.5.1 on the eight standard jobs (issue 9).
//!
//! Both tools run as whole processes with the same BBM-style arguments (process start-up, the
//! registry and image writing are part of the job), alternating bbm and BBM run by run so
//! that a drift of the machine's speed hits both. Each job is timed with the default thread
//! count and with `--threads 1` (BBM is single-threaded); the table gives the best and the
//! median wall time of each, the speed-up BBM/bbm (best over best, and the median of the
//! pair-by-pair ratios) and bbm's throughput. A second table times bbm on three sizes of a job
//! (image size, samples, trials) and fits the exponent of time against size: 1 is linear.
//!
//! ```sh
//! cargo bench --bench vs_bbm                                # bbm only
//! BBM_CPP=/path/to/bbm-build/build cargo bench --bench vs_bbm
//! BBM_CPP=... BENCH_RUNS=3 cargo bench --bench vs_bbm -- reflectance sphere   # a subset
//! ```
//!
//! `BBM_CPP` names a folder with BBM's `renderSphere`, `plotBsdf` and `checkBsdf`; `BENCH_RUNS`
//! (default 5) the counted runs after one warm-up; arguments after `--` keep the jobs whose
//! name contains one of them (`scaling` keeps the scaling table, `noscaling` drops it).
//! Compare only figures of one run: the machines are shared and noisy.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// BBM's tools; bbm runs them as subcommands.
#[derive(Clone, Copy)]
enum Tool {
    Render,
    Plot,
    Check,
}

impl Tool {
    fn bbm_subcommand(self) -> &'static str {
        match self {
            Tool::Render => "render-sphere",
            Tool::Plot => "plot",
            Tool::Check => "check",
        }
    }
    fn bbm_cpp_binary(self) -> &'static str {
        match self {
            Tool::Render => "renderSphere",
            Tool::Plot => "plotBsdf",
            Tool::Check => "checkBsdf",
        }
    }
}

/// One job: the same BBM-style arguments for both tools, and how much work it does.
struct Job {
    name: String,
    tool: Tool,
    args: Vec<String>,
    /// Queries (pixels x samples, samples x directions, ...) for the throughput column.
    work: f64,
    work_unit: &'static str,
}

const AGGREGATE: &str = "Aggregate(Lambertian(),CookTorrance(roughness=0.2))";

fn render(model: &str, size: usize) -> Job {
    Job {
        name: format!("render-sphere {model} {size}x{size}"),
        tool: Tool::Render,
        args: vec![
            format!("bsdfmodel={model}"),
            "filename=out.pfm".into(),
            format!("width={size}"),
            format!("height={size}"),
        ],
        work: (size * size) as f64 * std::f64::consts::FRAC_PI_4,
        work_unit: "px",
    }
}

fn plot(model: &str, kind: &str, samples: usize) -> Job {
    Job {
        name: format!("plot {model} plot={kind} samples={samples}"),
        tool: Tool::Plot,
        args: vec![
            format!("bsdfmodel={model}"),
            "filename=out.pfm".into(),
            format!("plot={kind}"),
            format!("samples={samples}"),
        ],
        work: (512 * 256 * samples) as f64,
        work_unit: "q",
    }
}

fn check(model: &str, test: &str, extra: &[(&str, usize)], work: f64) -> Job {
    let mut args = vec![format!("bsdfmodel={model}"), format!("test={test}")];
    let mut name = format!("check {test} {model}");
    for (k, v) in extra {
        args.push(format!("{k}={v}"));
        name.push_str(&format!(" {k}={v}"));
    }
    Job {
        name,
        tool: Tool::Check,
        args,
        work,
        work_unit: "q",
    }
}

fn reflectance(samples: usize, theta: usize) -> Job {
    let extra = [("samples", samples), ("theta", theta)];
    check(AGGREGATE, "reflectance", &extra, (samples * theta) as f64)
}

fn pdf_int(trials: usize) -> Job {
    let work = (100_000 * trials) as f64;
    check("GGX(roughness=0.2)", "pdfInt", &[("trials", trials)], work)
}

fn reciprocity(samples: usize) -> Job {
    check(
        "He()",
        "reciprocity",
        &[("samples", samples)],
        samples as f64,
    )
}

/// The eight jobs of issue 9.
fn standard_jobs() -> Vec<Job> {
    vec![
        render("He()", 1024),
        render("CookTorrance(roughness=0.2)", 1024),
        plot("GGX(roughness=0.2)", "sample", 16),
        plot(AGGREGATE, "eval", 16),
        plot("He()", "eval", 4),
        reflectance(2_000_000, 10),
        check("GGX(roughness=0.2)", "pdfInt", &[], 1e6),
        check("He()", "reciprocity", &[], 1e5),
    ]
}

/// Each job family at three sizes, for the exponent of time against size.
fn scaling_families() -> Vec<(&'static str, Vec<Job>)> {
    vec![
        (
            "render-sphere He() (pixels)",
            [256, 512, 1024].map(|s| render("He()", s)).into(),
        ),
        (
            "render-sphere CookTorrance (pixels)",
            [512, 1024, 2048]
                .map(|s| render("CookTorrance(roughness=0.2)", s))
                .into(),
        ),
        (
            "plot GGX sample (samples)",
            [4, 16, 64]
                .map(|s| plot("GGX(roughness=0.2)", "sample", s))
                .into(),
        ),
        (
            "plot He eval (samples)",
            [1, 4, 16].map(|s| plot("He()", "eval", s)).into(),
        ),
        (
            "check reflectance (samples)",
            [500_000, 1_000_000, 2_000_000]
                .map(|s| reflectance(s, 10))
                .into(),
        ),
        ("check pdfInt (trials)", [10, 20, 40].map(pdf_int).into()),
        (
            "check reciprocity He (samples)",
            [100_000, 200_000, 400_000].map(reciprocity).into(),
        ),
    ]
}

/// A command line: program and arguments.
struct Cmd {
    program: PathBuf,
    args: Vec<String>,
}

impl Cmd {
    fn bbm(bin: &Path, job: &Job, threads: Option<usize>) -> Cmd {
        let mut args = vec![job.tool.bbm_subcommand().to_string()];
        args.extend(job.args.iter().cloned());
        if let Some(n) = threads {
            args.push(format!("threads={n}"));
        }
        Cmd {
            program: bin.to_path_buf(),
            args,
        }
    }
    fn bbm_cpp(dir: &Path, job: &Job) -> Cmd {
        Cmd {
            program: dir.join(job.tool.bbm_cpp_binary()),
            args: job.args.clone(),
        }
    }

    /// Wall seconds of one run in `cwd` (output discarded; a failed run ends the benchmark).
    fn time(&self, cwd: &Path) -> f64 {
        let start = Instant::now();
        let status = Command::new(&self.program)
            .args(&self.args)
            .current_dir(cwd)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .unwrap_or_else(|e| panic!("cannot run {}: {e}", self.program.display()));
        let t = start.elapsed().as_secs_f64();
        // checkBsdf's exit code is its verdict; only a crash (a signal) is a failure here.
        assert!(
            status.code().is_some(),
            "{} {:?} was killed: {status}",
            self.program.display(),
            self.args
        );
        t
    }
}

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

fn median(v: &[f64]) -> f64 {
    let s = sorted(v.to_vec());
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

fn best(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Wall times of the commands, run in turn (A B A B ...) after one warm-up round.
fn alternate(cmds: &[&Cmd], runs: usize, cwd: &Path) -> Vec<Vec<f64>> {
    for c in cmds {
        c.time(cwd);
    }
    let mut times = vec![Vec::with_capacity(runs); cmds.len()];
    for _ in 0..runs {
        for (c, t) in cmds.iter().zip(&mut times) {
            t.push(c.time(cwd));
        }
    }
    times
}

/// Least-squares slope of log y against log x.
fn log_slope(x: &[f64], y: &[f64]) -> f64 {
    let (lx, ly): (Vec<f64>, Vec<f64>) = x.iter().zip(y).map(|(a, b)| (a.ln(), b.ln())).unzip();
    let n = lx.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

fn rate(work: f64, seconds: f64) -> String {
    let r = work / seconds;
    if r >= 1e6 {
        format!("{:.1} M", r / 1e6)
    } else {
        format!("{:.0} k", r / 1e3)
    }
}

fn side_by_side(jobs: &[Job], bin: &Path, cpp: Option<&Path>, runs: usize, cwd: &Path) {
    for threads in [None, Some(1)] {
        let label = threads.map_or("default threads".to_string(), |n| format!("--threads {n}"));
        println!("\n## bbm with {label} (BBM single-threaded), best / median of {runs} runs\n");
        println!("| job | BBM s | bbm s | BBM/bbm best | BBM/bbm median | bbm throughput |");
        println!("|---|---|---|---|---|---|");
        for job in jobs {
            let ours = Cmd::bbm(bin, job, threads);
            let theirs = cpp.map(|d| Cmd::bbm_cpp(d, job));
            let cmds: Vec<&Cmd> = std::iter::once(&ours).chain(theirs.as_ref()).collect();
            let t = alternate(&cmds, runs, cwd);
            let a = &t[0];
            let through = format!("{}{}/s", rate(job.work, median(a)), job.work_unit);
            let ours_cell = format!("{:.3} / {:.3}", best(a), median(a));
            match t.get(1) {
                Some(b) => {
                    let pairs: Vec<f64> = b.iter().zip(a).map(|(b, a)| b / a).collect();
                    println!(
                        "| {} | {:.3} / {:.3} | {ours_cell} | {:.2} | {:.2} | {through} |",
                        job.name,
                        best(b),
                        median(b),
                        best(b) / best(a),
                        median(&pairs),
                    );
                }
                None => println!("| {} | - | {ours_cell} | - | - | {through} |", job.name),
            }
        }
    }
}

fn scaling(bin: &Path, runs: usize, cwd: &Path, keep: &dyn Fn(&str) -> bool) {
    // Process start-up, registry and a 1-pixel image: the fixed cost in every figure below.
    let startup = Cmd::bbm(bin, &render("Lambertian()", 1), None);
    let t0 = median(&alternate(&[&startup], runs, cwd)[0]);
    println!("\n## How bbm's cost grows (default threads, median of {runs} runs)\n");
    println!("Process start-up (a 1 x 1 render): {t0:.4} s. Exponent of time against size,");
    println!("of the wall time and of the wall time less the start-up (1 = linear).\n");
    println!("| family | sizes | seconds | exponent | exponent less start-up |");
    println!("|---|---|---|---|---|");
    for (name, family) in scaling_families() {
        if !keep(name) {
            continue;
        }
        let cmds: Vec<Cmd> = family.iter().map(|j| Cmd::bbm(bin, j, None)).collect();
        let refs: Vec<&Cmd> = cmds.iter().collect();
        let t: Vec<f64> = alternate(&refs, runs, cwd)
            .iter()
            .map(|v| median(v))
            .collect();
        let sizes: Vec<f64> = family.iter().map(|j| j.work).collect();
        let net: Vec<f64> = t.iter().map(|s| (s - t0).max(1e-4)).collect();
        let fmt = |v: &[f64], p: usize| {
            v.iter()
                .map(|x| format!("{x:.p$}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!(
            "| {name} | {} | {} | {:.2} | {:.2} |",
            fmt(&sizes, 0),
            fmt(&t, 3),
            log_slope(&sizes, &t),
            log_slope(&sizes, &net)
        );
    }
}

fn main() {
    // `cargo bench` passes `--bench`; every other argument filters jobs by name.
    let filters: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let keep = |name: &str| {
        let named: Vec<&String> = filters
            .iter()
            .filter(|f| *f != "scaling" && *f != "noscaling")
            .collect();
        named.is_empty() || named.iter().any(|f| name.contains(f.as_str()))
    };
    let runs: usize = std::env::var("BENCH_RUNS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5)
        .max(1);
    let bin = std::env::var_os("BBM_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_bbm")));
    let cpp = std::env::var_os("BBM_CPP").map(PathBuf::from);
    if let Some(d) = &cpp {
        for t in [Tool::Render, Tool::Plot, Tool::Check] {
            let p = d.join(t.bbm_cpp_binary());
            assert!(p.is_file(), "BBM_CPP: {} is missing", p.display());
        }
    }
    let dir = tempfile::tempdir().expect("temporary directory");
    println!("bbm: {}", bin.display());
    match &cpp {
        Some(d) => println!("BBM: {}", d.display()),
        None => println!("BBM: not timed (set BBM_CPP to a BBM build folder)"),
    }
    let only_scaling = filters.iter().any(|f| f == "scaling");
    if !only_scaling {
        let jobs: Vec<Job> = standard_jobs()
            .into_iter()
            .filter(|j| keep(&j.name))
            .collect();
        side_by_side(&jobs, &bin, cpp.as_deref(), runs, dir.path());
    }
    if !filters.iter().any(|f| f == "noscaling") {
        scaling(&bin, runs, dir.path(), &keep);
    }
}
