//! The model registry: every model file submits a const [`ModelRegistration`] with
//! `inventory::submit!`; the registry is built once, sorted by name, and rejects duplicates.
//! It answers the questions asked of a model's registration, of its children's too
//! ([`declared_transmission`] and the other `declared_*`).
//!
//! The registration record itself stands beside the [`Bsdf`] trait (src/bsdf.rs), which
//! prints a model with the parameter names its record gives.

use crate::bsdf::Bsdf;
pub use crate::bsdf::{BuildFn, ModelError, ModelRegistration};
use std::sync::OnceLock;

/// Whether a model gives finite values at a fixed set of probe queries (eval and pdf over
/// pairs of directions above, at and below the horizon, samples at a few random numbers):
/// what decides that parameter values outside their bounds are used as given
/// ([`crate::params::clamped_to_bounds`]).
pub fn representable(b: &dyn Bsdf) -> bool {
    use crate::bsdf::{Component, TransportMode};
    use crate::math::DVec3;
    let dirs = [
        DVec3::Z,
        DVec3::new(0.6, 0.0, 0.8),
        DVec3::new(-0.28, 0.96, 0.0),
        DVec3::new(0.0, -0.6, 0.8),
        DVec3::new(1.0, 0.0, 1e-12).normalize(),
        DVec3::new(-1.0, 0.0, 1e-12).normalize(),
        DVec3::new(1.0, 0.0, 1e-300),
        DVec3::new(-1.0, 0.0, 1e-300),
        DVec3::new(0.0, 0.8, -0.6),
        -DVec3::Z,
    ];
    let us = [[0.5, 0.5], [0.01, 0.99], [0.99, 0.25], [0.0, 0.0]];
    let (c, t) = (Component::ALL, TransportMode::Radiance);
    let mut pairs = dirs.iter().flat_map(|&i| dirs.iter().map(move |&o| (i, o)));
    let values_ok = pairs.all(|(i, o)| {
        b.eval(i, o, c, t).0.iter().all(|v| v.is_finite()) && b.pdf(i, o, c, t).is_finite()
    });
    let samples_ok = dirs.iter().all(|&o| {
        b.reflectance(o, c, t).0.iter().all(|v| v.is_finite())
            && us.iter().all(|&u| {
                b.sample(o, u, c, t)
                    .is_none_or(|s| s.direction.is_finite() && s.pdf.is_finite())
            })
    });
    values_ok && samples_ok
}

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

/// A registration flag of a model and of all its children, all of which must declare it
/// (a model not in the registry counts as declaring it).
fn declared(b: &dyn Bsdf, flag: fn(&ModelRegistration) -> bool) -> bool {
    let own = Registry::global()
        .ok()
        .and_then(|r| r.get(b.name()))
        .is_none_or(flag);
    own && b.children().iter().all(|c| declared(c.as_ref(), flag))
}

/// The registration flag of a model and of all its children (`reciprocal`).
pub fn declared_reciprocal(b: &dyn Bsdf) -> bool {
    declared(b, |m| m.reciprocal)
}

/// The registration flag of a model and of all its children (`importance_samples_eval`).
pub fn declared_samples_eval(b: &dyn Bsdf) -> bool {
    declared(b, |m| m.importance_samples_eval)
}

/// Whether the model or one of its children declares transmission (a BTDF): the checks then
/// test generalised reciprocity, draw out directions over the whole sphere and report
/// reflected and transmitted energy apart.
pub fn declared_transmission(b: &dyn Bsdf) -> bool {
    let own = Registry::global()
        .ok()
        .and_then(|r| r.get(b.name()))
        .is_some_and(|m| m.transmission);
    own || b
        .children()
        .iter()
        .any(|c| declared_transmission(c.as_ref()))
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
