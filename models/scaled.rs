//! A model scaled by an RGB `albedo` (BBM's `scaledmodel`): eval and reflectance are
//! multiplied by the albedo; sampling and pdf are the inner model's. The albedo is the first
//! parameter of the scaled model's table.

use crate::prelude::*;

#[derive(Debug, Clone)]
pub struct Scaled<M> {
    /// Registered name of the scaled model.
    pub name: &'static str,
    /// All parameter values of the scaled model, albedo first (for printing).
    pub values: Vec<ParamValue>,
    pub albedo: Spectrum,
    pub inner: M,
}

impl<M: Bsdf> Bsdf for Scaled<M> {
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
        self.inner.eval(wi, wo, c, unit) * self.albedo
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
        self.inner.reflectance(wo, c, unit) * self.albedo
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
        out.iter_mut().for_each(|v| *v *= self.albedo);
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
        out.iter_mut().for_each(|v| *v *= self.albedo);
    }
}
