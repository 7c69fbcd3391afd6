//! The model registry: every model file submits a const [`ModelRegistration`] with
//! `inventory::submit!`; the registry is built once, sorted by name, and rejects duplicates.

use crate::bsdf::Bsdf;
use crate::params::{ParamSpec, Params};
use std::sync::OnceLock;

/// An error a model constructor reports (e.g. a Merl file that cannot be read).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ModelError(pub String);

/// Builds a model from resolved parameters (and child models, for composites).
pub type BuildFn = fn(&Params, Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError>;

/// The registration record of one model.
pub struct ModelRegistration {
    pub name: &'static str,
    /// One line for `bbm list`.
    pub description: &'static str,
    /// The paper, for `bbm list NAME`.
    pub citation: &'static str,
    pub params: &'static [ParamSpec],
    pub build: BuildFn,
    /// The model takes child models as arguments (Aggregate): its positional arguments are
    /// models, its named ones the parameters of its table.
    pub takes_children: bool,
    /// A composite's example instance (a BSDF string), for `bbm list` and the registry-wide
    /// tests and checks; empty for a plain model (its defaults are its example).
    pub example: &'static str,
    /// False for a model that is non-reciprocal by design (the reciprocity check says so).
    pub reciprocal: bool,
    /// False for a model whose sampling is not meant to follow its eval (placeholder sampling).
    pub importance_samples_eval: bool,
    /// Anisotropic parameters exist (random tests vary them independently).
    pub anisotropic: bool,
    /// The model transmits light (a BTDF, [`crate::bsdf::Bsdf::interior_ior`] its medium):
    /// the checks then test generalised reciprocity, run over the whole sphere and report
    /// reflected and transmitted energy apart.
    pub transmission: bool,
    /// The model's constructor over dual numbers, where its eval and pdf are written over
    /// [`crate::math::Real`] ([`crate::generic`]): its exact derivatives ([`crate::grad`]).
    pub differentiable: Option<crate::generic::GradBuildFn>,
}

impl ModelRegistration {
    /// Defaults for the optional fields; use with struct update syntax.
    pub const DEFAULT: ModelRegistration = ModelRegistration {
        name: "",
        description: "",
        citation: "",
        params: &[],
        build: |_, _| Err(ModelError("no constructor".into())),
        takes_children: false,
        example: "",
        reciprocal: true,
        importance_samples_eval: true,
        anisotropic: false,
        transmission: false,
        differentiable: None,
    };

    /// Build this model's example: a composite's [`ModelRegistration::example`], else the
    /// model with its default parameters (fails for a required parameter).
    pub fn build_example(&self) -> Result<Box<dyn Bsdf>, ModelError> {
        if self.example.is_empty() {
            return self.build_default();
        }
        crate::importer::parse_bsdf(self.example).map_err(|e| ModelError(e.to_string()))
    }

    /// Build this model with its default parameters (fails for a required parameter).
    pub fn build_default(&self) -> Result<Box<dyn Bsdf>, ModelError> {
        if self.params.iter().any(|p| p.default.is_none()) {
            return Err(ModelError(format!(
                "{} has a required parameter",
                self.name
            )));
        }
        (self.build)(&Params::defaults(self.params), vec![])
    }
}

impl std::fmt::Debug for ModelRegistration {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelRegistration")
            .field("name", &self.name)
            .finish()
    }
}

inventory::collect!(ModelRegistration);

/// A registry problem: raised once, when the registry is built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegistryError {
    #[error("model `{0}` is registered twice")]
    Duplicate(&'static str),
}

/// All registered models, sorted by name.
#[derive(Debug)]
pub struct Registry {
    models: Vec<&'static ModelRegistration>,
}

impl Registry {
    /// Build a registry from records: sorted by name; a duplicate name is an error.
    pub fn from_records(
        records: impl IntoIterator<Item = &'static ModelRegistration>,
    ) -> Result<Registry, RegistryError> {
        let mut models: Vec<_> = records.into_iter().collect();
        models.sort_by(|a, b| a.name.cmp(b.name));
        if let Some(w) = models.windows(2).find(|w| w[0].name == w[1].name) {
            return Err(RegistryError::Duplicate(w[0].name));
        }
        Ok(Registry { models })
    }

    /// The registry of every model linked into this binary, built on first use.
    pub fn global() -> Result<&'static Registry, RegistryError> {
        static GLOBAL: OnceLock<Result<Registry, RegistryError>> = OnceLock::new();
        GLOBAL
            .get_or_init(|| Registry::from_records(inventory::iter::<ModelRegistration>))
            .as_ref()
            .map_err(Clone::clone)
    }

    pub fn get(&self, name: &str) -> Option<&'static ModelRegistration> {
        self.models
            .binary_search_by(|m| m.name.cmp(name))
            .ok()
            .map(|i| self.models[i])
    }

    pub fn models(&self) -> &[&'static ModelRegistration] {
        &self.models
    }

    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.models.iter().map(|m| m.name)
    }

    /// Registered names close to `name` (edit distance, case-insensitive), best first.
    pub fn suggest(&self, name: &str) -> Vec<&'static str> {
        suggest(name, self.names())
    }
}

/// Candidates within a small edit distance of `word`, best first.
pub fn suggest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Vec<&'a str> {
    let w = word.to_ascii_lowercase();
    let n = w.chars().count();
    let near = |c: &str| (c.len().max(w.len()) / 3).max(1);
    let mut scored: Vec<(usize, &str)> = candidates
        .into_iter()
        // The distance is at least the difference in length: skip what cannot be near
        // (and a 100,000-character word costs nothing).
        .filter(|c| c.chars().count().abs_diff(n) <= near(c))
        .map(|c| (levenshtein(&w, &c.to_ascii_lowercase()), c))
        .filter(|(d, c)| *d <= near(c))
        .collect();
    scored.sort();
    scored.into_iter().map(|(_, c)| c).collect()
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur.push(sub.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    static A: ModelRegistration = ModelRegistration {
        name: "Alpha",
        ..ModelRegistration::DEFAULT
    };
    static B: ModelRegistration = ModelRegistration {
        name: "Beta",
        ..ModelRegistration::DEFAULT
    };
    static B2: ModelRegistration = ModelRegistration {
        name: "Beta",
        ..ModelRegistration::DEFAULT
    };

    #[test]
    fn registry_is_sorted_and_rejects_duplicates() {
        let r = Registry::from_records([&B, &A]).unwrap();
        assert_eq!(r.names().collect::<Vec<_>>(), ["Alpha", "Beta"]);
        assert!(r.get("Beta").is_some() && r.get("Gamma").is_none());
        assert_eq!(
            Registry::from_records([&A, &B, &B2]).unwrap_err(),
            RegistryError::Duplicate("Beta")
        );
    }

    #[test]
    fn suggestions_find_near_misses() {
        let names = ["CookTorrance", "GGX", "GGXHeitz", "Lambertian"];
        assert_eq!(suggest("CookTorance", names), ["CookTorrance"]);
        assert_eq!(suggest("ggx", names)[0], "GGX");
        assert!(suggest("Zzzzzzzz", names).is_empty());
    }
}
