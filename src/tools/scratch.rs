//! The vectors a work unit fills, kept per thread and reused by the next unit (checks and
//! plots): a fresh vector per unit faults in megabytes of memory per unit.

use crate::bsdf::BsdfSample;
use crate::math::DVec3;
use crate::spectrum::Spectrum;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The vectors a work unit fills (directions, random numbers, the model's answers), kept per
/// thread and reused by the next unit, so that a run does not fault in megabytes of fresh
/// memory per unit (that cost about a tenth of a check's time). A unit that starts inside
/// another on the same thread (a model running its own parallel loop) gets fresh ones.
#[derive(Default)]
pub(crate) struct Scratch {
    pub wi: Vec<DVec3>,
    pub wo: Vec<DVec3>,
    pub u: Vec<[f64; 2]>,
    pub f: Vec<Spectrum>,
    pub p: Vec<f64>,
    pub p2: Vec<f64>,
    /// Indices (e.g. the pixel of each query).
    pub idx: Vec<usize>,
    pub s: Vec<Option<BsdfSample>>,
}

impl Scratch {
    /// `wo` repeated `n` times.
    pub fn same_wo(&mut self, wo: DVec3, n: usize) {
        self.wo.clear();
        self.wo.resize(n, wo);
    }
    /// `n` pairs of uniform numbers from `rng`.
    pub fn uniforms(&mut self, rng: &mut Xoshiro256PlusPlus, n: usize) {
        self.u.clear();
        self.u
            .extend((0..n).map(|_| crate::stream::uniform_pair(rng)));
    }
}

thread_local! {
    static SCRATCH: std::cell::Cell<Option<Box<Scratch>>> = const { std::cell::Cell::new(None) };
}

/// Run `job` with this thread's [`Scratch`].
pub(crate) fn with_scratch<R>(job: impl FnOnce(&mut Scratch) -> R) -> R {
    let mut s = SCRATCH.take().unwrap_or_default();
    let r = job(&mut s);
    SCRATCH.set(Some(s));
    r
}
