//! One-dimensional adaptive Gauss–Legendre quadrature for smooth integrands (the masking
//! tables of EPD and SGD, SGD's normalisation): a coarse pass of 8-point rules over equal
//! panels gives the scale of the result, then each panel is halved until the two halves agree
//! with it within its share of the tolerance.

/// 8-point Gauss–Legendre nodes and weights on [−1, 1] (positive half); the generic rules of
/// models/ndf/smith.rs use them too.
pub const GL8_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
pub const GL8_W: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// The 8-point Gauss–Legendre rule on [a, b].
pub fn gl8(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
    let mut s = 0.0;
    for k in 0..4 {
        s += GL8_W[k] * (f(c - h * GL8_X[k]) + f(c + h * GL8_X[k]));
    }
    s * h
}

/// Halve [a, b] (whose one-rule estimate is `whole`) until the halves agree within `tol`, at
/// most `depth` times.
pub fn adaptive(f: &impl Fn(f64) -> f64, a: f64, b: f64, whole: f64, tol: f64, depth: u32) -> f64 {
    let m = 0.5 * (a + b);
    let (l, r) = (gl8(f, a, m), gl8(f, m, b));
    if depth == 0 || (l + r - whole).abs() <= tol {
        return l + r;
    }
    adaptive(f, a, m, l, 0.5 * tol, depth - 1) + adaptive(f, m, b, r, 0.5 * tol, depth - 1)
}

/// ∫_a^b f over `PANELS` equal panels, refined to a relative accuracy of about `rel` (of the
/// coarse total); 0 when the coarse total is not positive.
pub fn integrate<const PANELS: usize>(f: &impl Fn(f64) -> f64, a: f64, b: f64, rel: f64) -> f64 {
    let h = (b - a) / PANELS as f64;
    let mut coarse = [0.0; PANELS];
    for (k, c) in coarse.iter_mut().enumerate() {
        *c = gl8(f, a + k as f64 * h, a + (k + 1) as f64 * h);
    }
    let total: f64 = coarse.iter().sum();
    if total.is_nan() || total <= 0.0 {
        return 0.0;
    }
    let tol = rel * total / PANELS as f64;
    let mut sum = 0.0;
    for (k, c) in coarse.iter().enumerate() {
        sum += adaptive(f, a + k as f64 * h, a + (k + 1) as f64 * h, *c, tol, 12);
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_integrals_to_their_tolerance() {
        let v = integrate::<8>(&|x: f64| (-x * x).exp(), 0.0, 10.0, 1e-12);
        assert!((v - 0.5 * std::f64::consts::PI.sqrt()).abs() < 1e-12, "{v}");
        let v = integrate::<4>(&|x: f64| x.sqrt(), 0.0, 1.0, 1e-10);
        assert!((v - 2.0 / 3.0).abs() < 1e-9, "{v}");
        assert_eq!(integrate::<4>(&|_| 0.0, 0.0, 1.0, 1e-9), 0.0);
    }
}
