//! Numbers as BBM prints them: C++ streams' default `%g` with 6 significant digits, and lists
//! and direction pairs of such numbers. Check reports print their figures through these so that
//! bbm's lines read like checkBsdf's.

use crate::math::DVec3;

/// A number as C++ streams print it (6 significant digits, %g).
pub fn fmt_g(x: f64) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if x == 0.0 {
        return "0".into();
    }
    let s = format!("{:.5e}", x);
    let (mant, exp) = s.split_once('e').expect("exponent");
    let exp: i32 = exp.parse().expect("exponent");
    let trim = |m: &str| -> String {
        if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            m.to_string()
        }
    };
    if !(-5..6).contains(&exp) {
        format!(
            "{}e{}{:02}",
            trim(mant),
            if exp < 0 { '-' } else { '+' },
            exp.abs()
        )
    } else {
        let decimals = (5 - exp).max(0) as usize;
        trim(&format!("{:.*}", decimals, x))
    }
}

/// `[a, b, c]` with [`fmt_g`] numbers.
pub fn fmt_list(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| fmt_g(x)).collect();
    format!("[{}]", parts.join(", "))
}

pub fn fmt_vec3(v: DVec3) -> String {
    fmt_list(&[v.x, v.y, v.z])
}

pub fn fmt_pair(p: (DVec3, DVec3)) -> String {
    format!("[{}, {}]", fmt_vec3(p.0), fmt_vec3(p.1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_like_cpp_streams() {
        assert_eq!(fmt_g(0.500794), "0.500794");
        assert_eq!(fmt_g(0.5), "0.5");
        assert_eq!(fmt_g(1.0), "1");
        assert_eq!(fmt_g(123456789.0), "1.23457e+08");
        assert_eq!(fmt_g(1.5e-7), "1.5e-07");
        assert_eq!(fmt_g(-0.000123456), "-0.000123456");
        assert_eq!(fmt_list(&[0.0, 0.0, 1.0]), "[0, 0, 1]");
    }
}
