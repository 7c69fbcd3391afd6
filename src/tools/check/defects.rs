//! Deliberately broken BSDFs: wrappers that plant one defect in a correct model, so that the
//! tests can prove each check fails on it (and passes on the unbroken model).

use crate::bsdf::{Bsdf, BsdfSample, Component, TransportMode};
use crate::math::DVec3;
use crate::params::ParamValue;
use crate::spectrum::Spectrum;
use std::fmt;

/// The defect a [`Broken`] model plants.
#[derive(Debug)]
pub enum Defect {
    /// pdf() and sample().pdf both scaled by a constant (they still agree with each other).
    PdfScale(f64),
    /// sample().pdf scaled; pdf() unchanged.
    SamplePdfScale(f64),
    /// eval scaled by (1 + k · wi.z): breaks reciprocity and the adjoint relation.
    Asymmetry(f64),
    /// For u[0] < fraction, the sample is mirrored below the horizon and keeps its pdf (for a
    /// model with transmission, which samples both sides: mirrored to the other side).
    BelowHorizon(f64),
    /// Importance queries answered with the radiance BSDF: a BTDF that forgets Veach's
    /// adjoint (the (ηi/ηo)² of refraction); no defect for a reciprocal BRDF.
    RadianceForImportance,
    /// eval scaled by a constant (energy gain); pdf and sampling unchanged.
    EvalScale(f64),
    /// Directions drawn by another model (e.g. a 5% different roughness); pdf(), eval and the
    /// returned pdf stay those of the wrapped model.
    SampleFrom(Box<dyn Bsdf>),
    /// eval and pdf negated where in.x > the threshold (negative in part of the sphere only).
    NegativeWhere(f64),
    /// eval and pdf NaN where in.y > the threshold, and infinite sample pdfs there.
    NonFiniteWhere(f64),
}

/// A model with a planted [`Defect`]. Its name is the wrapped model's, so registry flags
/// (reciprocal, importance_samples_eval) apply unchanged.
#[derive(Debug)]
pub struct Broken {
    pub inner: Box<dyn Bsdf>,
    pub defect: Defect,
}

impl Broken {
    pub fn new(inner: Box<dyn Bsdf>, defect: Defect) -> Self {
        Broken { inner, defect }
    }
}

impl Bsdf for Broken {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn interior_ior(&self) -> f64 {
        self.inner.interior_ior()
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.inner.param_values()
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        let unit = match self.defect {
            Defect::RadianceForImportance => TransportMode::Radiance,
            _ => unit,
        };
        let f = self.inner.eval(wi, wo, c, unit);
        match self.defect {
            Defect::Asymmetry(k) => f * (1.0 + k * wi.z),
            Defect::EvalScale(k) => f * k,
            Defect::NegativeWhere(t) if wi.x > t => f * -1.0,
            Defect::NonFiniteWhere(t) if wi.y > t => Spectrum::splat(f64::NAN),
            _ => f,
        }
    }
    fn sample(
        &self,
        wo: DVec3,
        u: [f64; 2],
        c: Component,
        unit: TransportMode,
    ) -> Option<BsdfSample> {
        match &self.defect {
            Defect::SampleFrom(other) => {
                let s = other.sample(wo, u, c, unit)?;
                Some(BsdfSample {
                    pdf: self.inner.pdf(s.direction, wo, c, unit),
                    ..s
                })
            }
            Defect::PdfScale(k) => {
                let s = self.inner.sample(wo, u, c, unit)?;
                Some(BsdfSample {
                    pdf: s.pdf * k,
                    ..s
                })
            }
            Defect::SamplePdfScale(k) => {
                let s = self.inner.sample(wo, u, c, unit)?;
                Some(BsdfSample {
                    pdf: s.pdf * k,
                    ..s
                })
            }
            Defect::BelowHorizon(fraction) => {
                let mut s = self.inner.sample(wo, u, c, unit)?;
                if u[0] < *fraction {
                    s.direction.z = if crate::registry::declared_transmission(self) {
                        -s.direction.z
                    } else {
                        -s.direction.z.abs()
                    };
                }
                Some(s)
            }
            Defect::NonFiniteWhere(t) => {
                let s = self.inner.sample(wo, u, c, unit)?;
                let pdf = if s.direction.y > *t {
                    f64::INFINITY
                } else {
                    s.pdf
                };
                Some(BsdfSample { pdf, ..s })
            }
            _ => self.inner.sample(wo, u, c, unit),
        }
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, unit: TransportMode) -> f64 {
        let p = self.inner.pdf(wi, wo, c, unit);
        match self.defect {
            Defect::PdfScale(k) => p * k,
            Defect::NegativeWhere(t) if wi.x > t => -p,
            Defect::NonFiniteWhere(t) if wi.y > t => f64::NAN,
            _ => p,
        }
    }
    fn reflectance(&self, wo: DVec3, c: Component, unit: TransportMode) -> Spectrum {
        self.inner.reflectance(wo, c, unit)
    }
    fn write_string(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = match &self.defect {
            Defect::PdfScale(k) => format!("pdf x {k}"),
            Defect::SamplePdfScale(k) => format!("sample pdf x {k}"),
            Defect::Asymmetry(k) => format!("eval x (1 + {k} in.z)"),
            Defect::BelowHorizon(k) => format!("{k} of samples below the horizon"),
            Defect::RadianceForImportance => "importance = radiance".into(),
            Defect::EvalScale(k) => format!("eval x {k}"),
            Defect::SampleFrom(m) => format!("sampled from {m}"),
            Defect::NegativeWhere(t) => format!("eval and pdf negated where in.x > {t}"),
            Defect::NonFiniteWhere(t) => format!("NaN eval and pdf where in.y > {t}"),
        };
        write!(f, "{} [broken: {d}]", self.inner)
    }
}
