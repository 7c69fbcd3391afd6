//! Tests of the He family (shared physics in `super`).
use super::*;
use crate::generic::BsdfOf;
use crate::math::dual::Grad;
use crate::math::special;
use crate::models::fresnel::complex::Complex;
use crate::testing::{assert_sample_matches_pdf, integrate, max_albedo};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::FRAC_PI_2;

fn he(variant: Variant, s0: f64, tau: f64, n: f64, k: f64) -> HeBase<Complex> {
    HeBase::new("He", vec![], s0, tau, Complex::scalar(n, k), variant)
}

fn ref_dirs() -> (DVec3, DVec3) {
    (
        DVec3::new(0.3, -0.05, 0.9).normalize(),
        DVec3::new(-0.4, 0.1, 0.8).normalize(),
    )
}

fn assert_close(a: Spectrum, b: [f64; 3], rel: f64) {
    for c in 0..3 {
        assert!(
            (a[c] - b[c]).abs() <= rel * b[c].abs() + 1e-30,
            "{:?} vs {b:?}",
            a.0
        );
    }
}

#[test]
fn westin_form_matches_bbm_values_of_the_spec() {
    // BBM 0.5.1 (float) values, bbm-models.md section 7, for HeWestin, whose eq. 78 is the
    // paper's. At the first directions BBM's stopping rule converges only red (0.0773824):
    // its green and blue, 0.0771052 and 0.071907, are cut short by 0.09 % and 6.6 %
    // (reproduced with BBM's rule in `bbm_rules`); bbm's converged values are pinned here and
    // checked against a brute-force series in `every_channel_of_d_converges_...`.
    let (i, o) = ref_dirs();
    assert_close(
        he(HE_WESTIN, 0.18, 3.0, 1.3, 0.0).brdf(i, o),
        [0.0773826, 0.0771785, 0.0769513],
        2e-5,
    );
    assert_close(
        he(HE_WESTIN, 0.5, 5.0, 1.3, 0.0).brdf(i, o),
        [0.0356726; 3],
        2e-5,
    );
    let h = he(HE, 0.18, 3.0, 1.3, 0.0);
    assert!(
        (h.reflectance(o, Component::ALL, TransportMode::Radiance)[0] - 0.0224485).abs() < 1e-7
    );
    // BBM draws (0.406936, −0.226549, 0.884917) for ξ = (0.3, 0.7) (pdf 4.57662, 1.6 % too
    // large: its Jacobian bug). bbm's table tabulates bbm's f(h, h), whose green and blue are
    // converged where BBM's are cut short, so the same ξ lands 0.003 away, with the exact pdf.
    let w = he(HE_WESTIN, 0.18, 3.0, 1.3, 0.0);
    let s = w
        .sample(o, [0.3, 0.7], Component::ALL, TransportMode::Radiance)
        .unwrap();
    assert!((s.direction - DVec3::new(0.406936, -0.226549, 0.884917)).length() < 3e-3);
    assert!((s.direction - DVec3::new(0.406114, -0.229079, 0.884643)).length() < 2e-6);
    let p = w.pdf(s.direction, o, Component::ALL, TransportMode::Radiance);
    assert!((s.pdf / p - 1.0).abs() < 1e-12);
}

/// S1(i)·S1(o) of a variant.
fn shadowing(m: &HeBase<Complex>, i: DVec3, o: DVec3) -> f64 {
    m.s1(i) * m.s1(o)
}

/// Parameter sets where the formulations are compared: the defaults, the validation report's
/// sharp and rough sets, a conductor and random ones.
fn compared_sets() -> Vec<(f64, f64, f64, f64)> {
    let mut v = vec![
        (0.18, 3.0, 1.3, 0.0),
        (0.045, 30.0, 1.3, 0.0),
        (0.72, 0.375, 1.3, 0.0),
        (0.18, 3.0, 1.5, 1.5),
        (0.5, 5.0, 2.0, 0.0),
    ];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(78);
    for _ in 0..6 {
        v.push((
            rng.gen::<f64>() * 0.6 + 0.01,
            rng.gen::<f64>() * 8.0 + 0.2,
            rng.gen::<f64>() * 2.0 + 1.05,
            0.0,
        ));
    }
    v
}

fn random_pairs(n: usize, seed: u64) -> Vec<(DVec3, DVec3)> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut d = || spherical::from_angles(rng.gen::<f64>() * 2.0 * PI, rng.gen::<f64>() * 1.55);
    (0..n).map(|_| (d(), d())).collect()
}

#[test]
fn he_is_hewestin_with_eq25_as_printed() {
    // He and HeWestin share eq. 78 as the paper writes it (the exponent −v_xy²τ²/(4m) with
    // v = k(k_r − k_i), k = 2π/λ, i.e. Westin's v_xy²τ²π²/λ²); they differ only in eq. 25's
    // exp(−x²). So D is the same to the bit and He/HeWestin is the ratio of the shadowing terms.
    for (s0, tau, n, k) in compared_sets() {
        let a = he(HE, s0, tau, n, k);
        let w = he(HE_WESTIN, s0, tau, n, k);
        for (i, o) in random_pairs(300, 25) {
            assert_eq!(a.d(i, o), w.d(i, o), "σ0 {s0} τ {tau}: {i} {o}");
            let (fa, fw) = (a.brdf(i, o), w.brdf(i, o));
            let ratio = shadowing(&a, i, o) / shadowing(&w, i, o);
            for c in 0..3 {
                assert!(
                    (fa[c] - fw[c] * ratio).abs() <= 1e-12 * fa[c].abs() + 2.0 * F_ABSOLUTE,
                    "σ0 {s0} τ {tau} {i} {o}: {fa:?} vs {fw:?} × {ratio}"
                );
            }
        }
    }
}

#[test]
fn nganhe_is_hewestin_with_a_real_index() {
    // NganHe(albedo = 1, eta = n) is HeWestin(eta = [n, 0]): Cook's Fresnel is the complex
    // one with k = 0.
    for (s0, tau, n, _) in compared_sets() {
        let w = he(HE_WESTIN, s0, tau, n, 0.0);
        let ngan = crate::testing::model(&format!(
            "NganHe(albedo = 1, roughness = {s0}, autocorrelation = {tau}, eta = {n})"
        ));
        for (i, o) in random_pairs(200, 26) {
            let (a, b) = (
                ngan.eval(i, o, Component::ALL, TransportMode::Radiance),
                w.brdf(i, o),
            );
            for c in 0..3 {
                assert!(
                    (a[c] - b[c]).abs() <= 1e-12 * b[c] + 1e-300,
                    "{a:?} vs {b:?}"
                );
            }
        }
    }
}

#[test]
fn he_pinned_values_at_the_specs_directions() {
    // bbm's He and HeHolzschuch where BBM's section 7 lists its Regular-exponent values
    // (reproduced with BBM's rules in `bbm_rules`): the Westin-form values above times the
    // eq. 25 ratio, and HeHolzschuch equal to HeWestin (the same series; g < 18 here).
    let (i, o) = ref_dirs();
    let a = he(HE, 0.18, 3.0, 1.3, 0.0);
    let w = he(HE_WESTIN, 0.18, 3.0, 1.3, 0.0);
    let ratio = shadowing(&a, i, o) / shadowing(&w, i, o);
    assert!((ratio - 0.971_736).abs() < 1e-6, "{ratio}");
    let westin = [0.0773826, 0.0771785, 0.0769513];
    assert_close(a.brdf(i, o), westin.map(|x| x * ratio), 2e-5);
    assert_close(
        he(HE_HOLZSCHUCH, 0.18, 3.0, 1.3, 0.0).brdf(i, o),
        westin,
        2e-5,
    );
}

#[test]
fn heholzschuch_sums_the_series_where_the_others_take_the_rough_limit() {
    // Below g = 18 HeHolzschuch and HeWestin are the same model; above it HeWestin blends
    // in Beckmann's rough limit and HeHolzschuch keeps the converged series, which the limit
    // approaches as g grows (HeHolzschuch takes it beyond g = 10⁵, where it is within 1e-4).
    let (i, o) = ref_dirs();
    let h = he(HE_HOLZSCHUCH, 0.18, 3.0, 1.3, 0.0);
    let w = he(HE_WESTIN, 0.18, 3.0, 1.3, 0.0);
    assert_eq!(h.brdf(i, o), w.brdf(i, o));
    // The limit's relative error is about (a² − 4a + 2)/(2g) at E = a·g: at most 1.1/g in
    // the lobe's core (a ≤ 3), more in its far tail, but there below 1e-6 of the lobe's peak
    // 1/g once g ≥ 10⁵.
    let rough = |g: f64, e: f64| (-e / g).exp() / g;
    for g in [20.0, 1e3, 1e5] {
        for a in [0.0, 0.3, 1.0, 3.0, 8.0, 20.0] {
            let e = a * g;
            let s = series::sum(f64::ln(g), e, 0.0, 0.0).value();
            let r = rough(g, e);
            let predicted = (a * a - 4.0 * a + 2.0) / (2.0 * g);
            if a <= 3.0 {
                assert!(
                    (s / r - 1.0).abs() <= 1.1 / g * 1.2,
                    "g {g} E/g {a}: {s} vs {r}"
                );
            }
            if g >= 1e3 {
                assert!((s / r - 1.0 - predicted).abs() < 0.3 * predicted.abs() + 1e-6);
            }
            if g >= SERIES_LIMIT {
                // Relative to the lobe's peak 1/g, the error is at most 1.1/g = 1.1e-5.
                assert!((s - r).abs() * g < 1.1e-5, "g {g} E/g {a}: {s} vs {r}");
            }
        }
    }
    // Rough surfaces: the series of HeHolzschuch against HeWestin's rough limit.
    let hr = he(HE_HOLZSCHUCH, 0.72, 0.375, 1.3, 0.0);
    let wr = he(HE_WESTIN, 0.72, 0.375, 1.3, 0.0);
    let n = DVec3::new(0.2, 0.1, 0.97).normalize();
    let (a, b) = (hr.brdf(n, reflect_z(n)), wr.brdf(n, reflect_z(n)));
    for c in 0..3 {
        assert!(
            a[c] > 0.0 && (a[c] / b[c] - 1.0).abs() < 0.05,
            "{a:?} vs {b:?}"
        );
    }
}

/// Eq. 76 written out literally (the form BBM evaluates), for comparison.
fn g_literal(i: DVec3, o: DVec3) -> f64 {
    let v = i + o;
    let vs = (v.length_squared() / v.z).powi(2);
    let kk = -i.dot(o);
    let a = o.y * i.x - o.x * i.y;
    let pi_ = o.z + kk * i.z;
    let pr = i.z + kk * o.z;
    let denom = (1.0 - kk * kk).powi(2);
    let nom = (a * a + pi_ * pi_) * (a * a + pr * pr) / ((1.0 - o.z * o.z) * (1.0 - i.z * i.z));
    if denom > EPS {
        vs * nom / denom
    } else {
        1.0
    }
}

#[test]
fn g_is_the_literal_eq76_and_has_a_limit_at_the_normal() {
    let h = he(HE, 0.18, 3.0, 1.3, 0.0);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    for _ in 0..1000 {
        let i = spherical::from_angles(rng.gen::<f64>() * 2.0 * PI, rng.gen::<f64>() * 1.5 + 0.01);
        let o = spherical::from_angles(rng.gen::<f64>() * 2.0 * PI, rng.gen::<f64>() * 1.5 + 0.01);
        if (1.0 - i.dot(o).powi(2)).powi(2) <= EPS {
            continue; // BBM's patched cone, where the literal form is 0/0
        }
        let (a, b) = (h.g(i, o), g_literal(i, o));
        assert!((a - b).abs() <= 1e-9 * b, "{a} vs {b}");
    }
    // At the normal the literal form is 0/0 (BBM: NaN); bbm gives the limit.
    let o = DVec3::new(-0.6, 0.0, 0.8);
    assert!(g_literal(DVec3::Z, o).is_nan());
    let at = h.brdf(DVec3::Z, o);
    let near = h.brdf(spherical::from_angles(0.3, 1e-8), o);
    assert!(at.is_finite() && at[0] > 0.0);
    assert_close(at, near.0, 1e-5);
    assert_eq!(h.brdf(o, DVec3::Z), at);
}

#[test]
fn eval_is_continuous_at_the_retro_reflection() {
    // BBM sets G = 1 where (1 − (i·o)²)² ≤ eps (within ~1° of i = o), 4/cos²θ below eq. 76's
    // value just outside that cone; bbm's eval follows eq. 76 on both sides. (A short
    // autocorrelation length, so that D itself varies slowly across the cone.)
    let h = he(HE, 0.18, 0.3, 1.3, 0.0);
    let o = spherical::from_angles(0.4, 0.5);
    let at = h.brdf(o, o);
    let inside = h.brdf(spherical::from_angles(0.4, 0.5 + 0.5f64.to_radians()), o);
    let outside = h.brdf(spherical::from_angles(0.4, 0.5 + 1.5f64.to_radians()), o);
    for c in 0..3 {
        assert!(
            (inside[c] / at[c] - 1.0).abs() < 0.05,
            "{inside:?} vs {at:?}"
        );
        assert!(
            (outside[c] / inside[c] - 1.0).abs() < 0.1,
            "{outside:?} vs {inside:?}"
        );
    }
    let v = o + o;
    assert!((h.g(o, o) - (v.length_squared() / v.z).powi(2)).abs() < 1e-12);
    // BBM's rule is kept only for the sampling table's backscatter values.
    let bbm = h.brdf_with(o, o, true);
    assert!((at[0] / bbm[0] - 4.0 / (o.z * o.z)).abs() < 1e-9 * at[0] / bbm[0]);
}

#[test]
fn every_channel_of_d_converges_to_the_series_tolerance() {
    // D's series against a brute-force long sum of eq. 78, every channel (BBM's rule cut the
    // channels with larger g short: 7 % in blue here), at the specular direction and off it.
    let h = he(HE, 0.18, 3.0, 1.3, 0.0);
    for (i, o) in [
        (
            spherical::from_angles(0.0, 0.2),
            reflect_z(spherical::from_angles(0.0, 0.2)),
        ),
        ref_dirs(),
        (
            DVec3::new(0.000447339, 0.778496276, 0.627649064),
            DVec3::new(0.497542981, -0.68087902, 0.537452083),
        ),
    ] {
        let i = i.normalize();
        let o = o.normalize();
        let (t, _) = h.d_series(i, o, h.sigma(i, o), [0.0; 3], true);
        let sigma = h.sigma(i, o);
        let vxy2 = (i.truncate() + o.truncate()).length_squared();
        for c in 0..3 {
            let l = WAVELENGTH[c];
            let g = (2.0 * PI * sigma * (i.z + o.z) / l).powi(2);
            let e = vxy2 * 9.0 * PI * PI / (l * l);
            let brute: f64 = (1..2000)
                .map(|m| {
                    let m = m as f64;
                    (m * g.ln() - g - special::ln_gamma(m + 1.0) - m.ln() - e / m).exp()
                })
                .sum();
            assert!(
                (t[c] / brute - 1.0).abs() <= series::TOLERANCE,
                "{c}: {} vs {brute}",
                t[c]
            );
        }
    }
}

#[test]
fn finite_everywhere() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
    let mut dirs = vec![
        DVec3::Z,
        -DVec3::Z,
        DVec3::X,
        DVec3::new(0.6, 0.0, 0.8),
        DVec3::new(-0.6, 0.0, 0.8),
        DVec3::new(1.0, 0.0, 1e-300).normalize(),
        DVec3::new(-1.0, 0.0, 5e-324),
        DVec3::new(0.0, 1.0, 1e-9).normalize(),
        DVec3::new(1e-9, 0.0, 1.0).normalize(),
        DVec3::new(0.3, 0.2, -0.9).normalize(),
    ];
    for _ in 0..20 {
        dirs.push(spherical::from_angles(
            rng.gen::<f64>() * 6.3,
            rng.gen::<f64>() * PI,
        ));
    }
    let variants = [HE, HE_WESTIN, HE_HOLZSCHUCH];
    for trial in 0..120 {
        let pick = |rng: &mut Xoshiro256PlusPlus, lo: f64, hi: f64| match trial % 6 {
            0 => lo,
            1 => hi,
            _ => lo + rng.gen::<f64>() * (hi - lo),
        };
        let s0 = pick(&mut rng, 0.0, 10.0);
        let tau = pick(&mut rng, 0.0, 110.0);
        let n = pick(&mut rng, 0.1, 5.0);
        let k = pick(&mut rng, 0.0, 10.0);
        let m = he(variants[trial % 3], s0, tau, n, k);
        let cook = HeBase::new(
            "NganHe",
            vec![],
            s0,
            tau,
            crate::models::fresnel::cook::Cook {
                eta: 1.0 + (n - 0.1) / 4.9 * 4.0,
            },
            HE_WESTIN,
        );
        let models: [&dyn Bsdf; 2] = [&m, &cook];
        for b in models {
            for c in [
                Component::ALL,
                Component::SPECULAR,
                Component::DIFFUSE,
                Component::NONE,
            ] {
                for &o in &dirs {
                    assert!(b.reflectance(o, c, TransportMode::Radiance).is_finite());
                    for u in [[0.0, 0.0], [0.3, 0.7], [1.0, 1.0], [0.999, 0.1]] {
                        if let Some(s) = b.sample(o, u, c, TransportMode::Radiance) {
                            assert!(s.pdf.is_finite() && s.direction.is_finite());
                        }
                    }
                    for &i in &dirs {
                        let v = b.eval(i, o, c, TransportMode::Radiance);
                        let p = b.pdf(i, o, c, TransportMode::Radiance);
                        assert!(
                            v.is_finite() && p.is_finite() && p >= 0.0,
                            "σ0 {s0} τ {tau} η {n}+{k}i {c} i {i} o {o}: {v:?} {p}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn components_without_energy_do_not_sample() {
    let h = he(HE, 0.18, 3.0, 1.3, 0.0);
    let (i, o) = ref_dirs();
    assert!(h
        .eval(i, o, Component::DIFFUSE, TransportMode::Radiance)
        .is_zero());
    assert!(h
        .sample(o, [0.3, 0.7], Component::DIFFUSE, TransportMode::Radiance)
        .is_none());
    assert_eq!(
        h.pdf(i, o, Component::DIFFUSE, TransportMode::Radiance),
        0.0
    );
    assert!(h.pdf(i, o, Component::SPECULAR, TransportMode::Radiance) > 0.0);
    // Units share the table (no model uses the unit).
    assert_eq!(
        h.pdf(i, o, Component::ALL, TransportMode::Radiance),
        h.pdf(i, o, Component::ALL, TransportMode::Importance)
    );
}

#[test]
fn pdf_integrates_to_one_and_matches_samples() {
    let w = he(HE_WESTIN, 0.18, 3.0, 1.3, 0.0);
    let p = |wi: DVec3| w.pdf(wi, DVec3::Z, Component::ALL, TransportMode::Radiance);
    // BBM: 1.01589 (Jacobian bug); the tolerance catches it.
    let s = integrate(p, FRAC_PI_2, 4000, 8);
    assert!((s - 1.0).abs() < 3e-3, "∫pdf = {s}");
    let o = spherical::from_angles(0.5, 1.1);
    let s = integrate(
        |wi| w.pdf(wi, o, Component::ALL, TransportMode::Radiance),
        FRAC_PI_2,
        2000,
        300,
    );
    assert!(s <= 1.0 + 3e-3, "∫pdf = {s}");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    for _ in 0..5000 {
        let u = [rng.gen(), rng.gen()];
        assert_sample_matches_pdf(&w, o, u, Component::ALL);
    }
}

#[test]
fn directional_albedo_is_at_most_one_at_every_angle() {
    // With eq. 78's normalisation π²τ²/(4λ²) and the wave number in its exponent the lobe
    // integrates to at most 1 (the Kirchhoff series sums to (1 − e^{−g})·π/4 before S, G and
    // F): no clamping. The validation report's sets, a conductor and a near-perfect mirror.
    let sets = [
        (0.18, 3.0, 1.3, 0.0),
        (0.045, 30.0, 1.3, 0.0),
        (0.72, 0.375, 1.3, 0.0),
        (0.18, 3.0, 1.5, 1.5),
        (0.3, 2.0, 0.2, 3.0),
    ];
    for variant in [HE, HE_WESTIN, HE_HOLZSCHUCH] {
        for (s0, tau, n, k) in sets {
            let m = he(variant, s0, tau, n, k);
            for deg in [0.0, 20.0, 40.0, 60.0, 75.0, 85.0, 89.5] {
                let o = spherical::from_angles(0.3, f64::to_radians(deg));
                let (a, err) = max_albedo(|i, o| m.brdf(i, o), o);
                assert!(
                    a + err <= 1.0 && a > 0.0,
                    "{variant:?} σ0 {s0} τ {tau} η {n}+{k}i at {deg}°: albedo {a} ± {err}"
                );
            }
        }
    }
}

/// Central differences with one Richardson step along input `j` of `x0` (the step h of the
/// registry's gradient test), and its gap to the same extrapolation from h/2.
fn richardson_along(f: &impl Fn(Inputs) -> [f64; 4], x0: Inputs, j: usize) -> [[f64; 4]; 2] {
    let h = 1e-3 * x0[j].abs().max(0.05);
    let c = |h: f64| {
        let (mut a, mut b) = (x0, x0);
        a[j] += h;
        b[j] -= h;
        let (fa, fb) = (f(a), f(b));
        [0, 1, 2, 3].map(|k| (fa[k] - fb[k]) / (2.0 * h))
    };
    let (c1, c2, c4) = (c(h), c(h / 2.0), c(h / 4.0));
    let r1 = [0, 1, 2, 3].map(|k| (4.0 * c2[k] - c1[k]) / 3.0);
    let r2 = [0, 1, 2, 3].map(|k| (4.0 * c4[k] - c2[k]) / 3.0);
    [r1, [0, 1, 2, 3].map(|k| r1[k] - r2[k])]
}

/// The inputs of the dual-number check: σ0, τ, the green n, the blue k, wi.x and wo.z.
type Inputs = [f64; 6];

/// A He model and direction pair whose inputs are varied.
#[derive(Clone, Copy)]
struct Case {
    variant: Variant,
    n: [f64; 3],
    k: [f64; 3],
    wi: DVec3,
    wo: DVec3,
}

impl Case {
    fn inputs(&self, s0: f64, tau: f64) -> Inputs {
        [s0, tau, self.n[1], self.k[2], self.wi.x, self.wo.z]
    }

    /// eval (r, g, b) and pdf of the f64 model at the inputs `x`.
    fn values(&self, x: Inputs) -> [f64; 4] {
        let (mut n, mut k, mut wi, mut wo) = (self.n, self.k, self.wi, self.wo);
        (n[1], k[2], wi.x, wo.z) = (x[2], x[3], x[4], x[5]);
        let fresnel = Complex {
            n: Rgb(n),
            k: Rgb(k),
        };
        let m = HeBase::new("He", vec![], x[0], x[1], fresnel, self.variant);
        let f = m.eval(wi, wo, Component::ALL, TransportMode::Radiance);
        [
            f[0],
            f[1],
            f[2],
            m.pdf(wi, wo, Component::ALL, TransportMode::Radiance),
        ]
    }

    /// The same over dual numbers, input j in slot j.
    fn duals(&self, x: Inputs) -> [Grad; 4] {
        let (v, c) = (Grad::variable, Grad::constant);
        let (n, k) = (self.n, self.k);
        let fresnel = Complex {
            n: Rgb([c(n[0]), v(x[2], 2), c(n[2])]),
            k: Rgb([c(k[0]), c(k[1]), v(x[3], 3)]),
        };
        let m = HeBase::new("He", vec![], v(x[0], 0), v(x[1], 1), fresnel, self.variant);
        let (wi, wo) = (self.wi, self.wo);
        let wi = V3::new(v(x[4], 4), c(wi.y), c(wi.z));
        let wo = V3::new(c(wo.x), c(wo.y), v(x[5], 5));
        let f = m.eval_of(wi, wo, Component::ALL, TransportMode::Radiance);
        let p = m.pdf_of(wi, wo, Component::ALL, TransportMode::Radiance);
        [f.0[0], f.0[1], f.0[2], p]
    }
}

#[test]
fn dual_derivatives_of_every_variant_agree_with_differences() {
    // The series (g below 18, and HeHolzschuch's far above it), the rough approximation and
    // the blend between them, a complex index differing per channel; eval and pdf (whose
    // table is built over dual numbers).
    //
    // The f64 value has steps: the series' terms are chosen on the values (where the walk
    // starts and stops), so where a small change of an input changes that choice the value
    // moves by up to the series' tolerance (1.2e-7 relative), as often as every 1e-3
    // relative change of σ0 at g ~ 500. The derivative is that of the smooth piece; a
    // difference whose stencil straddles a step measures the step instead. Such a stencil
    // shows as a gap between the extrapolations from h and from h/2 (wherever a step lies
    // in the stencil, the error it puts into the first is at most the gap; for a smooth
    // function the gap is O(h⁴)), and is not compared: a gap below 5e-7 of the difference
    // keeps the comparison valid at 1e-6.
    let dir = spherical::from_angles;
    let (n, k) = ([1.3, 1.5, 1.7], [0.0, 0.5, 1.0]);
    let metal = ([0.2, 0.25, 0.3], [3.0, 2.5, 2.0]);
    let (mut failures, mut compared, mut stepped) = (vec![], 0, 0);
    for (variant, s0, tau, (n, k)) in [
        (HE, 0.18, 3.0, (n, k)),
        (HE_WESTIN, 0.3, 4.0, metal),
        (HE_WESTIN, 0.36, 4.0, metal),
        (HE_HOLZSCHUCH, 0.5, 5.0, (n, k)),
        (HE, 2.0, 20.0, metal),
    ] {
        for (wi, wo) in [
            (dir(0.3, 0.4), dir(3.3, 0.5)),
            (dir(1.0, 0.9), dir(5.0, 0.2)),
            (dir(2.0, 1.1), dir(2.2, 0.3)),
        ] {
            let case = Case {
                variant,
                n,
                k,
                wi,
                wo,
            };
            let x0 = case.inputs(s0, tau);
            let value = case.values(x0);
            let exact = case.duals(x0);
            assert_eq!(exact.map(|d| d.v.to_bits()), value.map(f64::to_bits));
            for j in 0..6 {
                let [numeric, gap] = richardson_along(&|x| case.values(x), x0, j);
                for c in 0..4 {
                    let (e, d) = (exact[c].d[j], numeric[c]);
                    let floor = 1e-10 * value[c].abs().max(1e-3);
                    if gap[c].abs() > 5e-7 * d.abs() + floor / 2.0 {
                        stepped += 1;
                        continue;
                    }
                    compared += 1;
                    if (e - d).abs() > 1e-6 * d.abs() + floor {
                        failures.push(format!(
                            "{variant:?} σ0 {s0} τ {tau} {wi} {wo}: d[{c}]/d x{j} {e} vs {d}"
                        ));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Most stencils are smooth: the check is not emptied by the steps.
    assert!(
        compared >= 4 * stepped,
        "{compared} compared, {stepped} across a step"
    );
}

#[test]
fn a_wrong_dual_derivative_is_caught() {
    // The comparison above on a planted defect: σ0's derivative off by 1e-5 relative.
    let case = Case {
        variant: HE,
        n: [1.3; 3],
        k: [0.0; 3],
        wi: spherical::from_angles(0.3, 0.4),
        wo: spherical::from_angles(3.3, 0.5),
    };
    let x0 = case.inputs(0.18, 3.0);
    let exact = case.duals(x0)[0].d[0];
    let [numeric, gap] = richardson_along(&|x| case.values(x), x0, 0);
    let (numeric, gap) = (numeric[0], gap[0]);
    assert!(gap.abs() <= 5e-7 * numeric.abs(), "a smooth stencil: {gap}");
    assert!((exact - numeric).abs() <= 1e-6 * numeric.abs());
    let wrong = exact * (1.0 + 1e-5);
    assert!(
        (wrong - numeric).abs() > 1e-6 * numeric.abs(),
        "{wrong} {numeric}"
    );
}
