//! `bbm render-sphere` end to end: both argument styles, the legacy `renderSphere` link,
//! every image format, the light convention, and that failures leave no partial files.

#[path = "cli_support/mod.rs"]
mod support;

use bbm::image::{pfm, srgb8};
use support::*;

const LAMBERT: &str = "Lambertian(albedo = [0.8, 0.5, 0.2])";

#[test]
fn both_styles_and_the_legacy_link_write_the_same_file() {
    let d = tempdir();
    let p = d.path();
    ok(run_in(
        p,
        &[
            "render-sphere",
            "--bsdf",
            LAMBERT,
            "-o",
            "a.pfm",
            "--width",
            "24",
            "--height",
            "20",
        ],
    ));
    ok(run_in(
        p,
        &[
            "render-sphere",
            &format!("bsdfmodel={LAMBERT}"),
            "filename=b.pfm",
            "width=24",
            "height=20",
            "light=[0,0,1]",
        ],
    ));
    let link = legacy_link(p, "renderSphere");
    let mut c = std::process::Command::new(&link);
    c.current_dir(p).args([
        &format!("bsdfmodel={LAMBERT}"),
        "filename=c.pfm",
        "width=24",
        "height=20",
    ]);
    ok(run_with(c, ""));
    let a = std::fs::read(p.join("a.pfm")).unwrap();
    assert!(a.starts_with(b"PF\n24 20\n-1.000000\n"));
    assert_eq!(a, std::fs::read(p.join("b.pfm")).unwrap());
    assert_eq!(a, std::fs::read(p.join("c.pfm")).unwrap());
}

#[test]
fn the_written_pfm_matches_bbms_file() {
    let d = tempdir();
    ok(run_in(
        d.path(),
        &[
            "-q",
            "render-sphere",
            "--bsdf",
            LAMBERT,
            "-o",
            "s0.pfm",
            "--width",
            "64",
            "--height",
            "64",
        ],
    ));
    let ours = pfm::read(&d.path().join("s0.pfm")).unwrap();
    let theirs = pfm::read(&data("bbm-cpp-0.5.1/sphere/s0.pfm")).unwrap();
    assert_eq!((ours.width(), ours.height()), (64, 64));
    for (a, b) in ours.pixels().iter().zip(theirs.pixels()) {
        for c in 0..3 {
            assert!(
                (a[c] - b[c]).abs() <= 2e-5 * b[c].abs() + 1e-7,
                "{a:?} vs {b:?}"
            );
        }
    }
}

#[test]
fn every_format_holds_the_same_image() {
    let d = tempdir();
    let p = d.path();
    for f in ["s.pfm", "s.ppm", "s.png", "s.exr"] {
        let mut args = vec![
            "-q",
            "render-sphere",
            "--bsdf",
            LAMBERT,
            "-o",
            f,
            "--width",
            "9",
            "--height",
            "7",
        ];
        // The 8-bit formats show raw values at exposure 0 (their default is auto).
        if f == "s.ppm" || f == "s.png" {
            args.extend(["--exposure", "0"]);
        }
        ok(run_in(p, &args));
    }
    let img = pfm::read(&p.join("s.pfm")).unwrap();
    // PPM: header, then 8-bit sRGB, top row first
    let ppm = std::fs::read(p.join("s.ppm")).unwrap();
    let header = b"P6\n9 7\n255\n";
    assert!(ppm.starts_with(header));
    let body = &ppm[header.len()..];
    assert_eq!(body.len(), 9 * 7 * 3);
    for (i, px) in img.pixels().iter().enumerate() {
        for c in 0..3 {
            let want = srgb8(px[c]) as i32;
            assert!((body[3 * i + c] as i32 - want).abs() <= 1, "pixel {i}");
        }
    }
    // PNG: the same bytes as the PPM
    let dec = png::Decoder::new(std::fs::File::open(p.join("s.png")).unwrap());
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (9, 7));
    assert_eq!(&buf[..info.buffer_size()], body);
    // EXR: the same floats as the PFM
    use exr::prelude::*;
    let exr = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgb_channels(
            |res, _| vec![[0f32; 3]; res.width() * res.height()],
            |px: &mut Vec<[f32; 3]>, pos, (r, g, b): (f32, f32, f32)| {
                px[pos.y() * 9 + pos.x()] = [r, g, b];
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_file(p.join("s.exr"))
        .unwrap();
    let floats = &exr.layer_data.channel_data.pixels;
    for (a, b) in floats.iter().zip(img.pixels()) {
        assert_eq!(a.map(|v| v as f64), *b);
    }
}

#[test]
fn light_is_the_direction_toward_the_light_in_camera_space() {
    // Documentation convention: x right, y up. (BBM's code negates the light and mirrors x:
    // there light=[1,0,0] would light nothing and [-1,0,0] the left half.)
    let d = tempdir();
    let p = d.path();
    for (name, light) in [("r.pfm", "1,0,0"), ("u.pfm", "0,1,0")] {
        ok(run_in(
            p,
            &[
                "-q",
                "render-sphere",
                "--bsdf",
                "Lambertian()",
                "-o",
                name,
                "--width",
                "32",
                "--height",
                "32",
                "--light",
                light,
            ],
        ));
    }
    let r = pfm::read(&p.join("r.pfm")).unwrap();
    assert!(r.get(26, 16)[0] > 0.05, "right half lit");
    assert_eq!(r.get(6, 16), [0.0; 3], "left half dark");
    let u = pfm::read(&p.join("u.pfm")).unwrap();
    assert!(u.get(16, 6)[0] > 0.05, "top lit");
    assert_eq!(u.get(16, 26), [0.0; 3], "bottom dark");
}

#[test]
fn an_unknown_extension_fails_before_any_work() {
    let d = tempdir();
    // The BSDF is invalid too: the extension must be reported first (nothing is loaded).
    let o = run_in(
        d.path(),
        &["render-sphere", "--bsdf", "NoSuchModel()", "-o", "out.jpg"],
    );
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("`.jpg`") && e.contains(".pfm"), "{e}");
    assert!(!e.contains("NoSuchModel"), "{e}");
    assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 0);
}

#[test]
fn a_failure_never_clobbers_or_leaves_a_partial_file() {
    let d = tempdir();
    let p = d.path();
    std::fs::write(p.join("keep.pfm"), b"precious").unwrap();
    let o = run_in(
        p,
        &[
            "render-sphere",
            "--bsdf",
            "GGX(roughness = ",
            "-o",
            "keep.pfm",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read(p.join("keep.pfm")).unwrap(), b"precious");
    // A directory that does not exist: an error naming the file, nothing written anywhere.
    let o = run_in(
        p,
        &[
            "render-sphere",
            "--bsdf",
            "GGX()",
            "-o",
            "missing/x.pfm",
            "--width",
            "4",
            "--height",
            "4",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("missing/x.pfm"), "{}", stderr(&o));
    let names: Vec<_> = std::fs::read_dir(p)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["keep.pfm"]);
}

#[test]
fn bsdf_from_a_file_and_json_importer() {
    let d = tempdir();
    let p = d.path();
    std::fs::write(p.join("m.bsdf"), "# a comment\nGGX(roughness = 0.3)\n").unwrap();
    std::fs::write(p.join("m.json"), r#"{"model": "GGX", "roughness": 0.3}"#).unwrap();
    std::fs::write(
        p.join("m.fit"),
        "# fits\nother = Lambertian()\nmine = GGX(roughness = 0.3)\n",
    )
    .unwrap();
    let args = ["-q", "render-sphere", "-o"];
    ok(run_in(
        p,
        &[
            &args[..],
            &[
                "a.pfm",
                "--width",
                "16",
                "--height",
                "16",
                "--bsdf",
                "GGX(roughness = 0.3)",
            ],
        ]
        .concat(),
    ));
    ok(run_in(
        p,
        &[
            &args[..],
            &[
                "b.pfm", "--width", "16", "--height", "16", "--bsdf", "@m.bsdf",
            ],
        ]
        .concat(),
    ));
    ok(run_in(
        p,
        &[
            &args[..],
            &[
                "c.pfm",
                "--width",
                "16",
                "--height",
                "16",
                "--importer",
                "json",
                "--bsdf",
                "@m.json",
            ],
        ]
        .concat(),
    ));
    ok(run_in(
        p,
        &[
            &args[..],
            &[
                "f.pfm",
                "--width",
                "16",
                "--height",
                "16",
                "--bsdf",
                "m.fit:mine",
            ],
        ]
        .concat(),
    ));
    let mut c = bbm();
    c.current_dir(p)
        .env("BBM_DEFAULT_BSDF_IMPORTER", "json")
        .args([
            "-q",
            "render-sphere",
            "-o",
            "d.pfm",
            "--width",
            "16",
            "--height",
            "16",
            "--bsdf",
            "@m.json",
        ]);
    ok(run_with(c, ""));
    let a = std::fs::read(p.join("a.pfm")).unwrap();
    for f in ["b.pfm", "c.pfm", "d.pfm", "f.pfm"] {
        assert_eq!(a, std::fs::read(p.join(f)).unwrap(), "{f}");
    }
    // --importer beats the environment; an unknown importer is an error naming its source
    let mut c = bbm();
    c.current_dir(p)
        .env("BBM_DEFAULT_BSDF_IMPORTER", "yaml")
        .args(["render-sphere", "-o", "e.pfm", "--bsdf", "GGX()"]);
    let o = run_with(c, "");
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("yaml") && stderr(&o).contains("BBM_DEFAULT_BSDF_IMPORTER"));
}

#[test]
fn import_errors_pass_through_rustc_style() {
    let d = tempdir();
    for bsdf in [
        "GXX(roughness = 0.2)",
        "GGX(roughnes = 0.2)",
        "GGX(roughness = )",
    ] {
        let o = run_in(d.path(), &["render-sphere", "--bsdf", bsdf, "-o", "a.pfm"]);
        assert_eq!(o.status.code(), Some(2));
        let e = stderr(&o);
        assert!(e.starts_with("error: "), "{e}");
        assert!(
            e.contains(" --> 1:") && e.contains(bsdf) && e.contains('^'),
            "{e}"
        );
    }
    assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 0);
}

#[test]
fn quiet_silences_stderr_and_no_progress_bar_without_a_terminal() {
    let d = tempdir();
    let p = d.path();
    let args = [
        "render-sphere",
        "--bsdf",
        "GGX()",
        "--width",
        "64",
        "--height",
        "64",
    ];
    let o = ok(run_in(
        p,
        &[&args[..], &["-o", "a.pfm", "--threads", "1"]].concat(),
    ));
    // stderr is a pipe here: no bar, only the one-line summary
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.starts_with("rendered GGX(") && e.contains("a.pfm"), "{e}");
    assert!(stdout(&o).is_empty());
    let o = ok(run_in(
        p,
        &[&args[..], &["-o", "b.pfm", "--quiet", "--threads", "2"]].concat(),
    ));
    assert!(stderr(&o).is_empty() && stdout(&o).is_empty());
    assert_eq!(
        std::fs::read(p.join("a.pfm")).unwrap(),
        std::fs::read(p.join("b.pfm")).unwrap()
    );
}

/// A BSDF that is negative (albedo -0.5: outside its bounds, finite, so used as given) gives
/// a warning line that counts its negative values; `--strict` makes it an error (exit code
/// 2) and no image is written, PFM (streamed) or PNG.
#[test]
fn negative_values_are_counted_and_refused_with_strict() {
    let d = tempdir();
    let p = d.path();
    let neg = "Lambertian(albedo = -0.5)";
    let args = |out: &str, strict: bool| {
        let mut a = vec![
            "render-sphere",
            "--bsdf",
            neg,
            "-o",
            out,
            "--width",
            "16",
            "--height",
            "16",
        ];
        if strict {
            a.push("--strict");
        }
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |a: Vec<String>| run_in(p, &a.iter().map(|s| s.as_str()).collect::<Vec<_>>());
    let o = ok(run(args("a.pfm", false)));
    let e = stderr(&o);
    assert!(
        e.contains("warning: render-sphere: the BSDF gave")
            && e.contains(" negative and 0 non-finite of "),
        "{e}"
    );
    assert!(e.contains("eval(in = ["), "{e}");
    assert!(p.join("a.pfm").exists());
    for out in ["b.pfm", "b.png"] {
        let o = run(args(out, true));
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("a strict run refuses negative and non-finite values"),
            "{}",
            stderr(&o)
        );
        let left: Vec<_> = std::fs::read_dir(p)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert!(!p.join(out).exists(), "{out} written: {left:?}");
        assert_eq!(left.len(), 1, "a temporary file is left: {left:?}");
    }
    // A valid model: no warning, strict or not.
    let o = ok(run_in(
        p,
        &[
            "render-sphere",
            "--bsdf",
            LAMBERT,
            "-o",
            "c.pfm",
            "--width",
            "8",
            "--height",
            "8",
            "--strict",
        ],
    ));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}

/// The same for plots (BBM-style keyword `strict` too).
#[test]
fn plots_count_negative_values_and_strict_refuses_them() {
    let d = tempdir();
    let p = d.path();
    let o = ok(run_in(
        p,
        &[
            "plot",
            "--plot",
            "eval",
            "--bsdf",
            "Lambertian(albedo = -0.5)",
            "-o",
            "a.pfm",
            "--width",
            "16",
            "--height",
            "8",
        ],
    ));
    assert!(
        stderr(&o).contains("warning: plot: the BSDF gave"),
        "{}",
        stderr(&o)
    );
    let o = run_in(
        p,
        &[
            "plotBsdf",
            "plot=eval",
            "bsdfmodel=Lambertian(albedo = -0.5)",
            "filename=b.pfm",
            "width=16",
            "height=8",
            "strict",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!p.join("b.pfm").exists());
}
