//! `bbm list`: the model catalogue and the fit files.
//!
//! * `bbm list`: every model, with its one-line description and its parameters (default and
//!   bounds);
//! * `bbm list NAME`: one model in detail (each parameter's kind, default, bounds, tags and
//!   description; the paper);
//! * `bbm list --fits`: the fit files shipped with bbm; `bbm list --fits FILE`: the materials
//!   of a fit file (a shipped name such as `ngan_ward`, or a path ending in `.fit`).

use crate::error::{Error, Result};
use crate::importer::resolve::bounds_text;
use crate::importer::{Diagnostic, ImportError};
use crate::params::ParamSpec;
use crate::registry::{ModelRegistration, Registry};
use std::io::Write;

/// What `bbm list` lists: one model in detail (`name`), the materials of a fit file (`fits`:
/// a shipped name or a path ending in `.fit`; `Some("")`: the shipped fit files), or, with
/// neither, every model.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ListOptions {
    pub name: Option<String>,
    pub fits: Option<String>,
}

/// The name of [`ListOptions`] from when the tool took the clap arguments (kept for the
/// code that names it so).
pub type ListArgs = ListOptions;

impl ListOptions {
    /// A model name and a fit file at once is an error.
    pub fn validate(&self) -> Result<()> {
        if self.name.is_some() && self.fits.is_some() {
            return Err(Error::Usage(
                "give either a model name or --fits, not both".into(),
            ));
        }
        Ok(())
    }
}

/// Print the listing to `out`.
pub fn run(options: &ListOptions, out: &mut dyn Write) -> Result<()> {
    options.validate()?;
    let text = match (&options.fits, &options.name) {
        (Some(f), _) if f.is_empty() => list_fit_files(),
        (Some(f), _) => list_fit(f)?,
        (None, Some(n)) => describe_model(Registry::global()?, n)?,
        (None, None) => list_models(Registry::global()?),
    };
    out.write_all(text.as_bytes())
        .map_err(crate::console::output_error)
}

/// `bbm list`: one block per model.
pub fn list_models(reg: &Registry) -> String {
    let mut s = String::new();
    for m in reg.models() {
        s += &format!("{}: {}\n", m.name, m.description);
        if m.takes_children {
            s += &format!("    (models...)  e.g. {}\n", example(m));
        }
        let width = m.params.iter().map(|p| p.name.len()).max().unwrap_or(0);
        for p in m.params {
            s += &format!(
                "    {:<width$}  {}\n",
                p.name,
                default_and_bounds(p),
                width = width
            );
        }
    }
    s += &format!(
        "\n{} models. `bbm list NAME` describes one; `bbm list --fits` lists the fit files.\n",
        reg.models().len()
    );
    s
}

fn default_and_bounds(p: &ParamSpec) -> String {
    let d = match &p.default {
        Some(d) if d.is_computed() => "computed when not given".into(),
        Some(d) => format!("= {d}"),
        None => "(required)".into(),
    };
    match bounds_text(p) {
        Some(b) => format!("{d}  in {b}"),
        None => d,
    }
}

fn example(m: &ModelRegistration) -> String {
    if m.takes_children {
        return if m.example.is_empty() {
            format!("{}(Lambertian(), GGX(roughness = 0.2))", m.name)
        } else {
            m.example.to_string()
        };
    }
    let args: Vec<String> = m
        .params
        .iter()
        .filter_map(|p| match &p.default {
            Some(d) if d.is_computed() => None,
            Some(d) => Some(format!("{} = {d}", p.name)),
            None => Some(format!("{} = \"...\"", p.name)),
        })
        .collect();
    format!("{}({})", m.name, args.join(", "))
}

/// `bbm list NAME`.
pub fn describe_model(reg: &Registry, name: &str) -> Result<String> {
    let m = reg.get(name).ok_or_else(|| {
        let mut d = Diagnostic::new(format!("unknown model `{name}`"), "", None);
        if let Some(s) = reg.suggest(name).first() {
            d = d.with_help(format!("did you mean `{s}`?"));
        }
        Error::Import(ImportError::from(d.with_help(format!(
            "known models: {}",
            reg.names().collect::<Vec<_>>().join(", ")
        ))))
    })?;
    let mut s = format!("{}: {}\n", m.name, m.description);
    if !m.citation.is_empty() {
        s += &format!("paper: {}\n", m.citation);
    }
    s += &format!("form: {}\n", example(m));
    let mut notes = vec![];
    if !m.reciprocal {
        notes.push("not reciprocal by design");
    }
    if !m.importance_samples_eval {
        notes.push("sampling does not follow eval (placeholder sampling)");
    }
    if m.anisotropic {
        notes.push("anisotropic");
    }
    if m.transmission {
        notes.push("transmits (a BTDF: light below the surface, index interior_ior)");
    }
    if !notes.is_empty() {
        s += &format!("notes: {}\n", notes.join("; "));
    }
    if m.takes_children && m.params.is_empty() {
        s += "arguments: one or more models (no named parameters)\n";
    } else if m.takes_children {
        s += "arguments: the model(s), then the named parameters below\n";
    }
    if !m.params.is_empty() {
        s += "parameters (in positional order):\n";
    }
    for p in m.params {
        s += &format!("  {} ({})\n", p.name, p.kind.describe());
        if !p.description.is_empty() {
            s += &format!("      {}\n", p.description);
        }
        match &p.default {
            Some(d) if d.is_computed() => {
                s += "      default: computed from the other parameters when not given\n"
            }
            Some(d) => s += &format!("      default: {d}\n"),
            None => s += "      required (no default)\n",
        }
        if let Some(b) = bounds_text(p) {
            s += &format!("      bounds:  {b}\n");
        }
        if let Some((lo, hi)) = p.typical {
            s += &format!(
                "      typical: [{}, {}]\n",
                crate::importer::resolve::format_bound(lo),
                crate::importer::resolve::format_bound(hi)
            );
        }
        let tags = p.flags.tags();
        if !tags.is_empty() {
            s += &format!("      tags:    {}\n", tags.join(", "));
        }
    }
    Ok(s)
}

/// `bbm list --fits`: the shipped fit files.
pub fn list_fit_files() -> String {
    let mut s = String::from("fit files shipped with bbm (name them as NAME:MATERIAL):\n");
    let width = crate::fits::shipped_names()
        .map(str::len)
        .max()
        .unwrap_or(0);
    for name in crate::fits::shipped_names() {
        let f = crate::fits::shipped(name).expect("shipped");
        let model = f
            .entries()
            .first()
            .map(|e| specular_model(f.bsdf_string(e)))
            .unwrap_or_default();
        s += &format!(
            "  {name:<width$}  {:>3} materials  {model}\n",
            f.entries().len()
        );
    }
    s += "\n`bbm list --fits NAME` lists a file's materials; a path ending in .fit reads a file from disk.\n";
    s
}

/// The last model name in a fit string (`NganWard` in `Aggregate(Lambertian(..), NganWard(..))`).
fn specular_model(bsdf: &str) -> String {
    let mut last = "";
    for (i, _) in bsdf.match_indices('(') {
        let before = &bsdf[..i];
        let start = before
            .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .map_or(0, |p| p + 1);
        if start < i {
            last = &bsdf[start..i];
        }
    }
    last.to_string()
}

/// `bbm list --fits FILE`: the materials of a fit file, with their BSDF strings.
pub fn list_fit(file: &str) -> Result<String> {
    let f = crate::fits::open(file)?;
    let mut s = String::new();
    for c in &f.comments {
        if !c.is_empty() {
            s += &format!("# {c}\n");
        }
    }
    let width = f
        .entries()
        .iter()
        .map(|e| e.material.len())
        .max()
        .unwrap_or(0);
    for e in f.entries() {
        s += &format!(
            "{:<width$}  {}\n",
            e.material,
            f.bsdf_string(e),
            width = width
        );
    }
    s += &format!(
        "\n{} materials; use one as {}:MATERIAL\n",
        f.entries().len(),
        f.name
    );
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specular_model_is_the_last_model_name() {
        assert_eq!(
            specular_model("Aggregate(Lambertian(albedo = [0.1, 0.2, 0.3]), NganWard(albedo = [1, 1, 1], roughness = 0.1))"),
            "NganWard"
        );
    }

    #[test]
    fn listing_shows_every_registered_model_with_its_parameters() {
        let reg = Registry::global().unwrap();
        let s = list_models(reg);
        for m in reg.models() {
            assert!(
                s.contains(&format!("{}: {}", m.name, m.description)),
                "{}",
                m.name
            );
        }
        assert!(s.contains("albedo  = [0.5, 0.5, 0.5]  in [0, 1]"), "{s}");
        let e = describe_model(reg, "Lambertain").unwrap_err().to_string();
        assert!(e.contains("did you mean `Lambertian`?"), "{e}");
    }

    #[test]
    fn options_conflict() {
        let both = ListOptions {
            name: Some("GGX".into()),
            fits: Some("ngan_ward".into()),
        };
        assert!(run(&both, &mut Vec::new()).is_err());
    }
}
