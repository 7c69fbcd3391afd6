//! The command-line forms of a BSDF argument: the description itself, `@FILE` (the
//! description is the file's contents, read with the selected importer) or
//! `FILE.fit:MATERIAL` / `NAME:MATERIAL` (a material of a fit file on disk or shipped with
//! bbm, see [`crate::fits`]; fit files always use the string syntax).
//!
//! One floor above the importer and the fit files, which it chooses between: the importer
//! reads descriptions and knows neither files nor fits.

use crate::error::Error;
use crate::importer::{BsdfImporter, ImportError, Imported};

/// Load a BSDF from a command-line argument with the given importer.
pub fn load_bsdf(arg: &str, importer: &dyn BsdfImporter) -> Result<Imported, Error> {
    if let Some(path) = arg.strip_prefix('@') {
        if path.trim().is_empty() {
            return Err(Error::Usage(
                "`@` needs a file name: `@FILE` reads the BSDF description from FILE".into(),
            ));
        }
        let text = std::fs::read_to_string(path).map_err(|e| match e.kind() {
            std::io::ErrorKind::InvalidData => Error::Input(format!(
                "{}: not UTF-8 text (a BSDF description is text)",
                crate::text::quote(path)
            )),
            _ => Error::io(path, e),
        })?;
        // A byte-order mark that an editor put at the start is no part of the description.
        let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
        let mut imported = importer.import(text).map_err(|ImportError(mut d)| {
            d.origin = Some(path.to_string());
            Error::Import(ImportError(d))
        })?;
        for w in &mut imported.warnings {
            w.0.origin = Some(path.to_string());
        }
        return Ok(imported);
    }
    if let Some((file, material)) = crate::fits::parse_reference(arg) {
        // `Name:` is a fit file without its material only if Name is a fit file.
        if !material.is_empty() || crate::fits::names_a_fit_file(file) {
            return crate::fits::load_reference(file, material);
        }
    }
    Ok(importer.import(arg)?)
}
