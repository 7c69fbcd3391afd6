//! `bbm eval` end to end: its numbers agree with BBM's eval.tsv for the models on this build,
//! parse back to the library's values exactly, and malformed input is an error naming the line.

mod common;
#[path = "cli_support/mod.rs"]
mod support;

use bbm::{Component, TransportMode};
use std::collections::BTreeMap;
use support::*;

fn eval(bsdf: &str, flags: &[&str], input: &str) -> std::process::Output {
    let mut c = bbm();
    c.arg("eval").arg(bsdf).args(flags);
    run_with(c, input)
}

fn numbers(out: &str) -> Vec<Vec<f64>> {
    out.lines()
        .map(|l| l.split(' ').map(|t| t.parse::<f64>().unwrap()).collect())
        .collect()
}

#[test]
fn agrees_with_bbm_reference_rows() {
    let rows = common::read_reference("eval.tsv");
    let mut by_bsdf: BTreeMap<&str, Vec<&common::RefRow>> = BTreeMap::new();
    for r in &rows {
        let m = common::model_name(&r.bsdf);
        // the models every branch has; the full catalogue is tests/reference_eval.rs's job
        if (m == "GGX" || m == "Lambertian") && r.values.is_some() {
            by_bsdf.entry(&r.bsdf).or_default().push(r);
        }
    }
    assert!(by_bsdf.len() >= 6, "{}", by_bsdf.len());
    let deviations = common::read_deviations();
    let mut checked = 0;
    for (bsdf, rows) in by_bsdf {
        let input: String = rows
            .iter()
            .map(|r| {
                format!(
                    "{} {} {} {} {} {}\n",
                    r.wi.x, r.wi.y, r.wi.z, r.wo.x, r.wo.y, r.wo.z
                )
            })
            .collect();
        let runs = [
            ("eval", eval(bsdf, &[], &input)),
            ("diffuse", eval(bsdf, &["--component", "diffuse"], &input)),
            ("specular", eval(bsdf, &["--component", "specular"], &input)),
            ("importance", eval(bsdf, &["--unit", "importance"], &input)),
        ];
        for (k, (col, out)) in runs.iter().enumerate() {
            let out = ok(out.clone());
            let lines = numbers(&stdout(&out));
            assert_eq!(lines.len(), rows.len());
            for (r, l) in rows.iter().zip(&lines) {
                assert_eq!(l.len(), 7);
                let want = r.values.unwrap()[k];
                let got = bbm::Spectrum::new(l[0], l[1], l[2]);
                let model = common::model_name(bsdf);
                if !common::close_spectrum(got, want)
                    && !deviations.iter().any(|d| d.covers(model, bsdf, col))
                {
                    panic!("{bsdf} line {}: {col} {got:?} vs BBM {want:?}", r.line);
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 4 * 40, "{checked}");
}

#[test]
fn printed_numbers_are_the_library_values_exactly() {
    let bsdf = "GGX(albedo = [0.57418, 0.234276, 0.367318], roughness = 0.165582, eta = 1.34637)";
    let b = bbm::parse_bsdf(bsdf).unwrap();
    let pairs = [
        (
            [0.1, -0.2, 0.9746794344808963],
            [-0.1, 0.2, 0.9746794344808963],
        ),
        ([0.0, 0.0, 1.0], [0.6, 0.0, 0.8]),
        ([0.3, 0.4, -0.8660254037844386], [0.0, 0.0, 1.0]),
    ];
    let input: String = pairs
        .iter()
        .map(|(i, o)| {
            format!(
                "{:?} {:?} {:?} {:?} {:?} {:?}\n",
                i[0], i[1], i[2], o[0], o[1], o[2]
            )
        })
        .collect();
    for (unit, uflag) in [
        (TransportMode::Radiance, "radiance"),
        (TransportMode::Importance, "importance"),
    ] {
        let out = ok(eval(
            bsdf,
            &["--unit", uflag, "--component", "specular"],
            &input,
        ));
        for ((i, o), l) in pairs.iter().zip(numbers(&stdout(&out))) {
            let (wi, wo) = (bbm::math::DVec3::from(*i), bbm::math::DVec3::from(*o));
            let c = Component::SPECULAR;
            let e = b.eval(wi, wo, c, unit);
            let r = b.reflectance(wo, c, unit);
            let want = [
                e.0[0],
                e.0[1],
                e.0[2],
                b.pdf(wi, wo, c, unit),
                r.0[0],
                r.0[1],
                r.0[2],
            ];
            assert_eq!(l, want);
        }
    }
}

#[test]
fn blank_and_comment_lines_are_skipped() {
    let out = ok(eval(
        "Lambertian()",
        &[],
        "# header\n\n0 0 1 0 0 1\n   \n0 0 1 0 0 1 # again\n",
    ));
    assert_eq!(stdout(&out).lines().count(), 2);
}

#[test]
fn malformed_lines_are_errors_naming_the_line() {
    for (input, line, what) in [
        ("0 0 1 0 0 1\n\n0 0 1 0 0\n", "line 3", "found 5"),
        ("0 0 1 0 0 1 1\n", "line 1", "found 7"),
        ("# c\n0 0 one 0 0 1\n", "line 2", "`one`"),
    ] {
        let out = eval("Lambertian()", &[], input);
        assert_eq!(out.status.code(), Some(2));
        let e = stderr(&out);
        assert!(e.contains(line) && e.contains(what), "{e}");
    }
    let out = eval("Lambertian()", &["--unit", "sideways"], "");
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("sideways"));
}

#[test]
fn grad_prints_the_derivative_columns_named_in_a_header() {
    let input = "0.6 0 0.8 0 0.6 0.8\n0 0.28 0.96 0.6 0 0.8\n";
    let out = stdout(&ok(eval(
        "Aggregate(Lambertian(), GGX())",
        &["--grad"],
        input,
    )));
    let mut lines = out.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("# columns: eval_r"), "{header}");
    let names: Vec<&str> = header.split_whitespace().skip(2).collect();
    assert!(names.contains(&"d(eval_g)/d(GGX.roughness)"), "{header}");
    assert!(
        names.contains(&"d(pdf)/d(Lambertian.albedo[r])"),
        "{header}"
    );
    assert!(names.contains(&"d(eval_b)/d(wo.z)"), "{header}");
    let rows = numbers(&lines.collect::<Vec<_>>().join("\n"));
    assert_eq!(rows.len(), 2);
    assert!(rows.iter().all(|r| r.len() == names.len()));
    // The values are those of a plain run.
    let plain = numbers(&stdout(&ok(eval(
        "Aggregate(Lambertian(), GGX())",
        &[],
        input,
    ))));
    assert_eq!(rows[0][..7], plain[0][..]);
    // A model without derivatives (measured data) is an input error before any output.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flat.binary");
    let flat = bbm::parse_bsdf("Lambertian(albedo = 0.5)").unwrap();
    bbm::models::merl::write(&path, flat.as_ref()).unwrap();
    let out = eval(&format!("Merl(\"{}\")", path.display()), &["--grad"], input);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("has no derivatives"));
    assert!(out.stdout.is_empty());
}

/// The direction policy `bbm eval` shares with the Python methods (src/query.rs): a
/// non-unit, zero, NaN or infinite direction is refused naming its line, in or out alike (so
/// eval and pdf cannot disagree on it); a unit vector with a tiny or subnormal z is a valid
/// direction with finite values; a direction within 1e-3 of unit length is used as given.
#[test]
fn directions_follow_the_shared_policy() {
    for (input, what) in [
        (
            "0 0 2 0 0 1\n",
            "the in direction [0, 0, 2] is not a unit vector",
        ),
        (
            "0 0 1 0 0 1e-8\n",
            "the out direction [0, 0, 1e-8] is not a unit vector",
        ),
        ("0 0 5e-324 0 0 1\n", "is not a unit vector"),
        ("0 0 0 0 0 1\n", "a zero vector has no direction"),
        ("0 0 1 nan 0 1\n", "not a finite number"),
        ("inf 0 1 0 0 1\n", "not a finite number"),
    ] {
        let out = eval("GGX(roughness = 0.2)", &[], input);
        assert_eq!(out.status.code(), Some(2), "{input}");
        let e = stderr(&out);
        assert!(
            e.contains("input line 1") && e.contains(what),
            "{input}: {e}"
        );
    }
    let out = ok(eval(
        "WalterDielectric()",
        &[],
        "1 0 5e-324 0 0 1\n0 0 1 0 -1 -1e-310\n0.707 0 0.707 0 0 1\n",
    ));
    for row in numbers(&stdout(&out)) {
        assert!(row.iter().all(|v| v.is_finite()), "{row:?}");
    }
}
