//! Fit files: published fits of analytic models to the MERL materials (`models/fits/*.fit`,
//! shipped inside the binary), and the `FILE.fit:MATERIAL` / `NAME:MATERIAL` syntax that names
//! one of their materials anywhere a BSDF is accepted.
//!
//! Format (BBM's `io/fit.h`): text, one entry per line, `<material> = <BSDF string>`.
//! `#` starts a comment that runs to the end of the line (everything from the first `#` is
//! dropped, as BBM does); blank lines are skipped. The line is split at its **first** `=`;
//! material name and BSDF string are trimmed. When a material name occurs twice, the **first**
//! entry wins (BBM's `std::map::emplace`), so a file means the same in bbm and in BBM. A
//! non-blank line without `=`, or with an empty name or string, is an error naming the file
//! and line. The BSDF strings always use the string syntax, whatever importer is selected.
//!
//! Naming a fit file: a name without `.fit` (`ngan_ward`) is one of the shipped files
//! ([`SHIPPED`]); a path ending in `.fit` is read from disk.

use crate::error::Error;
use crate::importer::{BsdfImporter, Diagnostic, ImportError, Imported, Span, StringImporter};
use std::borrow::Cow;
use std::collections::HashMap;
use std::ops::Range;

/// The fit files shipped with bbm: (name, contents).
pub const SHIPPED: &[(&str, &str)] = &[
    ("bagher_sgd", include_str!("../models/fits/bagher_sgd.fit")),
    (
        "low_ashikhminshirley_E1",
        include_str!("../models/fits/low_ashikhminshirley_E1.fit"),
    ),
    (
        "low_ashikhminshirley_E2",
        include_str!("../models/fits/low_ashikhminshirley_E2.fit"),
    ),
    (
        "low_cooktorrance_E1",
        include_str!("../models/fits/low_cooktorrance_E1.fit"),
    ),
    (
        "low_cooktorrance_E2",
        include_str!("../models/fits/low_cooktorrance_E2.fit"),
    ),
    (
        "low_lowmicrofacet_E2",
        include_str!("../models/fits/low_lowmicrofacet_E2.fit"),
    ),
    (
        "low_lowsmooth_E2",
        include_str!("../models/fits/low_lowsmooth_E2.fit"),
    ),
    (
        "ngan_ashikhminshirley",
        include_str!("../models/fits/ngan_ashikhminshirley.fit"),
    ),
    (
        "ngan_blinnphong",
        include_str!("../models/fits/ngan_blinnphong.fit"),
    ),
    (
        "ngan_cooktorrance",
        include_str!("../models/fits/ngan_cooktorrance.fit"),
    ),
    ("ngan_he", include_str!("../models/fits/ngan_he.fit")),
    (
        "ngan_lafortune",
        include_str!("../models/fits/ngan_lafortune.fit"),
    ),
    ("ngan_ward", include_str!("../models/fits/ngan_ward.fit")),
    (
        "ngan_wardduer",
        include_str!("../models/fits/ngan_wardduer.fit"),
    ),
];

/// One material of a fit file.
#[derive(Clone, Debug, PartialEq)]
pub struct FitEntry {
    pub material: String,
    /// 1-based line number in the file.
    pub line: usize,
    /// Byte range of the BSDF string in the file's text.
    range: Range<usize>,
}

/// A parsed fit file.
#[derive(Clone, Debug)]
pub struct FitFile {
    /// The name used in messages: the shipped name or the path as given.
    pub name: String,
    /// True for a file shipped with bbm.
    pub shipped: bool,
    text: Cow<'static, str>,
    /// The comment lines (without `#`), e.g. the source paper.
    pub comments: Vec<String>,
    entries: Vec<FitEntry>,
    /// Material name to its index in `entries`: finding a material (and refusing a repeated
    /// one while parsing) costs the same in a file of 100 materials as in one of 10^6.
    index: HashMap<String, usize>,
}

/// Split `FILE:MATERIAL` (a fit reference) from a BSDF argument; `None` for anything that
/// looks like a BSDF description (contains `(`, `{`, `[` or a quote) or has no `:`. The
/// material may be empty (`ngan_ward:`), to be asked for by [`load_reference`].
pub fn parse_reference(arg: &str) -> Option<(&str, &str)> {
    let arg = arg.trim();
    if arg.contains(['(', '{', '[', '"', '\'']) || arg.starts_with('@') {
        return None;
    }
    let (file, material) = arg.rsplit_once(':')?;
    let (file, material) = (file.trim(), material.trim());
    (!file.is_empty()).then_some((file, material))
}

/// Whether `file` names a fit file: a path ending in `.fit` or a shipped file's name.
pub fn names_a_fit_file(file: &str) -> bool {
    file.ends_with(".fit") || shipped_names().any(|n| n == file)
}

/// Names of the shipped fit files.
pub fn shipped_names() -> impl Iterator<Item = &'static str> {
    SHIPPED.iter().map(|(n, _)| *n)
}

/// A shipped fit file by name (without `.fit`).
pub fn shipped(name: &str) -> Option<FitFile> {
    SHIPPED.iter().find(|(n, _)| *n == name).map(|(n, text)| {
        FitFile::parse(n, Cow::Borrowed(*text), true).expect("shipped fit files are well formed")
    })
}

/// Open a fit file: a path ending in `.fit` is read from disk, any other name is a shipped
/// file.
pub fn open(file: &str) -> Result<FitFile, Error> {
    if file.ends_with(".fit") {
        let text = match std::fs::read_to_string(file) {
            Ok(t) => t,
            Err(e) => {
                let stem = std::path::Path::new(file)
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .unwrap_or("");
                if e.kind() == std::io::ErrorKind::NotFound && shipped(stem).is_some() {
                    return Err(ImportError::from(
                        Diagnostic::new(
                            format!("cannot read fit file `{}`: {e}", crate::text::quote(file)),
                            "",
                            None,
                        )
                        .with_help(format!(
                            "bbm ships this file: name it without `.fit`, e.g. `{stem}:MATERIAL`"
                        )),
                    )
                    .into());
                }
                return Err(Error::io(file, e));
            }
        };
        return Ok(FitFile::parse(file, Cow::Owned(text), false)?);
    }
    shipped(file)
        .ok_or_else(|| {
            let mut d = Diagnostic::new(
                format!("unknown fit file `{}`", crate::text::quote(file)),
                "",
                None,
            );
            if let Some(s) = crate::registry::suggest(file, shipped_names()).first() {
                d = d.with_help(format!("did you mean `{s}`?"));
            }
            d.with_help(format!(
                "shipped fit files: {}",
                shipped_names().collect::<Vec<_>>().join(", ")
            ))
            .with_help("a path ending in `.fit` reads a fit file from disk")
            .into()
        })
        .map_err(|e: ImportError| e.into())
}

/// Load `FILE:MATERIAL` (see [`parse_reference`]).
pub fn load_reference(file: &str, material: &str) -> Result<Imported, Error> {
    open(file)?.import(material)
}

impl FitFile {
    /// Parse a fit file's text. `name` is used in messages.
    pub fn parse(
        name: &str,
        text: Cow<'static, str>,
        shipped: bool,
    ) -> Result<FitFile, ImportError> {
        let origin = Self::origin_of(name, shipped);
        let mut comments = vec![];
        let mut entries: Vec<FitEntry> = vec![];
        let mut index: HashMap<String, usize> = HashMap::new();
        let mut offset = 0;
        for (i, raw) in text.split_inclusive('\n').enumerate() {
            let start = offset;
            offset += raw.len();
            let line = raw.trim_end_matches(['\n', '\r']);
            let content = match line.find('#') {
                Some(h) => {
                    comments.push(line[h + 1..].trim().to_string());
                    &line[..h]
                }
                None => line,
            };
            if content.trim().is_empty() {
                continue;
            }
            let fail = |msg: &str, at: Range<usize>, help: &str| -> ImportError {
                Diagnostic::new(msg, &*text, Some(Span::new(at.start, at.end)))
                    .with_origin(origin.clone())
                    .with_help(help)
                    .into()
            };
            let lead = content.len() - content.trim_start().len();
            let whole = start + lead..start + content.trim_end().len();
            let Some(eq) = content.find('=') else {
                return Err(fail(
                    "expected `material = BSDF string`",
                    whole,
                    "every line of a fit file is a material name, `=` and a BSDF string",
                ));
            };
            let key = content[..eq].trim();
            let value = &content[eq + 1..];
            let vlead = value.len() - value.trim_start().len();
            let vstart = start + eq + 1 + vlead;
            let range = vstart..vstart + value.trim().len();
            if key.is_empty() {
                return Err(fail(
                    "missing material name before `=`",
                    start + eq..start + eq + 1,
                    "write `material = BSDF string`",
                ));
            }
            if range.is_empty() {
                return Err(fail(
                    &format!(
                        "missing BSDF string for material `{}`",
                        crate::text::quote(key)
                    ),
                    start + eq..start + eq + 1,
                    "write `material = BSDF string`",
                ));
            }
            // The first entry of a material name wins, as in BBM.
            if index.contains_key(key) {
                continue;
            }
            index.insert(key.to_string(), entries.len());
            entries.push(FitEntry {
                material: key.to_string(),
                line: i + 1,
                range,
            });
        }
        Ok(FitFile {
            name: name.to_string(),
            shipped,
            text,
            comments,
            entries,
            index,
        })
    }

    fn origin_of(name: &str, shipped: bool) -> String {
        if shipped {
            format!("{name}.fit")
        } else {
            name.to_string()
        }
    }

    /// The materials, in file order.
    pub fn entries(&self) -> &[FitEntry] {
        &self.entries
    }

    /// The entry of a material.
    pub fn get(&self, material: &str) -> Option<&FitEntry> {
        self.index.get(material).map(|&i| &self.entries[i])
    }

    /// The BSDF string of an entry.
    pub fn bsdf_string(&self, entry: &FitEntry) -> &str {
        &self.text[entry.range.clone()]
    }

    /// Import a material's model. Errors and warnings point into the fit file (file name,
    /// line and column of the culprit).
    pub fn import(&self, material: &str) -> Result<Imported, Error> {
        if material.is_empty() {
            return Err(self.which_material().into());
        }
        let entry = self.get(material).ok_or_else(|| {
            let mut d = Diagnostic::new(
                format!(
                    "no material `{}` in fit file `{}`",
                    crate::text::quote(material),
                    self.name
                ),
                "",
                None,
            );
            let names = || self.entries.iter().map(|e| e.material.as_str());
            let lower = material.to_ascii_lowercase();
            let near: Vec<&str> = match crate::registry::suggest(material, names()).first() {
                Some(s) => vec![s],
                // No near miss: materials whose name contains the query (`bronze`).
                None => names()
                    .filter(|n| n.to_ascii_lowercase().contains(&lower))
                    .take(5)
                    .collect(),
            };
            if !near.is_empty() {
                let list: Vec<String> = near.iter().map(|n| format!("`{n}`")).collect();
                d = d.with_help(format!("did you mean {}?", list.join(" or ")));
            }
            ImportError::from(d.with_help(format!(
                "`bbm list --fits {}` lists its {} materials",
                self.name,
                self.entries.len()
            )))
        })?;
        self.import_entry(entry).map_err(Error::from)
    }

    /// The error for `FILE:` without a material: which one, with examples.
    fn which_material(&self) -> ImportError {
        let some: Vec<String> = self
            .entries
            .iter()
            .take(4)
            .map(|e| format!("`{}:{}`", self.name, e.material))
            .collect();
        Diagnostic::new(
            format!("which material of fit file `{}`?", self.name),
            "",
            None,
        )
        .with_help(format!(
            "name one after the colon, e.g. {} (it has {})",
            some.join(", "),
            self.entries.len()
        ))
        .with_help(format!("`bbm list --fits {}` lists them all", self.name))
        .into()
    }

    /// Import one entry (see [`FitFile::import`]).
    pub fn import_entry(&self, entry: &FitEntry) -> Result<Imported, ImportError> {
        let origin = Self::origin_of(&self.name, self.shipped);
        // One shared copy of the file's text for all the entry's diagnostics.
        let text = std::cell::OnceCell::new();
        let relocate = |mut d: Diagnostic| -> Diagnostic {
            d.source = text
                .get_or_init(|| std::sync::Arc::<str>::from(&*self.text))
                .clone();
            d.span = d
                .span
                .map(|s| Span::new(s.start + entry.range.start, s.end + entry.range.start));
            d.origin = Some(origin.clone());
            d
        };
        let mut imported = StringImporter
            .import(self.bsdf_string(entry))
            .map_err(|ImportError(d)| ImportError::from(relocate(*d)))?;
        for w in &mut imported.warnings {
            w.0 = relocate(std::mem::replace(&mut w.0, Diagnostic::new("", "", None)));
        }
        Ok(imported)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn references_are_told_apart_from_descriptions() {
        assert_eq!(
            parse_reference("ngan_ward:alum-bronze"),
            Some(("ngan_ward", "alum-bronze"))
        );
        assert_eq!(
            parse_reference("dir/my.fit:gold"),
            Some(("dir/my.fit", "gold"))
        );
        assert_eq!(
            parse_reference("C:\\x\\my.fit:gold"),
            Some(("C:\\x\\my.fit", "gold"))
        );
        assert_eq!(parse_reference("GGX(roughness = 0.2)"), None);
        assert_eq!(parse_reference("Merl(\"a:b\")"), None);
        assert_eq!(parse_reference("{\"model\": \"GGX\"}"), None);
        assert_eq!(parse_reference("ngan_ward:"), Some(("ngan_ward", "")));
        assert_eq!(parse_reference(":x"), None);
        assert_eq!(parse_reference("@f:x"), None);
    }

    #[test]
    fn every_shipped_file_parses_with_its_material_count() {
        let mut total = 0;
        for name in shipped_names() {
            let f = shipped(name).unwrap();
            let n = f.entries().len();
            assert!(n == 86 || n == 100, "{name}: {n}");
            assert!(!f.comments.is_empty(), "{name}");
            total += n;
        }
        assert_eq!(total, 1302);
    }

    #[test]
    fn first_entry_wins_and_comments_are_dropped() {
        let text =
            "# header\n\na = Lambertian(0.1) # note = x\n a = Lambertian(0.2)\nb=Lambertian()\n";
        let f = FitFile::parse("t.fit", Cow::Owned(text.into()), false).unwrap();
        let names: Vec<_> = f.entries().iter().map(|e| e.material.as_str()).collect();
        assert_eq!(names, ["a", "b"]);
        assert_eq!(f.bsdf_string(&f.entries()[0]), "Lambertian(0.1)");
        assert_eq!(f.entries()[0].line, 3);
        assert_eq!(f.bsdf_string(&f.entries()[1]), "Lambertian()");
        assert_eq!(f.comments, ["header", "note = x"]);
    }

    #[test]
    fn a_file_of_100000_materials_parses_and_finds_each() {
        // Finding repeated names by scanning every earlier entry made this ~5·10^9 string
        // comparisons (minutes); with the index it is one hash per line.
        let n = 100_000;
        let mut text = String::from("# big\n");
        for i in 0..n {
            text += &format!("m{i} = Lambertian(albedo = 0.{})\n", 1 + i % 9);
        }
        text += "m7 = Lambertian(albedo = 0.9)\n";
        let f = FitFile::parse("big.fit", Cow::Owned(text), false).unwrap();
        assert_eq!(f.entries().len(), n);
        assert_eq!(f.get("m7").unwrap().line, 9, "the first m7 wins");
        assert_eq!(f.get("m99999").unwrap().line, n + 1);
        assert!(f.get("m100000").is_none());
    }

    #[test]
    fn malformed_lines_name_file_and_line() {
        for (text, msg, at) in [
            (
                "a = Lambertian()\nnonsense\n",
                "expected `material = BSDF string`",
                "2:1",
            ),
            ("  = Lambertian()\n", "missing material name", "1:3"),
            (
                "x =   # nothing\n",
                "missing BSDF string for material `x`",
                "1:3",
            ),
        ] {
            let e = FitFile::parse("t.fit", Cow::Owned(text.into()), false)
                .unwrap_err()
                .to_string();
            assert!(e.contains(msg), "{e}");
            assert!(e.contains(&format!("--> t.fit:{at}")), "{e}");
        }
    }

    #[test]
    fn errors_inside_an_entry_point_at_the_file_line_and_column() {
        let text = "# c\nok = Lambertian()\nbad = Lambertian(albdo = 0.2)\n";
        let f = FitFile::parse("t.fit", Cow::Owned(text.into()), false).unwrap();
        assert!(f.import("ok").is_ok());
        let e = f.import("bad").unwrap_err().to_string();
        assert!(e.contains("--> t.fit:3:18"), "{e}");
        assert!(e.contains("3 | bad = Lambertian(albdo = 0.2)"), "{e}");
        let e = f.import("bax").unwrap_err().to_string();
        assert!(
            e.contains("no material `bax`") && e.contains("did you mean `bad`?"),
            "{e}"
        );
        let e = open("ngan_ward")
            .unwrap()
            .import("bronze")
            .unwrap_err()
            .to_string();
        assert!(e.contains("did you mean `alum-bronze`?"), "{e}");
    }

    #[test]
    fn shipped_names_and_unknown_files() {
        let f = open("ngan_ward").unwrap();
        assert!(f.shipped && f.get("alum-bronze").is_some());
        assert!(f
            .bsdf_string(f.get("alum-bronze").unwrap())
            .contains("NganWard(albedo"));
        let e = open("ngan_wrd").unwrap_err().to_string();
        assert!(e.contains("unknown fit file `ngan_wrd`"), "{e}");
        assert!(e.contains("did you mean `ngan_ward`?"), "{e}");
        assert!(
            e.contains("bagher_sgd") && e.contains("ngan_wardduer"),
            "{e}"
        );
        let e = open("/nonexistent/ngan_ward.fit").unwrap_err().to_string();
        assert!(e.contains("`ngan_ward:MATERIAL`"), "{e}");
    }
}
