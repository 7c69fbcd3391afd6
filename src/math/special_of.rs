//! Special functions over bbm's number type (models/ndf/epd.rs needs ln Γ of a parameter):
//! the f64 function of [`super::special`] itself, and over dual numbers its value with the
//! derivative of the function. Apart from `special` so that the f64 functions, which
//! [`Real`] and [`Dual`] use, depend on neither.

use super::dual::Dual;
use super::packet::F64x4;
use super::real::Real;
use super::special::{digamma, ln_gamma};

/// The special functions that models evaluate over bbm's number type: the f64 function
/// itself, and over dual numbers its value with the derivative of the function.
pub trait SpecialOf: Real {
    /// [`ln_gamma`] (derivative ψ, [`digamma`]: the Lanczos form's own derivative agrees with
    /// it to its ~1e-15 relative accuracy).
    fn ln_gamma_of(self) -> Self;
}

impl SpecialOf for f64 {
    #[inline(always)]
    fn ln_gamma_of(self) -> Self {
        ln_gamma(self)
    }
}

impl<const N: usize> SpecialOf for Dual<N> {
    fn ln_gamma_of(self) -> Self {
        let dv = digamma(self.v);
        Dual {
            v: ln_gamma(self.v),
            d: self.d.map(|p| p * dv),
        }
    }
}

impl SpecialOf for F64x4 {
    #[inline(always)]
    fn ln_gamma_of(self) -> Self {
        self.map(ln_gamma)
    }
}
