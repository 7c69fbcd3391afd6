//! The report's page: one self-contained HTML file (inline style, no scripts or fonts from
//! elsewhere) that shows the figures side by side, one column per BSDF. Every figure cell
//! carries `data-bsdf` (the column) and every row `data-row`, so tools and tests can find
//! them; a small inline script says on the page when an image failed to load.

use super::{Figures, Subject, WrittenRow};
use crate::bsdf::Bsdf;
use crate::tools::check::{CheckResult, Status};
use std::fmt::Write;

/// Text for HTML (element content and attribute values).
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

/// One parameter of a model (of the BSDF or one of its children).
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    pub model: String,
    pub name: String,
    pub value: String,
    pub default: String,
    pub bounds: String,
    pub description: String,
}

/// Every model of a BSDF tree, depth first.
fn models(b: &dyn Bsdf) -> Vec<&dyn Bsdf> {
    let mut v = vec![b];
    for c in b.children() {
        v.extend(models(c.as_ref()));
    }
    v
}

/// The parameters of every model in the BSDF, with the registry's defaults and bounds.
pub fn parameters(b: &dyn Bsdf) -> Vec<Param> {
    let reg = crate::registry::Registry::global().ok();
    let mut out = vec![];
    for m in models(b) {
        let specs = reg
            .and_then(|r| r.get(m.name()))
            .map_or(&[][..], |r| r.params);
        for (spec, value) in specs.iter().zip(m.param_values()) {
            out.push(Param {
                model: m.name().to_string(),
                name: spec.name.to_string(),
                value: value.to_string(),
                default: spec
                    .default
                    .as_ref()
                    .map_or("required".to_string(), |d| d.to_string()),
                bounds: crate::importer::resolve::bounds_text(spec).unwrap_or_default(),
                description: spec.description.to_string(),
            });
        }
    }
    out
}

/// `Model: paper` for every model in the BSDF that has a citation.
pub fn citations(b: &dyn Bsdf) -> Vec<String> {
    let reg = crate::registry::Registry::global().ok();
    let mut out: Vec<String> = vec![];
    for m in models(b) {
        if let Some(r) = reg.and_then(|r| r.get(m.name())) {
            let line = if r.citation.is_empty() {
                format!("{}: {}", r.name, r.description)
            } else {
                format!("{}: {}", r.name, r.citation)
            };
            if !out.contains(&line) {
                out.push(line);
            }
        }
    }
    out
}

/// A check's verdict: PASS, FAIL, or (when nothing failed but something could not be
/// judged) INCONCLUSIVE.
pub fn verdict(r: &CheckResult) -> &'static str {
    if r.passed() {
        "PASS"
    } else if r.criteria.iter().any(|c| c.status == Status::Fail) {
        "FAIL"
    } else {
        "INCONCLUSIVE"
    }
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em;color:#222;max-width:100%}\
h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}\
table{border-collapse:collapse}td,th{padding:4px 8px;vertical-align:top;text-align:left}\
table.grid td{text-align:center}table.lined td,table.lined th{border:1px solid #ddd}\
img{max-width:100%;height:auto}.note{color:#555;font-size:90%;max-width:60em}\
.PASS{color:#176a1a;font-weight:bold}.FAIL{color:#b00;font-weight:bold}\
.INCONCLUSIVE{color:#a60;font-weight:bold}code{font-size:90%}\
.swatch{display:inline-block;width:1em;height:.6em;margin-right:.3em}\
#image-status.bad{color:#b00;font-weight:bold}";

/// The inline script: count images that did not load and say so on the page.
const SCRIPT: &str = "window.addEventListener('load',function(){var im=document.images,bad=0;\
for(var i=0;i<im.length;i++){if(!(im[i].complete&&im[i].naturalWidth>0)){bad++;}}\
var s=document.getElementById('image-status');s.dataset.images=im.length;s.dataset.broken=bad;\
s.textContent=bad?bad+' of '+im.length+' images failed to load':'';if(bad){s.className='bad';}});";

/// The page.
pub fn page(
    subjects: &[Subject],
    f: &Figures,
    rows: &[WrittenRow],
    cfg: &super::ReportConfig,
    seed: u64,
) -> String {
    let mut h = String::new();
    let title: Vec<String> = subjects.iter().map(|s| s.arg.clone()).collect();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>bbm report: {}</title><style>{STYLE}</style></head>\n<body>\n\
         <h1>bbm report</h1>\n<p id=\"image-status\"></p>\n",
        esc(&title.join(", "))
    );
    let _ = writeln!(
        h,
        "<p class=\"note\">Made by bbm {} (seed {}). Columns are the BSDFs; every row of \
         images shares one display scale, so equal colours mean equal values across a row. \
         How to read the pictures: the bbm documentation, <code>docs/report.md</code>.</p>",
        env!("CARGO_PKG_VERSION"),
        seed
    );
    h.push_str(
        "<nav><a href=\"#models\">models</a> · <a href=\"#renders\">renders</a> · \
                <a href=\"#plots\">lat-long plots</a> · <a href=\"#polar\">polar plots</a> · \
                <a href=\"#albedo\">albedo</a> · <a href=\"#checks\">checks</a> · \
                <a href=\"#wasted\">wasted samples</a></nav>\n",
    );
    models_section(&mut h, subjects);
    image_sections(&mut h, subjects, rows, cfg);
    polar_section(&mut h, subjects);
    albedo_section(&mut h, subjects, f);
    checks_section(&mut h, subjects, f);
    wasted_section(&mut h, subjects, f);
    let _ = write!(h, "<script>{SCRIPT}</script>\n</body></html>\n");
    h
}

fn header_row(h: &mut String, subjects: &[Subject], corner: &str) {
    let _ = write!(h, "<tr><th>{}</th>", esc(corner));
    for (k, s) in subjects.iter().enumerate() {
        let _ = write!(
            h,
            "<th data-bsdf=\"{k}\"><span class=\"swatch\" style=\"background:{}\"></span>{}</th>",
            super::charts::css_colour(k),
            esc(&s.label())
        );
    }
    h.push_str("</tr>\n");
}

fn models_section(h: &mut String, subjects: &[Subject]) {
    h.push_str("<section id=\"models\"><h2>Models</h2>\n");
    for (k, s) in subjects.iter().enumerate() {
        let _ = write!(
            h,
            "<div data-bsdf=\"{k}\"><h3><span class=\"swatch\" style=\"background:{}\"></span>{}</h3>\
             <p><code>{}</code></p>",
            super::charts::css_colour(k),
            esc(&s.label()),
            esc(&s.string())
        );
        for c in citations(s.bsdf.as_ref()) {
            let _ = write!(h, "<p class=\"note\">{}</p>", esc(&c));
        }
        h.push_str(
            "<table class=\"lined\"><tr><th>model</th><th>parameter</th><th>value</th>\
                    <th>default</th><th>bounds</th><th>meaning</th></tr>\n",
        );
        for p in parameters(s.bsdf.as_ref()) {
            let _ = writeln!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(&p.model),
                esc(&p.name),
                esc(&p.value),
                esc(&p.default),
                esc(&p.bounds),
                esc(&p.description)
            );
        }
        h.push_str("</table></div>\n");
    }
    h.push_str("</section>\n");
}

fn image_row(h: &mut String, r: &WrittenRow) {
    let _ = write!(
        h,
        "<tr data-row=\"{}\"><th>{}<br><span class=\"note\">{}</span></th>",
        esc(&r.key),
        esc(&r.title),
        esc(&r.description)
    );
    for (k, file) in r.files.iter().enumerate() {
        let _ = write!(
            h,
            "<td data-bsdf=\"{k}\"><img src=\"{}\" width=\"{}\" height=\"{}\" alt=\"{} {}\"></td>",
            esc(file),
            r.size.0,
            r.size.1,
            esc(&r.title),
            super::letter(k)
        );
    }
    h.push_str("</tr>\n");
}

fn image_sections(
    h: &mut String,
    subjects: &[Subject],
    rows: &[WrittenRow],
    cfg: &super::ReportConfig,
) {
    let renders = super::LIGHTS.len();
    h.push_str(
        "<section id=\"renders\"><h2>Sphere renders</h2>\n<p class=\"note\">An orthographic \
         view of a sphere lit by a directional light from the right at the given angle from \
         the view (as <code>bbm render-sphere</code>): pixel = eval · cos θ<sub>in</sub>, \
         true colour, one exposure per row.</p>\n<table class=\"grid\">",
    );
    header_row(h, subjects, "light");
    for r in &rows[..renders] {
        image_row(h, r);
    }
    h.push_str("</table></section>\n");
    let _ = write!(
        h,
        "<section id=\"plots\"><h2>Lat-long plots</h2>\n<p class=\"note\">As <code>bbm plot</code> \
         ({} x {} pixels, {} samples per pixel): φ across from 0 to 360°, θ down from the \
         normal (0°) through the horizon (dashed, 90°) to 180°. eval is eval(ω, view) · cos θ_ω; \
         pdf the probability of each pixel; samples the fraction of draws landing in it. pdf \
         and samples share one colour scale per view, so for a sampler that follows its pdf \
         the two look alike and their difference is noise about zero (white); red where the \
         pdf exceeds the samples, blue where more samples land than the pdf says.</p>\n",
        cfg.plot_width,
        cfg.plot_width / 2,
        cfg.samples
    );
    for (v, chunk) in rows[renders..].chunks(4).enumerate() {
        let _ = write!(
            h,
            "<h3>view θ = {}°</h3><table class=\"grid\">",
            super::VIEWS_DEG[v]
        );
        header_row(h, subjects, "");
        for r in chunk {
            image_row(h, r);
        }
        h.push_str("</table>\n");
    }
    h.push_str("</section>\n");
}

fn polar_section(h: &mut String, subjects: &[Subject]) {
    h.push_str(
        "<section id=\"polar\"><h2>Polar plots</h2>\n<p class=\"note\">The plane of incidence \
         (BRDF Explorer's polar plot): the light at θi on the left (dashed), the view swept \
         from −90° to 90°, the radius eval · cos θi (mean of RGB); every BSDF on the same \
         axes, the circles labelled with their radius.</p>\n<div>",
    );
    for ti in super::polar::INCIDENCE_DEG {
        let _ = write!(
            h,
            "<img data-polar=\"{ti}\" src=\"{}\" width=\"420\" height=\"260\" alt=\"polar plot θi = {ti}°\">",
            super::polar_file(ti)
        );
    }
    h.push_str("</div><p>");
    for (k, s) in subjects.iter().enumerate() {
        let _ = write!(
            h,
            "<span data-bsdf=\"{k}\"><span class=\"swatch\" style=\"background:{}\"></span>{}</span> ",
            super::charts::css_colour(k),
            esc(&s.label())
        );
    }
    h.push_str("</p></section>\n");
}

fn albedo_section(h: &mut String, subjects: &[Subject], f: &Figures) {
    let _ = write!(
        h,
        "<section id=\"albedo\"><h2>Directional albedo</h2>\n<p class=\"note\">a(θ) = ∫ f(i, o) \
         |cos θi| di over the sphere for the view o at θ (mean of RGB): the deterministic \
         adaptive cubature of the check engine with its error estimate (solid, error bars), \
         and the model's <code>reflectance()</code> approximation (dashed).</p>\n\
         <img src=\"{}\" width=\"560\" height=\"360\" alt=\"directional albedo\">\n\
         <table class=\"lined\"><tr><th>θ</th>",
        super::ALBEDO_FILE
    );
    for (k, s) in subjects.iter().enumerate() {
        let _ = write!(
            h,
            "<th data-bsdf=\"{k}\" colspan=\"2\">{}<br>cubature ± error · reflectance()</th>",
            esc(&s.label())
        );
    }
    h.push_str("</tr>\n");
    for (i, theta) in super::albedo::THETAS_DEG.iter().enumerate() {
        let _ = write!(h, "<tr><td>{theta}°</td>");
        for (k, a) in f.albedo.iter().enumerate() {
            let p = &a[i];
            let _ = write!(
                h,
                "<td data-bsdf=\"{k}\">{:.5} ± {:.1e}{}</td><td>{:.5}</td>",
                p.cubature,
                p.error,
                if p.converged { "" } else { " (not converged)" },
                p.reflectance_mean()
            );
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table></section>\n");
}

fn checks_section(h: &mut String, subjects: &[Subject], f: &Figures) {
    h.push_str(
        "<section id=\"checks\"><h2>Checks</h2>\n<p class=\"note\">The verdicts of <code>bbm \
         check all</code> with their key figures (how each check works: \
         <code>docs/checks.md</code>); the full output of each check below.</p>\n\
         <table class=\"lined\">",
    );
    header_row(h, subjects, "check");
    let names: Vec<&str> = f
        .checks
        .first()
        .map(|c| c.iter().map(|r| r.check).collect())
        .unwrap_or_default();
    for (i, name) in names.iter().enumerate() {
        let _ = write!(h, "<tr data-row=\"{}\"><th>{}</th>", esc(name), esc(name));
        for (k, reports) in f.checks.iter().enumerate() {
            if let Some(r) = reports.get(i) {
                let v = verdict(r);
                let _ = write!(
                    h,
                    "<td data-bsdf=\"{k}\"><span class=\"{v}\">{v}</span> {}</td>",
                    esc(&r.summary)
                );
            }
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
    for (k, reports) in f.checks.iter().enumerate() {
        let _ = write!(
            h,
            "<details data-bsdf=\"{k}\"><summary>{}: full output</summary><pre>",
            esc(&subjects[k].label())
        );
        for r in reports {
            let _ = write!(h, "== {} ==\n{}", esc(r.check), esc(&r.text()));
        }
        h.push_str("</pre></details>\n");
    }
    h.push_str("</section>\n");
}

fn wasted_section(h: &mut String, subjects: &[Subject], f: &Figures) {
    h.push_str(
        "<section id=\"wasted\"><h2>Wasted samples</h2>\n<p class=\"note\">The fraction of \
         the sampler's draws that give no direction or one below the horizon (component All), \
         at each view: effort a renderer spends for nothing.</p>\n<table class=\"lined\">",
    );
    header_row(h, subjects, "view");
    for (i, v) in super::VIEWS_DEG.iter().enumerate() {
        let _ = write!(h, "<tr><th>θ = {v}°</th>");
        for (k, w) in f.wasted.iter().enumerate() {
            let x = &w[i];
            let _ = write!(
                h,
                "<td data-bsdf=\"{k}\">{:.2} % <span class=\"note\">({} none, {} below, of {})</span></td>",
                100.0 * x.fraction(),
                x.none,
                x.below,
                x.draws
            );
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table></section>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped() {
        assert_eq!(
            esc("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }

    #[test]
    fn parameters_walk_aggregates_with_registry_defaults() {
        let b =
            crate::parse_bsdf("Aggregate(Lambertian(albedo = 0.3), GGX(roughness = 0.2))").unwrap();
        let p = parameters(b.as_ref());
        let rough = p.iter().find(|p| p.name == "roughness").unwrap();
        assert_eq!((rough.model.as_str(), rough.value.as_str()), ("GGX", "0.2"));
        assert!(
            !rough.default.is_empty() && !rough.bounds.is_empty(),
            "{rough:?}"
        );
        let lambert = p.iter().find(|p| p.model == "Lambertian").unwrap();
        assert!(lambert.value.contains("0.3"), "{lambert:?}");
        let c = citations(b.as_ref());
        assert!(c.iter().any(|c| c.starts_with("GGX: ")), "{c:?}");
    }
}
