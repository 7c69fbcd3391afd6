//! Smith's Λ for an isotropic slope distribution P22(ρ) (∫ P22 d²slope = 1), by quadrature
//! (used where no closed form exists: the EPD and SGD masking tables).
//!
//! For μ = cot θ_v, Λ(μ) = (1/μ) ∫∫_{x > μ} (x − μ) P22 dx dy. In polar coordinates the
//! inner integral over the angle is 2(√(ρ² − μ²) − μ acos(μ/ρ)); with ρ = μ cosh u:
//!
//! Λ = 2 μ² ∫₀^∞ P22(μ cosh u) cosh u sinh u (sinh u − atan(sinh u)) du,
//!
//! a smooth integrand (the ε^(3/2) behaviour at ρ = μ is absorbed by the substitution).

use crate::math::quadrature::integrate;

/// s − atan(s), accurate for small s.
fn s_minus_atan(s: f64) -> f64 {
    if s < 0.05 {
        let s2 = s * s;
        s * s2 * (1.0 / 3.0 - s2 * (1.0 / 5.0 - s2 * (1.0 / 7.0 - s2 * (1.0 / 9.0))))
    } else {
        s - s.atan()
    }
}

/// ∫₀^{u_max} (μ cosh u)(μ sinh u)(sinh u − atan sinh u) p22(μ cosh u) du over `PANELS`
/// panels to about `rel` relative, where P22 = scale · p22 and p22 is negligible beyond
/// ρ = μ cosh u_max; Λ = 2·scale·this.
pub fn lambda_integral<const PANELS: usize>(
    mu: f64,
    u_max: f64,
    rel: f64,
    p22: impl Fn(f64) -> f64,
) -> f64 {
    // μ is folded into the hyperbolic factors, so nothing overflows for small μ.
    let f = |u: f64| {
        if u <= 0.0 {
            return 0.0;
        }
        let e = u.exp();
        let ch = 0.5 * (e + 1.0 / e);
        let sh = if u < 1e-3 {
            u.sinh()
        } else {
            0.5 * (e - 1.0 / e)
        };
        let (mch, msh) = (mu * ch, mu * sh);
        mch * msh * s_minus_atan(sh) * p22(mch)
    };
    integrate::<PANELS>(&f, 0.0, u_max, rel)
}

/// u_max = acosh(ρ_max/μ) for ln ρ_max and ln μ (in log form for huge ratios); `None` when
/// ρ_max ≤ μ (then Λ = 0).
pub fn u_max(ln_rho_max: f64, ln_mu: f64) -> Option<f64> {
    if ln_rho_max <= ln_mu {
        return None;
    }
    let lr = ln_rho_max - ln_mu;
    Some(if lr > 20.0 {
        lr + 2f64.ln()
    } else {
        lr.exp().acosh()
    })
}
