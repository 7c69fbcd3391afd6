//! A model scaled by an RGB `albedo` (BBM's `scaledmodel`): eval and reflectance are
//! multiplied by the albedo; sampling and pdf are the inner model's. The albedo is the first
//! parameter of the scaled model's table.
//!
//! The albedo's type `A` is [`Spectrum`] or an [`Rgb<T>`] of any number type `T`: over `T`
//! ([`BsdfOf<T>`]) the wrapper scales an inner model written over `T`, which gives exact
//! derivatives of a scaled model whose inner model has them.

use crate::generic::BsdfOf;
use crate::prelude::*;

#[derive(Debug, Clone)]
pub struct Scaled<M, A = Spectrum> {
    /// Registered name of the scaled model.
    pub name: &'static str,
    /// All parameter values of the scaled model, albedo first (for printing).
    pub values: Vec<ParamValue>,
    pub albedo: A,
    pub inner: M,
}

impl<T: Real, M: BsdfOf<T>, A: Into<Rgb<T>> + Copy + Send + Sync> BsdfOf<T> for Scaled<M, A> {
    fn eval_of(&self, wi: V3<T>, wo: V3<T>, c: Component, unit: TransportMode) -> Rgb<T> {
        self.inner.eval_of(wi, wo, c, unit) * self.albedo.into()
    }
    fn pdf_of(&self, wi: V3<T>, wo: V3<T>, c: Component, unit: TransportMode) -> T {
        self.inner.pdf_of(wi, wo, c, unit)
    }
    fn reflectance_of(&self, wo: V3<T>, c: Component, unit: TransportMode) -> Rgb<T> {
        self.inner.reflectance_of(wo, c, unit) * self.albedo.into()
    }
}

impl<M, A: Into<Spectrum> + Copy> Scaled<M, A> {
    /// The albedo as f64 RGB.
    #[inline(always)]
    fn spectrum(&self) -> Spectrum {
        self.albedo.into()
    }
}

/// The f64 model: the inner model's f64 methods (its batch paths among them), scaled.
impl<M: Bsdf, A: Into<Spectrum> + Copy + Send + Sync + std::fmt::Debug> Bsdf for Scaled<M, A> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.values.clone()
    }
    fn interior_ior(&self) -> f64 {
        self.inner.interior_ior()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        self.inner.eval(wi, wo, c, unit) * self.spectrum()
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        self.inner.sample(wo, u, c, unit)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> f64 {
        self.inner.pdf(wi, wo, c, unit)
    }
    fn reflectance(&self, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        self.inner.reflectance(wo, c, unit) * self.spectrum()
    }
    fn eval_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [Spectrum],
    ) {
        self.inner.eval_batch(wi, wo, c, u, out);
        out.iter_mut().for_each(|v| *v *= self.spectrum());
    }
    fn pdf_batch(
        &self,
        wi: &[DVec3],
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [f64],
    ) {
        self.inner.pdf_batch(wi, wo, c, u, out);
    }
    fn sample_batch(
        &self,
        wo: &[DVec3],
        u: &[[f64; 2]],
        c: Component,
        unit: TransportMode,
        out: &mut [Option<BsdfSample>],
    ) {
        self.inner.sample_batch(wo, u, c, unit, out);
    }
    fn reflectance_batch(
        &self,
        wo: &[DVec3],
        c: Component,
        u: TransportMode,
        out: &mut [Spectrum],
    ) {
        self.inner.reflectance_batch(wo, c, u, out);
        out.iter_mut().for_each(|v| *v *= self.spectrum());
    }
}
