//! PNG and PPM outputs through the real binary, tested by content: the automatic exposure of a
//! pdf plot puts its brightest colour where the lobe is and uses the 8 bits' range, the
//! summary line and the PNG's description state the scale (which matches the raw values), the
//! annotated picture has its colour bar and axes, and BBM's key=value style reaches every
//! display option.

#[path = "cli_support/mod.rs"]
mod support;

use bbm::image::colormap::ColorMap;
use bbm::image::exposure::percentile_of_nonzero;
use bbm::image::{pfm, srgb8};
use support::*;

const GGX: &str = "GGX(roughness = 0.3)";
/// The view of the plots: θ = 36.87° at φ = 0, so the lobe lies about θ = 37°, φ = 180°.
const VIEW: &str = "0.6,0,0.8";

/// Decoded PNG: width, height, RGB bytes and its text chunks.
struct Png {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
    text: Vec<(String, String)>,
}

fn read_png(path: &std::path::Path) -> Png {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    let text = r
        .info()
        .uncompressed_latin1_text
        .iter()
        .map(|t| (t.keyword.clone(), t.text.clone()))
        .collect();
    Png {
        w: info.width as usize,
        h: info.height as usize,
        rgb: buf,
        text,
    }
}

impl Png {
    fn get(&self, x: usize, y: usize) -> [u8; 3] {
        let i = 3 * (y * self.w + x);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }
}

/// The position t ∈ [0, 1] on a colour map whose colour is nearest to `c`.
fn position_on(map: ColorMap, c: [u8; 3]) -> f64 {
    (0..=1000)
        .map(|k| k as f64 / 1000.0)
        .min_by_key(|&t| {
            let m = map.rgb8(t);
            (0..3)
                .map(|i| (m[i] as i32 - c[i] as i32).pow(2))
                .sum::<i32>()
        })
        .unwrap()
}

fn plot_args<'a>(out: &'a str, kind: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "plot",
        "--plot",
        kind,
        "--bsdf",
        GGX,
        "--view",
        VIEW,
        "--width",
        "128",
        "--height",
        "64",
        "--samples",
        "8",
        "-o",
        out,
    ];
    a.extend_from_slice(extra);
    a
}

#[test]
fn an_auto_exposed_pdf_plot_shows_the_lobe_where_it_is_and_uses_the_8_bits() {
    let d = tempdir();
    ok(run_in(
        d.path(),
        &plot_args("bare.png", "pdf", &["--bare", "-q"]),
    ));
    let p = read_png(&d.path().join("bare.png"));
    assert_eq!((p.w, p.h), (128, 64), "bare: the image's own size");
    let t: Vec<f64> = (0..p.h)
        .flat_map(|y| (0..p.w).map(move |x| (x, y)))
        .map(|(x, y)| position_on(ColorMap::Viridis, p.get(x, y)))
        .collect();
    let (k, top) = t
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap();
    let (x, y) = (k % p.w, k / p.w);
    let (phi, theta) = (
        360.0 * (x as f64 + 0.5) / 128.0,
        180.0 * (y as f64 + 0.5) / 64.0,
    );
    assert!(
        (phi - 180.0).abs() < 20.0 && (theta - 37.0).abs() < 15.0,
        "max at φ {phi}, θ {theta}"
    );
    // The whole map is used: the top colour at the lobe, the bottom colour below the horizon,
    // and many levels between (the raw pdf values would all round to 0 in 8 bits).
    assert!(*top > 0.99, "{top}");
    assert!(t.iter().cloned().fold(1.0, f64::min) < 0.01);
    let mut levels: Vec<u32> = t.iter().map(|v| (v * 1000.0) as u32).collect();
    levels.sort();
    levels.dedup();
    assert!(levels.len() > 200, "{} levels", levels.len());

    // True colour: grey levels, white at the lobe, black elsewhere, most of the 256 codes.
    ok(run_in(
        d.path(),
        &plot_args("grey.png", "pdf", &["--bare", "--colormap", "none", "-q"]),
    ));
    let g = read_png(&d.path().join("grey.png"));
    let grey: Vec<u8> = g.rgb.chunks(3).map(|c| c[0]).collect();
    assert_eq!(grey.iter().max(), Some(&255));
    assert_eq!(grey.iter().min(), Some(&0));
    let k = grey.iter().position(|&v| v == 255).unwrap();
    let phi = 360.0 * ((k % 128) as f64 + 0.5) / 128.0;
    assert!((phi - 180.0).abs() < 30.0, "white at φ {phi}");
    let mut codes = grey.clone();
    codes.sort();
    codes.dedup();
    assert!(codes.len() > 150, "{} codes", codes.len());
}

#[test]
fn the_stated_scale_is_the_percentile_of_the_raw_values() {
    let d = tempdir();
    ok(run_in(d.path(), &plot_args("raw.pfm", "pdf", &["-q"])));
    let o = ok(run_in(d.path(), &plot_args("shown.png", "pdf", &[])));
    let raw = pfm::read(&d.path().join("raw.pfm")).unwrap();
    let v: Vec<f64> = raw.pixels().iter().map(|p| p[0]).collect();
    let want = percentile_of_nonzero(&v, 99.5).unwrap();
    // the summary line: "...; display: viridis of luminance, linear 0 … 9.893e-5 (auto: ...)"
    let line = stderr(&o);
    let shown = line
        .split("linear 0 … ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .unwrap_or_else(|| panic!("{line}"));
    let hi: f64 = shown.parse().unwrap();
    assert!((hi / want - 1.0).abs() < 1e-3, "{hi} vs {want}");
    // the PNG says the same (ASCII in tEXt)
    let p = read_png(&d.path().join("shown.png"));
    let desc = &p.text.iter().find(|t| t.0 == "Description").unwrap().1;
    assert!(desc.contains(&format!("linear 0 ... {shown}")), "{desc}");
    // annotated: larger than the image, a colour bar running from the top colour down
    assert!(p.w > 128 + 60 && p.h > 64 + 20, "{} x {}", p.w, p.h);
    let column: Vec<[u8; 3]> = (0..p.h).map(|y| p.get(p.w - 70, y)).collect();
    let top = ColorMap::Viridis.rgb8(1.0);
    let near = |a: [u8; 3], b: [u8; 3]| (0..3).all(|i| (a[i] as i32 - b[i] as i32).abs() <= 6);
    assert!(
        column.iter().any(|c| near(*c, top)),
        "no colour bar at x = {}",
        p.w - 70
    );
}

#[test]
fn exposure_stops_scale_the_raw_values() {
    let d = tempdir();
    let render = |out: &str, extra: &[&str]| {
        let mut a = vec![
            "-q",
            "render-sphere",
            "--bsdf",
            "Lambertian(albedo = 0.5)",
            "--width",
            "16",
            "--height",
            "16",
            "-o",
            out,
        ];
        a.extend_from_slice(extra);
        ok(run_in(d.path(), &a));
    };
    render("s.pfm", &[]);
    render("s1.ppm", &["--exposure", "1"]);
    render("s0.ppm", &["--exposure", "0"]);
    render("auto.ppm", &[]);
    let raw = pfm::read(&d.path().join("s.pfm")).unwrap();
    let body = |f: &str| std::fs::read(d.path().join(f)).unwrap()[13..].to_vec();
    let (one, zero, auto) = (body("s1.ppm"), body("s0.ppm"), body("auto.ppm"));
    for (i, p) in raw.pixels().iter().enumerate() {
        assert_eq!(one[3 * i], srgb8(2.0 * p[0]), "pixel {i}");
        assert_eq!(zero[3 * i], srgb8(p[0]), "pixel {i}");
    }
    // auto: the brightest pixels (the centre, 0.5/π) are white
    assert_eq!(auto.iter().max(), Some(&255));
    assert!(zero.iter().max() < Some(&160));
}

#[test]
fn display_options_work_in_bbm_style_and_are_refused_for_raw_outputs() {
    let d = tempdir();
    ok(run_in(
        d.path(),
        &[
            "-q",
            "plot",
            "plot=sample",
            "bsdfmodel=GGX()",
            "filename=s.png",
            "width=64",
            "height=32",
            "exposure=auto",
            "colormap=magma",
            "log",
            "bare",
        ],
    ));
    let p = read_png(&d.path().join("s.png"));
    assert_eq!((p.w, p.h), (64, 32));
    let desc = &p.text[0].1;
    assert!(desc.starts_with("magma of luminance, log "), "{desc}");
    for (args, want) in [
        (vec!["--exposure", "1"], "--exposure"),
        (vec!["--colormap", "magma"], "--colormap"),
        (vec!["--bare"], "--bare"),
    ] {
        let mut a = plot_args("x.pfm", "pdf", &[]);
        a.extend(args);
        let o = run_in(d.path(), &a);
        assert_eq!(o.status.code(), Some(2));
        let e = stderr(&o);
        assert!(e.contains(want) && e.contains("raw values"), "{e}");
    }
    let o = run_in(
        d.path(),
        &plot_args("x.png", "pdf", &["--log", "--colormap", "rdbu"]),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("diverging"), "{}", stderr(&o));
    let o = run_in(
        d.path(),
        &plot_args("x.png", "pdf", &["--exposure", "bright"]),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(!d.path().join("x.png").exists() && !d.path().join("x.pfm").exists());
}
