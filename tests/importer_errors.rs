//! Every error (and warning) message of the importers, from the folder of bad inputs
//! `tests/data/bad/` (one bad input per file), as insta snapshots in `snapshots/`.
//!
//! `*.bsdf` files go through the string importer, `*.json` through the JSON importer, `*.fit`
//! files are opened as fit files and each material is loaded. A file named `warning_*` must
//! import, with warnings; every other file must fail.

use bbm::bsdf_arg::load_bsdf;
use bbm::importer::{BsdfImporter, Imported, JsonImporter, StringImporter};
use std::path::Path;

const BAD: &str = "tests/data/bad";

fn render(result: Result<Imported, impl std::fmt::Display>) -> (bool, String) {
    match result {
        Ok(i) => {
            let mut s = format!("imported: {}\n", i.bsdf);
            for w in &i.warnings {
                s += &w.to_string();
            }
            (true, s)
        }
        Err(e) => (false, e.to_string()),
    }
}

/// The list of known models grows as models land: snapshots show a placeholder for it, and
/// the test checks that the message lists exactly the registered models.
fn stable(text: &str) -> String {
    let reg = bbm::Registry::global().unwrap();
    let names: Vec<&str> = reg.names().collect();
    let line = format!("known models: {}", names.join(", "));
    if text.contains("known models:") {
        assert!(
            text.contains(&line),
            "the message must list every model:\n{text}"
        );
    }
    text.replace(&line, "known models: <every registered model, sorted>")
}

fn snapshot(name: &str, text: &str) {
    let text = &stable(text);
    insta::with_settings!({snapshot_path => "../snapshots", omit_expression => true}, {
        insta::assert_snapshot!(name, text);
    });
}

#[test]
fn every_bad_input_has_a_clear_message() {
    let mut files: Vec<_> = std::fs::read_dir(BAD)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(files.len() >= 40, "{} bad inputs", files.len());
    let mut problems = vec![];
    for path in files {
        let file = path.file_name().unwrap().to_str().unwrap().to_string();
        let rel = format!("{BAD}/{file}");
        let text = std::fs::read_to_string(&path).unwrap();
        let warning = file.starts_with("warning_");
        let out = match path.extension().and_then(|e| e.to_str()) {
            Some("bsdf") | Some("json") => {
                let importer: &dyn BsdfImporter = if file.ends_with(".json") {
                    &JsonImporter
                } else {
                    &StringImporter
                };
                let (ok, s) = render(importer.import(&text));
                if ok != warning || (warning && !s.contains("warning:")) {
                    problems.push(format!("{file}: unexpected result:\n{s}"));
                }
                format!("input:\n{text}\n{s}")
            }
            Some("fit") => match bbm::fits::open(&rel) {
                Err(e) => format!("{e}"),
                Ok(fit) => {
                    let mut s = String::new();
                    for entry in fit.entries() {
                        let arg = format!("{rel}:{}", entry.material);
                        s += &format!(
                            "--- {arg}\n{}\n",
                            render(load_bsdf(&arg, &StringImporter)).1
                        );
                    }
                    s
                }
            },
            _ => continue,
        };
        snapshot(&file.replace('.', "_"), &out);
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// Errors of the argument forms `NAME:MATERIAL`, `FILE.fit:MATERIAL` and `@FILE`.
#[test]
fn argument_forms_have_clear_messages() {
    let mut out = String::new();
    for arg in [
        "ngan_wrd:alum-bronze",
        "ngan_ward:bronze",
        "ngan_ward:gold",
        "tests/data/bad/missing.fit:gold",
        "/nowhere/ngan_ward.fit:gold",
        "@tests/data/bad/missing.bsdf",
        "@tests/data/bad/unknown_parameter.bsdf",
        "@tests/data/bad/warning_out_of_bounds.bsdf",
    ] {
        out += &format!("--- {arg}\n{}\n", render(load_bsdf(arg, &StringImporter)).1);
    }
    assert!(Path::new(BAD).join("unknown_parameter.bsdf").exists());
    snapshot("argument_forms", &out);
}
