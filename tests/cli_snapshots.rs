//! insta snapshots (in `snapshots/`): the help of bbm's tools, every error message for the bad
//! command lines in tests/data/bad-cli/, and small renders and plots as readable text (size,
//! per-channel statistics and a coarse grid, 4 significant digits). Errors of BSDF strings
//! themselves are the importer's snapshots; here only that they pass through (cli_render.rs).
//!
//! Review changes with `cargo insta review` (or `INSTA_UPDATE=always cargo test --test
//! cli_snapshots` and `git diff snapshots/`).

#[path = "cli_support/mod.rs"]
mod support;

use bbm::image::{pfm, Image};
use support::*;

macro_rules! snap {
    ($name:expr, $value:expr) => {
        insta::with_settings!({
            snapshot_path => "../snapshots",
            prepend_module_to_snapshot => false,
            omit_expression => true,
        }, {
            insta::assert_snapshot!($name, $value);
        })
    };
}

#[test]
fn help_of_each_tool() {
    for (name, args) in [
        ("help-bbm", &["--help"][..]),
        ("help-render-sphere", &["render-sphere", "--help"]),
        ("help-plot", &["plot", "--help"]),
        ("help-eval", &["eval", "--help"]),
        ("help-fit", &["fit", "--help"]),
        ("help-install-links", &["install-links", "--help"]),
        ("help-check", &["check", "--help"]),
        ("help-list", &["list", "--help"]),
        ("help-report", &["report", "--help"]),
    ] {
        let mut c = bbm();
        c.args(args).env("COLUMNS", "100");
        let o = ok(run_with(c, ""));
        snap!(name, stdout(&o));
    }
}

#[test]
fn error_messages_of_bad_command_lines() {
    let dir = data("bad-cli");
    let mut cases: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "args"))
        .collect();
    cases.sort();
    assert!(cases.len() >= 15, "{}", cases.len());
    for case in cases {
        let name = case.file_stem().unwrap().to_str().unwrap().to_string();
        let args: Vec<String> = std::fs::read_to_string(&case)
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect();
        let stdin = std::fs::read_to_string(case.with_extension("stdin")).unwrap_or_default();
        let work = tempdir();
        let mut c = bbm();
        c.current_dir(work.path()).args(&args);
        let o = run_with(c, &stdin);
        let code = o.status.code();
        assert_eq!(code, Some(2), "{name}: {}", stderr(&o));
        // a failed run writes no image
        let left: Vec<_> = std::fs::read_dir(work.path()).unwrap().collect();
        assert!(left.is_empty(), "{name}: {left:?}");
        // The list of registered models grows as models land: keep it out of the snapshot.
        let err: String = stderr(&o)
            .lines()
            .map(|l| match l.find("known models: ") {
                Some(i) => format!("{}known models: <the registered models>\n", &l[..i]),
                None => format!("{l}\n"),
            })
            .collect();
        let text = format!(
            "args: {}\nexit: {}\nstdout:\n{}stderr:\n{}",
            args.join(" "),
            code.unwrap(),
            stdout(&o),
            err
        );
        snap!(format!("error-{name}"), text);
    }
}

fn sig(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        format!("{v:.3e}")
    }
}

/// Size, per-channel min / max / mean, and an 8 x 8 grid of block means of the channel mean.
fn describe(img: &Image) -> String {
    let (w, h) = (img.width(), img.height());
    let mut s = format!("size: {w} x {h}\n");
    for (c, name) in ["r", "g", "b"].iter().enumerate() {
        let v: Vec<f64> = img.pixels().iter().map(|p| p[c]).collect();
        let min = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        s += &format!(
            "{name}: min {} max {} mean {}\n",
            sig(min),
            sig(max),
            sig(mean)
        );
    }
    s += "grid (block means of (r+g+b)/3):\n";
    let (gw, gh) = (8.min(w), 8.min(h));
    for by in 0..gh {
        let row: Vec<String> = (0..gw)
            .map(|bx| {
                let (x0, x1) = (bx * w / gw, (bx + 1) * w / gw);
                let (y0, y1) = (by * h / gh, (by + 1) * h / gh);
                let mut sum = 0.0;
                for y in y0..y1 {
                    for x in x0..x1 {
                        sum += img.get(x, y).iter().sum::<f64>() / 3.0;
                    }
                }
                format!("{:>9}", sig(sum / ((x1 - x0) * (y1 - y0)) as f64))
            })
            .collect();
        s += &row.join(" ");
        s += "\n";
    }
    s
}

#[test]
fn small_renders_and_plots() {
    let d = tempdir();
    let p = d.path();
    let cases: &[(&str, &[&str])] = &[
        (
            "render-lambertian",
            &[
                "render-sphere",
                "bsdfmodel=Lambertian(albedo = [0.8, 0.5, 0.2])",
                "width=32",
                "height=32",
            ],
        ),
        (
            "render-ggx",
            &[
                "render-sphere",
                "bsdfmodel=GGX(albedo = [0.9, 0.6, 0.3], roughness = 0.3, eta = 1.5)",
                "width=32",
                "height=32",
            ],
        ),
        (
            "render-ggx-side-light",
            &[
                "render-sphere",
                "bsdfmodel=GGX(roughness = 0.2)",
                "width=32",
                "height=24",
                "light=[1,1,1]",
            ],
        ),
        (
            "render-aggregate",
            &[
                "render-sphere",
                "bsdfmodel=Aggregate(Lambertian(albedo = 0.3), GGX(roughness = 0.1))",
                "width=32",
                "height=32",
                "light=[-1,0,1]",
            ],
        ),
        (
            "plot-eval-ggx",
            &[
                "plot",
                "plot=eval",
                "bsdfmodel=GGX(roughness = 0.3)",
                "width=32",
                "height=16",
                "samples=4",
                "view=[0.6,0,0.8]",
            ],
        ),
        (
            "plot-pdf-ggx",
            &[
                "plot",
                "plot=pdf",
                "bsdfmodel=GGX(roughness = 0.3)",
                "width=32",
                "height=16",
                "samples=4",
                "view=[0.6,0,0.8]",
            ],
        ),
        (
            "plot-sample-ggx",
            &[
                "plot",
                "plot=sample",
                "bsdfmodel=GGX(roughness = 0.3)",
                "width=32",
                "height=16",
                "samples=16",
                "view=[0.6,0,0.8]",
                "maskZero",
            ],
        ),
        (
            "plot-eval-lambertian",
            &[
                "plot",
                "plot=eval",
                "bsdfmodel=Lambertian()",
                "width=16",
                "height=8",
                "scale=3.14159",
            ],
        ),
    ];
    for (name, args) in cases {
        let out = format!("{name}.pfm");
        let file = format!("filename={out}");
        ok(run_in(p, &[&["-q"], *args, &[file.as_str()]].concat()));
        let img = pfm::read(&p.join(&out)).unwrap();
        snap!(
            *name,
            format!("args: {}\n{}", args.join(" "), describe(&img))
        );
    }
}
