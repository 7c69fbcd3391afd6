//! Property-based tests (proptest) of every reader of user input: the string and JSON
//! importers, the fit-file reader, the MERL reader and `bbm eval`'s line parser, fed random
//! inputs and random mutations of valid ones. Each must return (no panic), keep its memory
//! bounded (a counting allocator measures the peak of every call; inputs that declare huge
//! sizes are refused before allocating) and, on an error, say where the input went wrong: a
//! span inside the input (the diagnostics print line:column), the input line, or the byte
//! count or header field.
//!
//! The case counts keep the whole file well under a minute in the optimised test profile.

use bbm::fits::FitFile;
use bbm::importer::{BsdfImporter, JsonImporter, StringImporter};
use proptest::prelude::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::borrow::Cow;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The system allocator, counting the bytes live and their peak.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc(layout);
        if !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        System.dealloc(p, layout);
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Run `f` and return its result with the most memory it held at once beyond what was live
/// before (other tests of this binary run at the same time: their allocations count too, so
/// the bound leaves room for them).
fn peak_of<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let out = f();
    (out, PEAK.load(Ordering::Relaxed).saturating_sub(base))
}

/// What any call may hold at once: 64 MB plus 64 bytes per input byte.
fn memory_bound(input_len: usize) -> usize {
    (64 << 20) + 64 * input_len
}

const MODELS: &[&str] = &[
    "GGX(roughness = 0.2)",
    "Aggregate(Lambertian(albedo = [0.1, 0.2, 0.3]), GGX(albedo = 0.5, roughness = [0.1, 0.3], eta = 1.5))",
    "Scaled(scale = 2, bsdf = Phong(sharpness = 40))",
    "Bagher(alpha = 0.4, p = 0.64)",
    "NganWard(albedo = [0.0484, 0.0274, 0.0135], roughness = 0.0357)",
    "WalterDielectric(roughness = 0.3, eta = 1.5)",
];

const JSON: &[&str] = &[
    r#"{"model": "GGX", "roughness": 0.2}"#,
    r#"{"model": "Aggregate", "bsdfs": [{"model": "Lambertian", "albedo": [0.1, 0.2, 0.3]}, {"model": "GGX", "albedo": 0.5}]}"#,
    r#"{"model": "Phong", "sharpness": 40, "albedo": [0.5, 0.4, 0.3]}"#,
];

const FIT: &str = "# Ngan et al. 2005\nalum-bronze = NganWard(albedo = [0.0484, 0.0274, 0.0135], roughness = 0.0357)\n\ngold = Aggregate(Lambertian(albedo = 0.1), GGX(roughness = 0.2))  # note\n";

const EVAL: &[&str] = &[
    "0 0 1 0 0 1",
    "0.6 0 0.8 -0.6 0 0.8  # comment",
    "  0 0.6 0.8 0 0 1",
];

/// Edits of a text: (position fraction, operation, character).
fn edits() -> impl Strategy<Value = Vec<(f64, u8, char)>> {
    let ch = prop_oneof![
        Just('('),
        Just(')'),
        Just('['),
        Just(']'),
        Just('{'),
        Just('}'),
        Just(','),
        Just('='),
        Just('"'),
        Just(':'),
        Just('#'),
        Just('\n'),
        Just('-'),
        Just('e'),
        Just('9'),
        Just('.'),
        any::<char>(),
    ];
    prop::collection::vec((0.0..1.0f64, 0u8..3, ch), 1..6)
}

/// `text` with the edits applied (insert, delete or replace a character).
fn mutate(text: &str, edits: &[(f64, u8, char)]) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    for &(at, op, c) in edits {
        let i = ((at * chars.len() as f64) as usize).min(chars.len());
        match op {
            0 => chars.insert(i, c),
            1 if i < chars.len() => {
                chars.remove(i);
            }
            _ if i < chars.len() => chars[i] = c,
            _ => chars.push(c),
        }
    }
    chars.into_iter().collect()
}

fn random_text() -> impl Strategy<Value = String> {
    prop::collection::vec(any::<char>(), 0..200).prop_map(|v| v.into_iter().collect())
}

/// An importer's result is a model or an error whose span lies inside the text and whose
/// message prints its line:column.
fn check_import(importer: &dyn BsdfImporter, text: &str) -> Result<(), TestCaseError> {
    let (result, peak) = peak_of(|| importer.import(text));
    prop_assert!(
        peak <= memory_bound(text.len()),
        "{peak} bytes for {text:?}"
    );
    if let Err(e) = result {
        let d = &e.0;
        let span = d.span.ok_or_else(|| {
            TestCaseError::fail(format!("no location in the error for {text:?}: {e}"))
        })?;
        prop_assert!(
            span.start <= span.end && span.end <= text.len(),
            "span {span:?} outside {text:?}"
        );
        let (line, col) = d.line_col(span.start);
        let shown = e.to_string();
        prop_assert!(
            shown.contains(&format!("--> {line}:{col}")),
            "{text:?}: {shown}"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn string_importer_on_mutated_models(k in 0..MODELS.len(), e in edits()) {
        check_import(&StringImporter, &mutate(MODELS[k], &e))?;
    }

    #[test]
    fn string_importer_on_random_text(t in random_text()) {
        check_import(&StringImporter, &t)?;
    }

    #[test]
    fn json_importer_on_mutated_objects(k in 0..JSON.len(), e in edits()) {
        check_import(&JsonImporter, &mutate(JSON[k], &e))?;
    }

    #[test]
    fn json_importer_on_random_text(t in random_text()) {
        check_import(&JsonImporter, &t)?;
    }

    #[test]
    fn fit_file_reader_on_mutated_files(e in edits()) {
        let text = mutate(FIT, &e);
        let (result, peak) = peak_of(|| FitFile::parse("t.fit", Cow::Owned(text.clone()), false));
        prop_assert!(peak <= memory_bound(text.len()));
        match result {
            Err(e) => {
                let span = e.0.span.expect("a fit-file error has a span");
                prop_assert!(span.end <= text.len());
                let (line, col) = e.0.line_col(span.start);
                prop_assert!(e.to_string().contains(&format!("--> t.fit:{line}:{col}")), "{e}");
            }
            Ok(f) => {
                // Every entry imports or fails at a place inside the file.
                for entry in f.entries() {
                    if let Err(e) = f.import_entry(entry) {
                        let span = e.0.span.expect("an entry's error has a span");
                        prop_assert!(span.end <= text.len(), "{e}");
                        prop_assert!(e.to_string().contains("--> t.fit:"), "{e}");
                    }
                }
            }
        }
    }

    #[test]
    fn merl_reader_on_random_and_mutated_bytes(
        len in prop_oneof![0usize..64, Just(12 + 8), Just(bbm::models::merl::FILE_SIZE - 8)],
        dims in prop::array::uniform3(prop_oneof![Just(90u32), Just(180u32), any::<u32>()]),
        fill in any::<u8>(),
    ) {
        let mut bytes = vec![fill; len];
        for (k, d) in dims.iter().enumerate() {
            if bytes.len() >= 4 * k + 4 {
                bytes[4 * k..4 * k + 4].copy_from_slice(&d.to_le_bytes());
            }
        }
        let (result, peak) = peak_of(|| bbm::models::merl::decode(&bytes, "m.binary"));
        // Nothing of the table's size (1.4e6 × 3 doubles) is allocated for a wrong file.
        prop_assert!(peak <= memory_bound(bytes.len()).min(1 << 20), "{peak} bytes");
        let e = result.expect_err("none of these is a MERL file").to_string();
        prop_assert!(e.starts_with("m.binary: "), "{e}");
        prop_assert!(e.contains("bytes") || e.contains("header says"), "{e}");
    }

    #[test]
    fn eval_line_parser_on_mutated_lines(k in 0..EVAL.len(), e in edits(), number in 1usize..100_000) {
        let line = mutate(EVAL[k], &e);
        let (result, peak) = peak_of(|| bbm::tools::eval::parse_line(&line, number));
        prop_assert!(peak <= memory_bound(line.len()));
        if let Err(e) = result {
            prop_assert!(e.to_string().contains(&format!("input line {number}")), "{e}");
        }
    }

    #[test]
    fn eval_line_parser_on_random_text(t in random_text()) {
        if let Err(e) = bbm::tools::eval::parse_line(&t, 7) {
            prop_assert!(e.to_string().contains("input line 7"), "{e}");
        }
    }
}

#[test]
fn a_merl_file_larger_than_any_merl_file_is_refused_without_reading_it_all() {
    // `merl::load` read the whole file before checking its size: a 64 MB file (or
    // /dev/zero) was read into memory first.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.binary");
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(256 << 20).unwrap(); // sparse: 256 MB that take no disk
    let (result, peak) = peak_of(|| bbm::models::merl::load(&path));
    let e = result.unwrap_err().to_string();
    assert!(e.contains("too long"), "{e}");
    assert!(peak < 64 << 20, "{peak} bytes held to refuse it");
}

/// An importer with a planted defect: its errors have no location, or it holds 100 MB.
struct Planted {
    spanless: bool,
}

impl BsdfImporter for Planted {
    fn name(&self) -> &'static str {
        "planted"
    }
    fn parse(
        &self,
        text: &str,
    ) -> Result<bbm::importer::ast::ModelExpr, bbm::importer::ImportError> {
        let hog = if self.spanless {
            vec![]
        } else {
            vec![1u8; 100 << 20]
        };
        std::hint::black_box(&hog);
        let span = (!self.spanless).then(|| bbm::importer::Span::new(0, text.len()));
        Err(bbm::importer::Diagnostic::new("planted", text, span).into())
    }
    fn has_spans(&self) -> bool {
        true
    }
}

#[test]
fn the_checks_catch_planted_defects() {
    let e = check_import(&Planted { spanless: true }, "GGX()").unwrap_err();
    assert!(e.to_string().contains("no location"), "{e}");
    let e = check_import(&Planted { spanless: false }, "GGX()").unwrap_err();
    assert!(e.to_string().contains("bytes for"), "{e}");
    check_import(&StringImporter, "GGX(roughnes = 0.2)").unwrap();
}
