//! The BSDF interface every model implements.
//!
//! Conventions (Veach's, as in BBM): both directions point away from the surface in the local
//! shading frame (normal +z); light flows from `-wi` to `wo`. For [`TransportMode::Radiance`] `wi` points
//! to the light and `wo` to the viewer. `eval` excludes the cosine foreshortening; `sample(wo, u)`
//! draws `wi`; `pdf(wi, wo)` is a solid-angle density over `wi`.
//!
//! Beside the trait: the microfacet lobe a model may expose ([`MicrofacetLobeOf`]), and the
//! record with which a model registers ([`ModelRegistration`]), whose parameter names print
//! a model.

use crate::math::dual::Grad;
use crate::math::rgb::Rgb;
use crate::math::{DVec3, Real, V3};
use crate::params::{ParamSpec, ParamValue, Params};
use crate::spectrum::Spectrum;
use std::fmt;

/// Which lobes of a model to evaluate or sample (BBM's `bsdf_flag`). A set of bits;
/// [`Component::contains`] is BBM's `is_set`: every bit of the query must be present.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Component(u8);

impl Component {
    pub const NONE: Component = Component(0);
    pub const DIFFUSE: Component = Component(1);
    pub const SPECULAR: Component = Component(2);
    pub const ALL: Component = Component(3);

    /// True when every bit of `other` is in `self`.
    #[inline]
    pub const fn contains(self, other: Component) -> bool {
        self.0 & other.0 == other.0
    }
    /// True when the diffuse lobe is requested.
    #[inline]
    pub const fn has_diffuse(self) -> bool {
        self.0 & 1 != 0
    }
    /// True when the specular lobe is requested.
    #[inline]
    pub const fn has_specular(self) -> bool {
        self.0 & 2 != 0
    }
    pub const fn bits(self) -> u8 {
        self.0
    }
    /// The component of the given bits (1 diffuse, 2 specular, 3 both, 0 none), or `None` for
    /// other values (for bindings that receive components as numbers).
    pub const fn from_bits(bits: u8) -> Option<Component> {
        if bits <= 3 {
            Some(Component(bits))
        } else {
            None
        }
    }
    pub fn name(self) -> &'static str {
        match self.0 {
            0 => "none",
            1 => "diffuse",
            2 => "specular",
            _ => "all",
        }
    }
}

impl fmt::Display for Component {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Component {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "all" => Ok(Component::ALL),
            "diffuse" => Ok(Component::DIFFUSE),
            "specular" => Ok(Component::SPECULAR),
            _ => Err(format!(
                "unknown component `{s}` (expected all, diffuse or specular)"
            )),
        }
    }
}

/// The quantity transported (pbrt-v4 and Mitsuba 3 call it TransportMode). BBM's models give the same values for
/// both; the adjoint check verifies eval(i, o, Radiance) = eval(o, i, Importance).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum TransportMode {
    #[default]
    Radiance,
    Importance,
}

impl TransportMode {
    pub fn name(self) -> &'static str {
        match self {
            TransportMode::Radiance => "radiance",
            TransportMode::Importance => "importance",
        }
    }
}

impl std::str::FromStr for TransportMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "radiance" => Ok(TransportMode::Radiance),
            "importance" => Ok(TransportMode::Importance),
            _ => Err(format!(
                "unknown unit `{s}` (expected radiance or importance)"
            )),
        }
    }
}

/// A sampled incident direction (pbrt's `BSDFSample`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    /// The sampled `wi`, a unit vector (it may lie below the horizon, then with pdf 0).
    pub direction: DVec3,
    /// Solid-angle density of `direction` under the model's full sampling strategy for the
    /// requested component: equal to `pdf(direction, wo)`.
    pub pdf: f64,
    /// The lobe that produced the sample.
    pub component: Component,
}

/// A reflectance model. Object safe; shared across threads.
pub trait Bsdf: Send + Sync + fmt::Debug {
    /// The registered model name, e.g. `"CookTorrance"`.
    fn name(&self) -> &'static str;

    /// Parameter values in the order of the model's parameter table.
    fn param_values(&self) -> Vec<ParamValue>;

    /// BSDF value for transport from `-wi` to `wo` (no cosine).
    fn eval(&self, wi: DVec3, wo: DVec3, component: Component, unit: TransportMode) -> Spectrum;

    /// Draw `wi` for the given `wo` from two uniform numbers in [0, 1]. `None` when the model
    /// cannot sample (e.g. `wo` below the horizon or no lobe requested).
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        component: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample>;

    /// Solid-angle density with which [`Bsdf::sample`] draws `wi` for `wo`.
    fn pdf(&self, wi: DVec3, wo: DVec3, component: Component, unit: TransportMode) -> f64;

    /// The model's approximate directional albedo for `wo`, used to weight components.
    fn reflectance(&self, wo: DVec3, component: Component, unit: TransportMode) -> Spectrum;

    /// [`Bsdf::eval`] for many pairs at once: `out[k] = eval(wi[k], wo[k])`. The tools call
    /// the batch methods with one work unit's queries at a time, so a model whose per-call
    /// cost is high (one defined in Python, say) pays it per batch, not per sample. The
    /// slices have equal lengths; the defaults loop over the single-query methods.
    fn eval_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        component: Component,
        unit: TransportMode,
        out: &mut [Spectrum],
    ) {
        debug_assert!(wi.len() == wo.len() && wo.len() == out.len());
        for ((r, &i), &o) in out.iter_mut().zip(wi).zip(wo) {
            *r = self.eval(i, o, component, unit);
        }
    }

    /// [`Bsdf::pdf`] for many pairs at once (see [`Bsdf::eval_batch`]).
    fn pdf_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        component: Component,
        unit: TransportMode,
        out: &mut [f64],
    ) {
        debug_assert!(wi.len() == wo.len() && wo.len() == out.len());
        for ((r, &i), &o) in out.iter_mut().zip(wi).zip(wo) {
            *r = self.pdf(i, o, component, unit);
        }
    }

    /// [`Bsdf::sample`] for many queries at once: `out[k] = sample(wo[k], u[k])`.
    fn sample_batch(
        &self,
        wo: &[DVec3],
        u: &[[f64; 2]],
        component: Component,
        unit: TransportMode,
        out: &mut [Option<BsdfSample>],
    ) {
        debug_assert!(wo.len() == u.len() && u.len() == out.len());
        for ((r, &o), &u) in out.iter_mut().zip(wo).zip(u) {
            *r = self.sample(o, u, component, unit);
        }
    }

    /// [`Bsdf::reflectance`] for many directions at once.
    fn reflectance_batch(
        &self,
        wo: &[DVec3],
        component: Component,
        unit: TransportMode,
        out: &mut [Spectrum],
    ) {
        debug_assert!(wo.len() == out.len());
        for (r, &o) in out.iter_mut().zip(wo) {
            *r = self.reflectance(o, component, unit);
        }
    }

    /// The index of refraction of the medium below the surface (z < 0), the medium above
    /// having index 1: the η of a model that transmits light, 1 for a reflection model.
    /// Transmission obeys generalised reciprocity f(i, o)/η(o)² = f(o, i)/η(i)², with η(w)
    /// the index on the side of w (Veach 1997, §5.2).
    fn interior_ior(&self) -> f64 {
        1.0
    }

    /// The single-scattering microfacet reflection lobe this model is, for a wrapper that
    /// restores the energy such a lobe loses (`EnergyCompensated`); `None` for any other model.
    fn microfacet_lobe(&self) -> Option<&dyn MicrofacetLobeOf<f64>> {
        None
    }

    /// Child models, for composites such as `Aggregate`.
    fn children(&self) -> &[Box<dyn Bsdf>] {
        &[]
    }

    /// Queries per batch call where a tool may choose (the eval and pdf plots): a few
    /// thousand keep a native model's buffers in cache and fault in few pages; a model whose
    /// every call has a fixed cost (one defined in Python) asks for more. A composite asks
    /// for what its most demanding child asks.
    fn preferred_batch(&self) -> usize {
        let children = self.children().iter().map(|c| c.preferred_batch());
        children.max().unwrap_or(1 << 12)
    }

    /// Write the model in BBM's string form; the default prints `Name(p = v, ...)` from the
    /// registered parameter table.
    fn write_string(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_model_string(f, self.name(), &self.param_values())
    }
}

/// A model's eval, pdf and reflectance over the number type `T`: written once, they give f64
/// values through [`Bsdf`] and exact derivatives over dual numbers ([`crate::grad`]). See
/// [`crate::generic`] for how a model is written this way.
pub trait BsdfOf<T: Real>: Send + Sync {
    /// [`Bsdf::eval`] over `T`.
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, mode: TransportMode) -> Rgb<T>;
    /// [`Bsdf::pdf`] over `T`.
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, mode: TransportMode) -> T;
    /// [`Bsdf::reflectance`] over `T` (a mixture's weights, hence its pdf, depend on it).
    fn reflectance_of(&self, wo: V3<T>, c: Component, mode: TransportMode) -> Rgb<T>;
    /// [`Bsdf::microfacet_lobe`] over `T`.
    fn microfacet_lobe_of(&self) -> Option<&dyn MicrofacetLobeOf<T>> {
        None
    }
}

/// A model's parameters read as numbers of type `T`: the plain values ([`Params`], for f64)
/// or the values seeded as dual-number inputs ([`crate::generic::Lift`]).
pub trait ParamsOf<T: Real> {
    /// The parameter table and values.
    fn params(&self) -> &Params;
    /// One number.
    fn scalar_of(&self, name: &str) -> T;
    /// An RGB triple.
    fn rgb_of(&self, name: &str) -> Rgb<T>;
    /// Two numbers.
    fn vec2_of(&self, name: &str) -> [T; 2];
    /// A pair of RGB triples (six numbers, the first triple first).
    fn rgb_pair_of(&self, name: &str) -> (Rgb<T>, Rgb<T>);
}

/// The constructor of a model over dual numbers, from its parameters as duals and its
/// children (for composites) over dual numbers.
pub type GradBuildFn = fn(
    &dyn ParamsOf<Grad>,
    Vec<Box<dyn BsdfOf<Grad>>>,
) -> Result<Box<dyn BsdfOf<Grad>>, ModelError>;

/// What a wrapper that restores the energy a single-scattering microfacet lobe loses
/// (models/energycompensated.rs) needs from it, over the number type `T`; models give it
/// through [`Bsdf::microfacet_lobe`] (f64) and [`BsdfOf::microfacet_lobe_of`] (any `T`).
pub trait MicrofacetLobeOf<T: Real>: Send + Sync {
    /// D G / (4 i.z o.z): the lobe with Fresnel 1 and albedo 1 (0 unless both directions
    /// are above the horizon).
    fn white_of(&self, wi: V3<T>, wo: V3<T>) -> T;
    /// The reflectance of one microfacet at the cosine `cos`: albedo times Fresnel.
    fn facet_reflectance_of(&self, cos: T) -> Rgb<T>;
    /// The roughness (αx, αy) and the directional albedo of the lobe's NDF and masking
    /// family (a table built on first use); `None` where the family has none.
    fn albedo_table_of(&self) -> Option<(&'static dyn DirectionalAlbedoOf<T>, [T; 2])>;
}

/// The directional albedo of a family of microfacet lobes with Fresnel 1 whose shape one
/// roughness α sets: E(α, μ) for a view at cosine μ, and its cosine-weighted average
/// E_avg(α) = 2 ∫₀¹ E(α, μ) μ dμ (models/albedotable.rs tabulates them), over `T`.
pub trait DirectionalAlbedoOf<T: Real>: Send + Sync + fmt::Debug {
    /// E(α, μ).
    fn e_of(&self, alpha: T, mu: T) -> T;
    /// E_avg(α).
    fn e_avg_of(&self, alpha: T) -> T;
}

impl fmt::Display for dyn Bsdf + '_ {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.write_string(f)
    }
}

/// The string form of a model (parses back to the same model).
pub fn to_bsdf_string(b: &dyn Bsdf) -> String {
    format!("{b}")
}

/// Print `Name(p1 = v1, p2 = v2)` using the registered parameter names of `name`.
pub fn write_model_string(
    f: &mut fmt::Formatter<'_>,
    name: &str,
    values: &[ParamValue],
) -> fmt::Result {
    let specs = registered_params(name);
    write!(f, "{name}(")?;
    let mut first = true;
    for (i, v) in values.iter().enumerate() {
        // A computed value is not given: leaving it out keeps it computed after parsing.
        if v.is_computed() && specs.get(i).is_some() {
            continue;
        }
        if !first {
            f.write_str(", ")?;
        }
        first = false;
        match specs.get(i) {
            Some(s) => write!(f, "{} = {v}", s.name)?,
            None => write!(f, "{v}")?,
        }
    }
    f.write_str(")")
}

/// The parameter table of the model registered as `name` (none for a name no model
/// registers). A linear walk over the records, not the sorted [`crate::registry::Registry`],
/// which stands a floor above; the registry refuses a name registered twice.
fn registered_params(name: &str) -> &'static [ParamSpec] {
    inventory::iter::<ModelRegistration>
        .into_iter()
        .find(|m| m.name == name)
        .map_or(&[], |m| m.params)
}

/// An error a model constructor reports (e.g. a Merl file that cannot be read).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ModelError(pub String);

/// Builds a model from resolved parameters (and child models, for composites).
pub type BuildFn = fn(&Params, Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError>;

/// The registration record of one model: what a model file submits (`inventory::submit!`)
/// beside its [`Bsdf`] implementation; [`crate::registry::Registry`] collects them.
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
    /// [`crate::math::Real`] ([`BsdfOf`]): its exact derivatives ([`crate::grad`]).
    pub differentiable: Option<GradBuildFn>,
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

#[cfg(test)]
mod tests {
    use crate::registry::Registry;
    use crate::testing::assert_batches_match_single_queries;

    /// Every registered model (new ones included) samples cleanly at the corners of u, for
    /// its parameter sets, views from the normal to grazing and every component.
    #[test]
    fn every_sampler_is_consistent_at_the_corners_of_u() {
        use crate::bsdf::Component;
        use crate::params::ParamKind;
        use crate::testing::{
            corner_sample_fault, corner_us, out_direction, parameter_sets, views,
        };
        let mut failures = vec![];
        for reg in Registry::global().unwrap().models() {
            let plain = reg
                .params
                .iter()
                .all(|p| p.default.is_some() && p.kind != ParamKind::Text);
            if reg.takes_children || !plain {
                continue;
            }
            let mut faults = 0;
            for p in parameter_sets(reg.params, 48) {
                let Ok(b) = (reg.build)(&p, vec![]) else {
                    continue;
                };
                for wo in views().into_iter().chain([out_direction(1e-3, 0.0)]) {
                    for c in [Component::ALL, Component::DIFFUSE, Component::SPECULAR] {
                        for u in corner_us() {
                            if let Some(f) = corner_sample_fault(b.as_ref(), wo, u, c) {
                                faults += 1;
                                if faults <= 3 {
                                    failures.push(format!("{b}: {f}"));
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(
            failures.is_empty(),
            "samples at the corners of u:\n{}",
            failures.join("\n")
        );
    }

    /// Every registered model (new ones included) answers batches exactly as single queries.
    #[test]
    fn every_model_batches_like_single_queries() {
        for reg in Registry::global().unwrap().models() {
            if let Ok(b) = reg.build_default() {
                assert_batches_match_single_queries(b.as_ref());
            }
        }
    }
}
