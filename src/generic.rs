//! The model interface over any number type (the C++ BBM's "backbone"): a model's eval and pdf
//! written once, generic over [`Real`], give f64 values through [`crate::Bsdf`] and exact
//! derivatives through [`crate::grad`] (the same code over dual numbers).
//!
//! A model is made differentiable by writing its constructor over `T` (reading its parameters
//! through [`ParamsOf`]) and implementing [`BsdfOf<T>`] for every `T`; its registration then
//! names the constructor at [`Grad`] in `differentiable`. Sampling stays on f64: a sampled
//! direction has no derivative that a user asks for, and the samplers' batch paths are tuned.

pub use crate::bsdf::{BsdfOf, GradBuildFn, ParamsOf};
use crate::bsdf::{Component, TransportMode};
use crate::math::dual::Grad;
use crate::math::packet::F64x4;
use crate::math::rgb::Rgb;
use crate::params::{ParamFlags, ParamKind, ParamSpec, ParamValue, Params};

impl ParamsOf<f64> for Params {
    fn params(&self) -> &Params {
        self
    }
    fn scalar_of(&self, name: &str) -> f64 {
        self.scalar(name)
    }
    fn rgb_of(&self, name: &str) -> Rgb<f64> {
        self.rgb(name).into()
    }
    fn vec2_of(&self, name: &str) -> [f64; 2] {
        self.vec2(name)
    }
    fn rgb_pair_of(&self, name: &str) -> (Rgb<f64>, Rgb<f64>) {
        let (a, b) = self.rgb_pair(name);
        (a.into(), b.into())
    }
}

/// A model's parameters as packets ([`F64x4`]): every lane the parameter's value.
pub struct Splat<'a>(pub &'a Params);

impl ParamsOf<F64x4> for Splat<'_> {
    fn params(&self) -> &Params {
        self.0
    }
    fn scalar_of(&self, name: &str) -> F64x4 {
        self.0.scalar(name).into()
    }
    fn rgb_of(&self, name: &str) -> Rgb<F64x4> {
        Rgb(self.0.rgb(name).0.map(F64x4::from))
    }
    fn vec2_of(&self, name: &str) -> [F64x4; 2] {
        self.0.vec2(name).map(F64x4::from)
    }
    fn rgb_pair_of(&self, name: &str) -> (Rgb<F64x4>, Rgb<F64x4>) {
        let (a, b) = self.0.rgb_pair(name);
        (Rgb(a.0.map(F64x4::from)), Rgb(b.0.map(F64x4::from)))
    }
}

/// Whether a parameter's numbers are inputs of the derivatives: every number of a numeric
/// parameter that the model does not compute from the others (the numbers `bbm fit` moves).
pub fn is_differentiable(spec: &ParamSpec, value: &ParamValue) -> bool {
    !spec.flags.contains(ParamFlags::DEPENDENT)
        && !matches!(spec.kind, ParamKind::Text | ParamKind::Bool)
        && !value.is_computed()
}

/// A model's parameters as dual numbers: number `k` of the model (in table order, counting
/// only [`is_differentiable`] numbers, from `first`) is the input `k − window` of the dual
/// numbers where that lies in `0..8`, a constant elsewhere. Seeding 8 inputs per pass, a
/// caller covers any number of parameters with one instantiation of each model.
pub struct Lift<'a> {
    params: &'a Params,
    /// The index, among all inputs, of this model's first number.
    first: usize,
    /// The first input that the dual numbers carry in this pass.
    window: usize,
}

impl<'a> Lift<'a> {
    pub fn new(params: &'a Params, first: usize, window: usize) -> Self {
        Lift {
            params,
            first,
            window,
        }
    }

    /// The input index of the first number of parameter `name` (None if it is no input).
    fn input_of(&self, name: &str) -> Option<usize> {
        let mut k = self.first;
        for (spec, value) in self.params.specs().iter().zip(self.params.values()) {
            let input = is_differentiable(spec, value);
            if spec.name == name {
                return input.then_some(k);
            }
            if input {
                k += value.numbers().len();
            }
        }
        None
    }

    /// The numbers of `name` as duals.
    fn numbers(&self, name: &str, values: &[f64]) -> Vec<Grad> {
        let start = self.input_of(name);
        values
            .iter()
            .enumerate()
            .map(|(i, &v)| match start {
                Some(k) => Grad::input(v, k + i, self.window),
                None => Grad::constant(v),
            })
            .collect()
    }
}

impl ParamsOf<Grad> for Lift<'_> {
    fn params(&self) -> &Params {
        self.params
    }
    fn scalar_of(&self, name: &str) -> Grad {
        self.numbers(name, &[self.params.scalar(name)])[0]
    }
    fn rgb_of(&self, name: &str) -> Rgb<Grad> {
        let n = self.numbers(name, &self.params.rgb(name).0);
        Rgb([n[0], n[1], n[2]])
    }
    fn vec2_of(&self, name: &str) -> [Grad; 2] {
        let n = self.numbers(name, &self.params.vec2(name));
        [n[0], n[1]]
    }
    fn rgb_pair_of(&self, name: &str) -> (Rgb<Grad>, Rgb<Grad>) {
        let (a, b) = self.params.rgb_pair(name);
        let n = self.numbers(name, &[a.0, b.0].concat());
        (Rgb([n[0], n[1], n[2]]), Rgb([n[3], n[4], n[5]]))
    }
}

/// [`crate::Bsdf::eval`] of a model given as [`BsdfOf<f64>`] (the f64 instance of its one code).
#[inline(always)]
pub fn eval_f64<B: BsdfOf<f64> + ?Sized>(
    b: &B,
    wi: crate::math::DVec3,
    wo: crate::math::DVec3,
    c: Component,
    mode: TransportMode,
) -> crate::Spectrum {
    b.eval_of(wi.into(), wo.into(), c, mode).into()
}

/// [`crate::Bsdf::pdf`] of a model given as [`BsdfOf<f64>`].
#[inline(always)]
pub fn pdf_f64<B: BsdfOf<f64> + ?Sized>(
    b: &B,
    wi: crate::math::DVec3,
    wo: crate::math::DVec3,
    c: Component,
    mode: TransportMode,
) -> f64 {
    b.pdf_of(wi.into(), wo.into(), c, mode)
}
