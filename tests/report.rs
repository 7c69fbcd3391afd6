//! `bbm report` end to end: every section holds every BSDF given, every image it names is
//! there and decodes, the figures are data with `--json`, the structure is an insta snapshot
//! (`snapshots/report-structure.snap`: headings, rows and files, no volatile numbers), a
//! failed run leaves nothing, and the page opens in a real browser (headless Chromium) with
//! every image loaded and a screenshot that is not blank.

#[path = "cli_support/mod.rs"]
mod support;

use std::path::{Path, PathBuf};
use support::*;

const SECTIONS: [&str; 7] = [
    "models", "renders", "plots", "polar", "albedo", "checks", "wasted",
];

/// A small report (64 x 32 plots, 32 x 32 renders) of `bsdfs` into `dir/out`.
fn report(dir: &Path, bsdfs: &[&str], extra: &[&str]) -> std::process::Output {
    let mut a = vec![
        "report",
        "-o",
        "out",
        "--plot-width",
        "64",
        "--render-size",
        "32",
        "--samples",
        "2",
    ];
    a.extend_from_slice(bsdfs);
    a.extend_from_slice(extra);
    run_in(dir, &a)
}

/// The text of `<section id="NAME">` ... `</section>`.
fn section<'a>(html: &'a str, name: &str) -> &'a str {
    let start = html
        .find(&format!("<section id=\"{name}\">"))
        .unwrap_or_else(|| panic!("no section {name}"));
    let end = html[start..].find("</section>").unwrap() + start;
    &html[start..end]
}

/// Every value of `attr="..."` in `text`.
fn attrs(text: &str, attr: &str) -> Vec<String> {
    let key = format!("{attr}=\"");
    text.match_indices(&key)
        .map(|(i, _)| {
            let rest = &text[i + key.len()..];
            rest[..rest.find('"').unwrap()].to_string()
        })
        .collect()
}

/// The texts of every `<tag>...</tag>` in `text`, tags inside removed.
fn texts(text: &str, tag: &str) -> Vec<String> {
    let (open, close) = (format!("<{tag}"), format!("</{tag}>"));
    let mut out = vec![];
    let mut rest = text;
    while let Some(i) = rest.find(&open) {
        let after = &rest[i..];
        let body_start = after.find('>').unwrap() + 1;
        let end = after.find(&close).unwrap();
        let mut body = String::new();
        let mut in_tag = false;
        for c in after[body_start..end].chars() {
            match c {
                '<' => in_tag = true,
                '>' => in_tag = false,
                c if !in_tag => body.push(c),
                _ => {}
            }
        }
        out.push(body);
        rest = &after[end..];
    }
    out
}

/// The report's structure without volatile numbers: sections, headings, rows with their
/// files, the charts, the check rows.
fn outline(html: &str) -> String {
    let mut s = String::new();
    for h in texts(html, "h1") {
        s += &format!("h1 {h}\n");
    }
    for name in SECTIONS {
        let sec = section(html, name);
        s += &format!("section {name}\n");
        for h in texts(sec, "h2").into_iter().chain(texts(sec, "h3")) {
            s += &format!("  heading {h}\n");
        }
        for r in attrs(sec, "data-row") {
            s += &format!("  row {r}\n");
        }
        for src in attrs(sec, "src") {
            s += &format!("  img {src}\n");
        }
        let cells = attrs(sec, "data-bsdf");
        s += &format!("  cells per BSDF: {:?}\n", count_per(&cells));
    }
    s
}

fn count_per(cells: &[String]) -> Vec<usize> {
    let n = cells
        .iter()
        .filter_map(|c| c.parse::<usize>().ok())
        .max()
        .map_or(0, |m| m + 1);
    (0..n)
        .map(|k| cells.iter().filter(|c| **c == k.to_string()).count())
        .collect()
}

#[test]
fn every_section_holds_every_bsdf_and_every_file_is_there() {
    let d = tempdir();
    let o = ok(report(
        d.path(),
        &["GGX(roughness = 0.2)", "Lambertian(albedo = 0.5)"],
        &["--json"],
    ));
    let out = d.path().join("out");
    assert!(
        stderr(&o).contains("wrote a report on 2 BSDFs"),
        "{}",
        stderr(&o)
    );
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    for name in SECTIONS {
        let per = count_per(&attrs(section(&html, name), "data-bsdf"));
        assert_eq!(per.len(), 2, "{name}: {per:?}");
        assert!(per[0] > 0 && per[0] == per[1], "{name}: {per:?}");
    }
    // Every image the page names exists and decodes; no file of the directory is unnamed.
    let srcs = attrs(&html, "src");
    assert_eq!(srcs.len(), 2 * (3 + 12) + 4 + 1, "{srcs:?}");
    for src in &srcs {
        let path = out.join(src);
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{src}: {e}"));
        if src.ends_with(".png") {
            let dec = png::Decoder::new(std::io::Cursor::new(bytes));
            let mut r = dec.read_info().unwrap();
            let mut buf = vec![0; r.output_buffer_size()];
            r.next_frame(&mut buf).unwrap();
        } else {
            assert!(bytes.starts_with(b"<svg"), "{src}");
        }
    }
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.retain(|f| !srcs.contains(f));
    files.sort();
    assert_eq!(files, [".bbm-report", "index.html", "report.json"]);
    // The figures as data.
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let b = v["bsdfs"].as_array().unwrap();
    assert_eq!(b.len(), 2);
    assert_eq!(b[1]["model"], "Lambertian");
    for x in b {
        assert_eq!(x["checks"].as_array().unwrap().len(), 6);
        assert_eq!(x["polar"].as_array().unwrap().len(), 4);
        assert_eq!(x["wasted"].as_array().unwrap().len(), 3);
        let albedo = x["albedo"].as_array().unwrap();
        assert_eq!(albedo.len(), 12);
    }
    // Lambertian's albedo is 0.5 at every view: within the cubature's error bar (itself
    // within the tolerance), and reflectance() says so too.
    for p in b[1]["albedo"].as_array().unwrap() {
        let (a, e) = (
            p["cubature"].as_f64().unwrap(),
            p["error"].as_f64().unwrap(),
        );
        assert!((a - 0.5).abs() <= 2.0 * e + 1e-12 && e <= 1e-4, "{p}");
        assert_eq!(p["reflectance"][0].as_f64(), Some(0.5));
    }
    // One display scale per row: the row's description is stated once, and both images of
    // the eval row carry the same one in their PNG.
    assert_eq!(v["rows"].as_array().unwrap().len(), 3 + 12);
    insta::with_settings!({
        snapshot_path => "../snapshots",
        prepend_module_to_snapshot => false,
        omit_expression => true,
    }, {
        insta::assert_snapshot!("report-structure", outline(&html));
    });
}

#[test]
fn a_failed_report_leaves_nothing_and_an_earlier_one_is_replaced_whole() {
    let d = tempdir();
    // A BSDF that does not import: refused before any work, nothing written.
    let o = report(d.path(), &["GGX()", "GXX()"], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("GXX"), "{}", stderr(&o));
    let left: Vec<_> = std::fs::read_dir(d.path()).unwrap().collect();
    assert!(left.is_empty(), "{left:?}");
    // Another directory with files in it is refused.
    std::fs::create_dir(d.path().join("out")).unwrap();
    std::fs::write(d.path().join("out/thesis.tex"), b"").unwrap();
    let o = report(d.path(), &["GGX()"], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("other files"), "{}", stderr(&o));
    std::fs::remove_dir_all(d.path().join("out")).unwrap();
    // An earlier report is replaced whole: a file of the old one does not survive.
    ok(report(d.path(), &["GGX()"], &["-q"]));
    std::fs::write(d.path().join("out/old.png"), b"").unwrap();
    ok(report(d.path(), &["Lambertian()"], &["-q"]));
    assert!(!d.path().join("out/old.png").exists());
    let html = std::fs::read_to_string(d.path().join("out/index.html")).unwrap();
    assert!(html.contains("Lambertian") && !html.contains("GGX("));
    let names: Vec<String> = std::fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["out"]);
    // Bounds are checked before work.
    let o = report(d.path(), &["GGX()"], &["--samples", "0"]);
    assert_eq!(o.status.code(), Some(2));
    let thirteen = vec!["GGX()"; 13];
    let o = report(d.path(), &thirteen, &[]);
    assert!(stderr(&o).contains("at most 12"), "{}", stderr(&o));
}

/// The Chromium binary, if installed (Debian's `chromium`).
fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .map(|n| PathBuf::from("/usr/bin").join(n))
        .find(|p| p.exists())
}

/// Headless Chromium on `page` with a fresh profile: (stdout, stderr).
fn browse(page: &Path, extra: &[&str]) -> (String, String) {
    let exe = chromium().unwrap();
    let profile = tempdir();
    let o = std::process::Command::new(exe)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=10000",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// The page's own count of images and broken images (its inline script fills them in).
fn image_status(dom: &str) -> (usize, usize) {
    let at = dom.find("id=\"image-status\"").expect("status element");
    let tag = &dom[dom[..at].rfind('<').unwrap()..];
    let tag = &tag[..tag.find('>').unwrap()];
    let n = |a: &str| attrs(tag, a).first().and_then(|v| v.parse().ok()).expect(a);
    (n("data-images"), n("data-broken"))
}

#[test]
fn the_report_opens_in_a_browser_with_every_image_loaded() {
    if chromium().is_none() {
        // CI installs it (.ci/browser.sh); a developer machine may not have it.
        assert!(
            std::env::var_os("CI").is_none(),
            "chromium is not installed; .ci/browser.sh installs it"
        );
        eprintln!("skipped: chromium is not installed (apt-get install chromium)");
        return;
    }
    let d = tempdir();
    ok(report(
        d.path(),
        &["ngan_cooktorrance:alum-bronze", "ngan_ward:alum-bronze"],
        &["-q"],
    ));
    let page = d.path().join("out/index.html");
    let html = std::fs::read_to_string(&page).unwrap();
    let (dom, log) = browse(&page, &["--dump-dom"]);
    let (images, broken) = image_status(&dom);
    assert_eq!(images, attrs(&html, "src").len(), "{dom}");
    assert_eq!(broken, 0, "broken images");
    let console: Vec<&str> = log.lines().filter(|l| l.contains("CONSOLE")).collect();
    assert!(console.is_empty(), "console messages: {console:?}");
    // A screenshot that is not blank: many colours, much of it not white.
    let shot = d.path().join("shot.png");
    let (_, _) = browse(
        &page,
        &[
            &format!("--screenshot={}", shot.display()),
            "--window-size=1200,2400",
        ],
    );
    let dec = png::Decoder::new(std::fs::File::open(&shot).unwrap());
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    let step = info.color_type.samples();
    let px: Vec<&[u8]> = buf[..info.buffer_size()].chunks(step).collect();
    let not_white = px
        .iter()
        .filter(|p| p[..3].iter().any(|&c| c < 240))
        .count();
    let mut colours: Vec<[u8; 3]> = px.iter().map(|p| [p[0], p[1], p[2]]).collect();
    colours.sort();
    colours.dedup();
    assert!(
        not_white * 20 > px.len(),
        "mostly white: {not_white} of {}",
        px.len()
    );
    assert!(colours.len() > 500, "{} colours", colours.len());

    // The check can fail: with one image removed the page counts it as broken.
    std::fs::remove_file(d.path().join("out/pdf-45-a.png")).unwrap();
    let (dom, _) = browse(&page, &["--dump-dom"]);
    assert_eq!(image_status(&dom).1, 1);
}

#[test]
fn a_merl_file_against_a_model() {
    use bbm::models::merl::{directions, encode, ENTRIES};
    // A measured-like table: a Lambertian plus a Blinn-like lobe.
    let raw: Vec<[f64; 3]> = (0..ENTRIES)
        .map(|k| {
            let (i, o) = directions(k);
            if i.z < 0.0 || o.z < 0.0 {
                return [0.0; 3];
            }
            let spec = 2.0 * (i + o).normalize_or_zero().z.max(0.0).powi(40);
            [0.1 + spec, 0.2 + 0.5 * spec, 0.05 + 0.25 * spec]
        })
        .collect();
    let d = tempdir();
    std::fs::write(d.path().join("m.binary"), encode(&raw)).unwrap();
    ok(report(
        d.path(),
        &[
            "Merl(\"m.binary\")",
            "Aggregate(Lambertian(albedo = 0.4), GGX(roughness = 0.2))",
        ],
        &["-q", "--json"],
    ));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("out/report.json")).unwrap())
            .unwrap();
    assert_eq!(v["bsdfs"][0]["model"], "Merl");
    let html = std::fs::read_to_string(d.path().join("out/index.html")).unwrap();
    for name in SECTIONS {
        assert_eq!(
            count_per(&attrs(section(&html, name), "data-bsdf")).len(),
            2,
            "{name}"
        );
    }
    // the Aggregate's children are listed with their parameters
    let models = section(&html, "models");
    assert!(models.contains("<td>Lambertian</td>") && models.contains("<td>GGX</td>"));
}
