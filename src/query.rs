//! The one policy for the inputs of a BSDF query that users give directly: the directions of
//! `bbm eval` and of the Python methods (`eval`, `pdf`, `sample`, `reflectance`, single and
//! batch forms), and the random numbers of `sample`. Both call these functions.
//!
//! The policy is to refuse, not to repair: the models take directions as given (a vector of
//! length 2 is not the direction it points in; scaling changes eval and pdf), so
//!
//! * a direction must be finite and of unit length within [`UNIT_TOLERANCE`]; it is then used
//!   as given (a hand-typed `0.707 0 0.707` works), except that a subnormal component (below
//!   2.2e-308 in magnitude) is taken as 0: some lobes divide by z and are not finite at a
//!   subnormal z (OrenNayar, DisneyPrincipled), and a z that small is on the horizon to any
//!   precision. A zero, NaN or infinite direction is refused in eval and pdf alike. A unit
//!   vector a hair above or below the horizon (z = 1e-300) is a valid direction with finite
//!   values (tests/registry.rs: `every_model_is_finite_everywhere`);
//! * random numbers must lie in [0, 1]; 1 is taken as [`ONE_MINUS_EPSILON`], the largest f64
//!   below 1 (pbrt's OneMinusEpsilon), so `u = (1, 1)` is a proper draw at the end of the
//!   range. NaN or a number outside [0, 1] is refused.
//!
//! The tools' own queries (checks, plots, renders) are built valid and are not filtered.

use crate::error::{Error, Result};
use crate::math::DVec3;

/// How far from 1 the length of a given direction may be.
pub const UNIT_TOLERANCE: f64 = 1e-3;

/// The largest f64 below 1: what a random number of 1 becomes.
pub const ONE_MINUS_EPSILON: f64 = 1.0 - f64::EPSILON / 2.0;

fn number(v: f64) -> String {
    crate::params::format_number(v)
}

fn vector(v: DVec3) -> String {
    format!("[{}]", v.to_array().map(number).join(", "))
}

/// Why a direction is refused (`None`: it is valid), in words that follow its name.
pub fn direction_problem(v: DVec3) -> Option<String> {
    if !v.is_finite() {
        return Some(format!("{} is not finite", vector(v)));
    }
    let len = v.length();
    if (len - 1.0).abs() <= UNIT_TOLERANCE {
        return None;
    }
    let hint = if len == 0.0 {
        "a zero vector has no direction".to_string()
    } else {
        format!("normalised it is {}", vector(v / len))
    };
    Some(format!(
        "{} is not a unit vector (length {}; {hint})",
        vector(v),
        number(len)
    ))
}

/// A random-number pair as used: each number in [0, 1], 1 taken as [`ONE_MINUS_EPSILON`];
/// the words of the refusal otherwise.
pub fn uniform_pair(u: [f64; 2]) -> std::result::Result<[f64; 2], String> {
    if u.iter().all(|x| (0.0..=1.0).contains(x)) {
        return Ok(u.map(|x| x.min(ONE_MINUS_EPSILON)));
    }
    Err(format!(
        "[{}, {}] is outside [0, 1]² (random numbers are uniform in [0, 1); 1 is taken as the largest number below it)",
        number(u[0]),
        number(u[1])
    ))
}

/// A valid direction as used: its subnormal components taken as 0.
pub fn flushed(v: DVec3) -> DVec3 {
    let f = |x: f64| if x.is_subnormal() { 0.0 } else { x };
    DVec3::new(f(v.x), f(v.y), f(v.z))
}

/// The directions of `v` as used ([`flushed`]; borrowed as they are when nothing changes),
/// refusing the first invalid one as `name[k]`.
pub fn directions<'a>(
    v: std::borrow::Cow<'a, [DVec3]>,
    name: &str,
) -> Result<std::borrow::Cow<'a, [DVec3]>> {
    if let Some((k, p)) = v
        .iter()
        .enumerate()
        .find_map(|(k, &d)| direction_problem(d).map(|p| (k, p)))
    {
        return Err(Error::Input(format!(
            "{name}[{k}]: the direction {p}; directions are used as given, so give unit vectors"
        )));
    }
    if v.iter().all(|&d| flushed(d) == d) {
        return Ok(v);
    }
    Ok(v.iter().map(|&d| flushed(d)).collect::<Vec<_>>().into())
}

/// The random numbers of `u` as used ([`uniform_pair`]), refusing the first invalid pair as
/// `name[k]`.
pub fn uniform_pairs(u: &mut [[f64; 2]], name: &str) -> Result<()> {
    for (k, p) in u.iter_mut().enumerate() {
        *p = uniform_pair(*p).map_err(|e| Error::Input(format!("{name}[{k}]: {e}")))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_vectors_pass_as_given_and_others_are_refused() {
        for ok in [
            DVec3::Z,
            DVec3::new(0.707, 0.0, 0.707),
            DVec3::new(1.0, 0.0, 5e-324),
            DVec3::new(0.0, 1.0, -1e-310),
        ] {
            assert_eq!(direction_problem(ok), None, "{ok}");
        }
        let refused = |v: DVec3, what: &str| {
            let p = direction_problem(v).unwrap_or_else(|| panic!("{v} accepted"));
            assert!(p.contains(what), "{p}");
        };
        refused(DVec3::Z * 2.0, "normalised it is [0, 0, 1]");
        refused(DVec3::new(0.0, 0.0, 1e-8), "not a unit vector");
        refused(DVec3::new(0.0, 0.0, 5e-324), "not a unit vector");
        refused(DVec3::ZERO, "a zero vector has no direction");
        refused(DVec3::new(f64::NAN, 0.0, 1.0), "not finite");
        refused(DVec3::new(0.0, f64::INFINITY, 1.0), "not finite");
        let e = directions(vec![DVec3::Z, DVec3::Z * 3.0].into(), "wo").unwrap_err();
        assert!(
            e.to_string().starts_with("wo[1]: the direction [0, 0, 3]"),
            "{e}"
        );
        let v = [DVec3::Z, DVec3::new(1.0, -1e-310, 5e-324)];
        let used = directions(v[..].into(), "wi").unwrap();
        assert_eq!(used[1], DVec3::X);
        assert!(matches!(used, std::borrow::Cow::Owned(_)));
        let kept = directions(v[..1].into(), "wi").unwrap();
        assert!(matches!(kept, std::borrow::Cow::Borrowed(_)));
    }

    #[test]
    fn random_numbers_in_the_unit_interval_one_becomes_the_largest_below() {
        assert_eq!(uniform_pair([0.0, 0.5]), Ok([0.0, 0.5]));
        assert_eq!(
            uniform_pair([1.0, 1.0]),
            Ok([ONE_MINUS_EPSILON, ONE_MINUS_EPSILON])
        );
        let below_one = f64::from_bits(1f64.to_bits() - 1);
        assert_eq!(ONE_MINUS_EPSILON.to_bits(), below_one.to_bits());
        for bad in [
            [-0.1, 0.5],
            [0.5, 1.5],
            [f64::NAN, 0.5],
            [0.5, f64::INFINITY],
        ] {
            assert!(uniform_pair(bad).is_err(), "{bad:?}");
        }
        let mut u = [[0.2, 0.3], [0.1, -1.0]];
        let e = uniform_pairs(&mut u, "u").unwrap_err().to_string();
        assert!(e.starts_with("u[1]: [0.1, -1] is outside"), "{e}");
    }
}
