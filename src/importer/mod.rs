//! BSDF importers: text → model. Two syntaxes (BBM's string form and JSON) share one syntax
//! tree and one resolver, so every check and message is the same for both.

pub mod ast;
pub mod depth;
pub mod error;
pub mod json;
pub mod resolve;
pub mod string;

pub use error::{Diagnostic, ImportError, Span, Warning};

use crate::bsdf::{Bsdf, ModelError, ModelRegistration};
use crate::registry::Registry;

/// A model parsed from text, with the warnings raised on the way.
#[derive(Debug)]
pub struct Imported {
    pub bsdf: Box<dyn Bsdf>,
    pub warnings: Vec<Warning>,
}

/// A syntax for BSDF descriptions.
pub trait BsdfImporter: Sync {
    /// The name used by `--importer` and `BBM_DEFAULT_BSDF_IMPORTER`.
    fn name(&self) -> &'static str;
    /// Parse text into the shared syntax tree.
    fn parse(&self, text: &str) -> Result<ast::ModelExpr, ImportError>;
    /// Whether parse positions point into the text (for carets).
    fn has_spans(&self) -> bool;
    /// A name for the place in the text a span covers, added to messages (the JSON path).
    fn locate(&self, _text: &str, _span: Span) -> Option<String> {
        None
    }

    /// Parse and build a model.
    fn import(&self, text: &str) -> Result<Imported, ImportError> {
        let tree = self.parse(text)?;
        let registry = Registry::global()
            .map_err(|e| ImportError::from(Diagnostic::new(e.to_string(), text, None)))?;
        let mut r = resolve::Resolver::new(text, registry, self.has_spans());
        let annotate = |d: &mut Diagnostic| {
            if let Some(p) = d.span.and_then(|s| self.locate(text, s)) {
                d.message = format!("{} (at {p})", d.message);
            }
        };
        let bsdf = r.build(&tree).map_err(|ImportError(mut d)| {
            annotate(&mut d);
            ImportError(d)
        })?;
        let mut warnings = r.warnings;
        for w in &mut warnings {
            annotate(&mut w.0);
        }
        Ok(Imported { bsdf, warnings })
    }
}

/// BBM's string syntax (`grammar/bsdf.pest`).
pub struct StringImporter;
impl BsdfImporter for StringImporter {
    fn name(&self) -> &'static str {
        "string"
    }
    fn parse(&self, text: &str) -> Result<ast::ModelExpr, ImportError> {
        string::parse(text)
    }
    fn has_spans(&self) -> bool {
        true
    }
}

/// JSON objects `{"model": "...", ...}`.
pub struct JsonImporter;
impl BsdfImporter for JsonImporter {
    fn name(&self) -> &'static str {
        "json"
    }
    fn parse(&self, text: &str) -> Result<ast::ModelExpr, ImportError> {
        json::parse(text)
    }
    fn has_spans(&self) -> bool {
        true
    }
    fn locate(&self, text: &str, span: Span) -> Option<String> {
        json::path_at(text, span)
    }
}

/// Every importer, by name.
pub const IMPORTERS: &[&dyn BsdfImporter] = &[&StringImporter, &JsonImporter];

/// The environment variable that selects the importer at run time.
pub const IMPORTER_ENV: &str = "BBM_DEFAULT_BSDF_IMPORTER";

/// The importer compiled in as the default (cargo features `default-importer-*`).
pub const fn compiled_default() -> &'static str {
    if cfg!(all(
        feature = "default-importer-json",
        not(feature = "default-importer-string")
    )) {
        "json"
    } else {
        "string"
    }
}

/// An importer name that is not known.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown BSDF importer `{name}`{from} (known importers: string, json)")]
pub struct UnknownImporter {
    pub name: String,
    pub from: String,
}

/// Look up an importer by name.
pub fn importer_by_name(name: &str) -> Option<&'static dyn BsdfImporter> {
    IMPORTERS
        .iter()
        .copied()
        .find(|i| i.name().eq_ignore_ascii_case(name))
}

/// Choose the importer: `--importer` beats `BBM_DEFAULT_BSDF_IMPORTER`, which beats the
/// compiled-in default.
pub fn select_importer(
    flag: Option<&str>,
    env: Option<&str>,
) -> Result<&'static dyn BsdfImporter, UnknownImporter> {
    let (name, from) = match (flag, env) {
        (Some(f), _) => (f, " (from --importer)".to_string()),
        (None, Some(e)) if !e.is_empty() => (e, format!(" (from {IMPORTER_ENV})")),
        _ => (compiled_default(), String::new()),
    };
    importer_by_name(name.trim()).ok_or(UnknownImporter {
        name: name.to_string(),
        from,
    })
}

/// [`select_importer`] with `BBM_DEFAULT_BSDF_IMPORTER` read from the environment.
pub fn select_importer_from_env(
    flag: Option<&str>,
) -> Result<&'static dyn BsdfImporter, UnknownImporter> {
    let env = std::env::var(IMPORTER_ENV).ok();
    select_importer(flag, env.as_deref())
}

/// Import a model from a string with the default string importer (convenience for tests).
pub fn parse_bsdf(text: &str) -> Result<Box<dyn Bsdf>, ImportError> {
    StringImporter.import(text).map(|i| i.bsdf)
}

/// Build a model's example: a composite's [`ModelRegistration::example`] (a description the
/// importer reads), else the model with its default parameters (fails for a required
/// parameter).
pub fn build_example(m: &ModelRegistration) -> Result<Box<dyn Bsdf>, ModelError> {
    if m.example.is_empty() {
        return m.build_default();
    }
    parse_bsdf(m.example).map_err(|e| ModelError(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compiled_default_follows_the_cargo_feature() {
        // CI runs this once with the default features and once with
        // `--no-default-features --features default-importer-json`.
        let expected = if cfg!(feature = "default-importer-string") {
            "string"
        } else {
            "json"
        };
        assert_eq!(compiled_default(), expected);
        assert_eq!(select_importer(None, None).unwrap().name(), expected);
    }

    #[test]
    fn importer_selection_order() {
        assert_eq!(
            select_importer(Some("json"), Some("string"))
                .unwrap()
                .name(),
            "json"
        );
        assert_eq!(select_importer(None, Some("json")).unwrap().name(), "json");
        assert_eq!(
            select_importer(None, None).unwrap().name(),
            compiled_default()
        );
        let e = select_importer(None, Some("yaml"))
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("yaml") && e.contains(IMPORTER_ENV), "{e}");
        // The flag wins even over a bad environment value; a bad flag names the flag.
        assert_eq!(
            select_importer(Some("string"), Some("yaml"))
                .unwrap()
                .name(),
            "string"
        );
        let e = select_importer(Some("xml"), None)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("`xml`") && e.contains("--importer"), "{e}");
        assert!(e.contains("string, json"), "{e}");
        // An empty variable is unset; names are case-insensitive.
        assert_eq!(
            select_importer(None, Some("")).unwrap().name(),
            compiled_default()
        );
        assert_eq!(select_importer(None, Some("JSON")).unwrap().name(), "json");
    }

    #[test]
    fn the_environment_variable_is_read() {
        // The only test that touches this variable.
        std::env::set_var(IMPORTER_ENV, "json");
        let chosen = select_importer_from_env(None).map(|i| i.name());
        let flagged = select_importer_from_env(Some("string")).map(|i| i.name());
        std::env::set_var(IMPORTER_ENV, "nonsense");
        let bad = select_importer_from_env(None).is_err();
        std::env::remove_var(IMPORTER_ENV);
        assert_eq!(chosen, Ok("json"));
        assert_eq!(flagged, Ok("string"));
        assert!(bad);
        assert_eq!(
            select_importer_from_env(None).unwrap().name(),
            compiled_default()
        );
    }

    #[cfg(not(feature = "default-importer-json"))]
    #[test]
    fn compiled_default_is_string() {
        assert_eq!(compiled_default(), "string");
    }

    #[cfg(all(
        feature = "default-importer-json",
        not(feature = "default-importer-string")
    ))]
    #[test]
    fn compiled_default_is_json_with_its_feature() {
        assert_eq!(compiled_default(), "json");
        assert_eq!(select_importer(None, None).unwrap().name(), "json");
    }

    #[test]
    fn both_importers_build_the_same_model() {
        let s = StringImporter
            .import("Aggregate(Lambertian([0.1, 0.2, 0.3]), GGX(roughness = 0.25, eta = 1.5))")
            .unwrap();
        let j = JsonImporter
            .import(r#"{"model": "Aggregate", "models": [{"model": "Lambertian", "albedo": [0.1, 0.2, 0.3]}, {"model": "GGX", "eta": 1.5, "roughness": 0.25}]}"#)
            .unwrap();
        assert_eq!(s.bsdf.to_string(), j.bsdf.to_string());
        assert!(s.bsdf.to_string().contains("roughness = 0.25, eta = 1.5"));
    }
}
