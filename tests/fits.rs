//! Every one of the 1,302 materials of the shipped fit files (`models/fits/*.fit`, copies of
//! the published fits) loads, and evaluates to finite values (eval, pdf, sample, reflectance)
//! over a grid of direction pairs that includes the normal, grazing and below-horizon
//! directions. BBM itself fails on `bagher_sgd.fit` (numbers beyond FLT_MAX such as 1.6e109)
//! and gives NaN for every `ngan_lafortune.fit` entry.

mod common;

use bbm::fits::{shipped, shipped_names};
use std::collections::BTreeMap;

#[test]
fn the_shipped_fit_files_are_the_published_ones() {
    let names: Vec<&str> = shipped_names().collect();
    assert_eq!(names.len(), 14);
    let mut total = 0;
    for name in names {
        let file = common::data_dir()
            .join("../../models/fits")
            .join(format!("{name}.fit"));
        assert!(file.exists(), "{}", file.display());
        let f = shipped(name).unwrap();
        // Every non-comment, non-blank line is one material (no duplicates).
        let text = std::fs::read_to_string(&file).unwrap();
        let lines = text
            .lines()
            .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
            .count();
        assert_eq!(f.entries().len(), lines, "{name}");
        total += lines;
    }
    assert_eq!(total, 1302);
}

#[test]
fn every_fit_material_loads_and_is_finite_everywhere() {
    let dirs = bbm::testing::stress_directions(8, 0x5eed_f175);
    let pairs = bbm::testing::stress_pairs(&dirs);
    let mut failures: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut loaded = 0;
    let mut materials = 0;
    for name in shipped_names() {
        let f = shipped(name).unwrap();
        for e in f.entries() {
            materials += 1;
            let label = format!("{name}:{}", e.material);
            let model = common::specular_model_name(f.bsdf_string(e)).to_string();
            let imported = match f.import_entry(e) {
                Ok(i) => i,
                Err(err) => {
                    failures.entry(name.to_string()).or_default().push(format!(
                        "{label} ({model}) does not load: {}",
                        err.to_string()
                            .lines()
                            .take(2)
                            .collect::<Vec<_>>()
                            .join(" ")
                    ));
                    continue;
                }
            };
            loaded += 1;
            let bad = bbm::testing::non_finite(imported.bsdf.as_ref(), &pairs, &dirs, 3);
            for b in bad {
                failures
                    .entry(name.to_string())
                    .or_default()
                    .push(format!("{label}: {b}"));
            }
        }
    }
    eprintln!("{loaded} of {materials} fit materials loaded");
    if !failures.is_empty() {
        let mut msg = String::new();
        for (file, f) in &failures {
            msg += &format!("\n== {file}.fit: {} problems\n", f.len());
            for l in f.iter().take(4) {
                msg += &format!("   {l}\n");
            }
        }
        panic!("fit materials that fail:{msg}");
    }
    assert_eq!(materials, 1302);
}

#[test]
fn a_fit_file_on_disk_is_named_by_its_path() {
    use bbm::bsdf_arg::load_bsdf;
    use bbm::importer::JsonImporter;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mine.fit");
    std::fs::write(
        &path,
        "# my fits\nred = Lambertian([0.8, 0.1, 0.1])\nred = Lambertian(0.5)  # a duplicate: the first wins\n",
    )
    .unwrap();
    // Fit files use the string syntax whatever importer is selected.
    let b = load_bsdf(&format!("{}:red", path.display()), &JsonImporter).unwrap();
    assert_eq!(b.bsdf.to_string(), "Lambertian(albedo = [0.8, 0.1, 0.1])");
    let e = load_bsdf(&format!("{}:blue", path.display()), &JsonImporter)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no material `blue`"), "{e}");
}

#[test]
fn shipped_materials_need_no_path() {
    use bbm::bsdf_arg::load_bsdf;
    use bbm::importer::StringImporter;
    let f = shipped("ngan_ward").unwrap();
    let line = f.bsdf_string(f.get("alum-bronze").unwrap()).to_string();
    let by_name =
        load_bsdf("ngan_ward:alum-bronze", &StringImporter).unwrap_or_else(|e| panic!("{e}"));
    let by_string = bbm::parse_bsdf(&line).unwrap();
    assert_eq!(by_name.bsdf.to_string(), by_string.to_string());
}
