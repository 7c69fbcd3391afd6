//! BBM 0.5.1's own form of He et al.'s eq. 78, kept for one test: put in place of the series
//! as bbm sums it (the paper's exponent, every channel converged), it makes bbm's He family
//! reproduce every He, HeWestin, HeHolzschuch and NganHe row of BBM's eval.tsv. So those rows
//! differ from BBM only through the two documented deviations (docs/deviations.md, "He
//! family: eq. 78"): BBM's `Regular` exponent v_xy²τ²/4 without the wave number (He,
//! HeHolzschuch), and BBM's stopping rules (the adaptive stop on the smallest channel's term;
//! HeHolzschuch's fixed 10 terms without the rough approximation).

use super::*;
use crate::models::fresnel::complex::Complex;

/// BBM's choices for eq. 78.
#[derive(Clone, Copy, Debug)]
struct BbmRules {
    /// The exponent base v_xy²τ²/4 with the unitless v_xy (BBM's `he_eq78::Regular`).
    regular_exponent: bool,
    terms: usize,
    adaptive: bool,
    threshold: f64,
}

fn rules(model: &str) -> BbmRules {
    let (regular_exponent, terms, adaptive, threshold) = match model {
        "He" => (true, 64, true, 18.0),
        "HeHolzschuch" => (true, 10, false, f64::INFINITY),
        _ => (false, 64, true, 18.0),
    };
    BbmRules {
        regular_exponent,
        terms,
        adaptive,
        threshold,
    }
}

/// BBM's D series (he.h, `he_base::D` without the factor π²τ²/(4λ²)): (T, T/v_z²).
fn bbm_series<F: Fresnel>(m: &HeBase<F>, r: BbmRules, i: DVec3, o: DVec3) -> ([f64; 3], [f64; 3]) {
    let sigma = m.sigma(i, o);
    let vz = i.z + o.z;
    let vxy2 = (i.truncate() + o.truncate()).length_squared();
    let tau2 = m.autocorrelation * m.autocorrelation;
    let mut g = [0.0; 3];
    let mut eb = [0.0; 3];
    for c in 0..3 {
        let l = WAVELENGTH[c];
        g[c] = (2.0 * PI * sigma * vz / l).powi(2);
        eb[c] = vxy2 * tau2 / 4.0;
        if !r.regular_exponent {
            eb[c] *= 4.0 * PI * PI / (l * l);
        }
    }
    let gmin = g[0].min(g[1]).min(g[2]);
    let mut rough = [0.0; 3];
    let mut weight = 0.0;
    if gmin > r.threshold {
        for c in 0..3 {
            rough[c] = (-eb[c] / g[c]).exp() / g[c];
        }
        weight = (gmin - r.threshold).clamp(0.0, 1.0);
    }
    let mut sum = [0.0; 3];
    if !(gmin - 1.0 > r.threshold) {
        let mut gm = [1.0; 3];
        let mut last_min = 0.0;
        for k in 1..=r.terms {
            let kf = k as f64;
            let mut term = [0.0; 3];
            for c in 0..3 {
                gm[c] *= g[c] / kf;
                term[c] = (-g[c] - eb[c] / kf).exp() * gm[c] / kf;
                sum[c] += term[c];
            }
            let tmin = term[0].min(term[1]).min(term[2]);
            if r.adaptive && tmin < EPS && tmin < last_min {
                break;
            }
            last_min = tmin;
        }
    }
    let t: [f64; 3] = std::array::from_fn(|c| sum[c] + weight * (rough[c] - sum[c]));
    (t, t.map(|x| x / (vz * vz)))
}

/// The BRDF with BBM's D series in place of bbm's.
fn with_bbm_series<F: Fresnel>(m: &HeBase<F>, r: BbmRules, i: DVec3, o: DVec3) -> Spectrum {
    let series = |i: V3<f64>, o: V3<f64>, _, _| bbm_series(m, r, i.into(), o.into());
    m.brdf_from(i.into(), o.into(), false, series).into()
}

fn numbers(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|x| x.parse().unwrap()).collect()
}

fn dir(s: &str) -> DVec3 {
    let v = numbers(s);
    DVec3::new(v[0], v[1], v[2])
}

/// BBM's tolerance for eval.tsv (tests/data/bbm-cpp-0.5.1's README).
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= (1e-4 * b.abs()).max(1e-6)
}

#[test]
fn bbms_eq78_reproduces_every_he_family_row_of_eval_tsv() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/bbm-cpp-0.5.1/eval.tsv"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let (mut rows, mut differ_from_bbm) = (0, 0);
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split('\t').collect();
        let model = c[0].split('(').next().unwrap();
        if !["He", "HeWestin", "HeHolzschuch", "NganHe"].contains(&model) {
            continue;
        }
        let Some(expected) = c[3]
            .split_whitespace()
            .map(|x| x.parse().ok())
            .collect::<Option<Vec<f64>>>()
        else {
            continue;
        };
        let (wi, wo) = (dir(c[1]), dir(c[2]));
        let values = crate::parse_bsdf(c[0]).unwrap().param_values();
        let num = |k: usize| values[k].numbers();
        let r = rules(model);
        let (ours, bbm) = if model == "NganHe" {
            let m = HeBase::new(
                "NganHe",
                vec![],
                num(1)[0],
                num(2)[0],
                crate::models::fresnel::cook::Cook { eta: num(3)[0] },
                HE_WESTIN,
            );
            let a = Spectrum(num(0).try_into().unwrap());
            (m.brdf(wi, wo) * a, with_bbm_series(&m, r, wi, wo) * a)
        } else {
            let eta = num(2);
            let variant = match model {
                "He" => HE,
                "HeWestin" => HE_WESTIN,
                _ => HE_HOLZSCHUCH,
            };
            let fresnel = Complex {
                n: Spectrum::new(eta[0], eta[1], eta[2]).into(),
                k: Spectrum::new(eta[3], eta[4], eta[5]).into(),
            };
            let m = HeBase::new("He", vec![], num(0)[0], num(1)[0], fresnel, variant);
            (m.brdf(wi, wo), with_bbm_series(&m, r, wi, wo))
        };
        for ch in 0..3 {
            assert!(
                close(bbm[ch], expected[ch]),
                "{line}\nBBM's rules give {bbm:?}, BBM {expected:?}"
            );
        }
        rows += 1;
        if (0..3).any(|ch| !close(ours[ch], expected[ch])) {
            differ_from_bbm += 1;
        }
    }
    assert_eq!(rows, 12 * 8, "He family rows of eval.tsv");
    // The deviations are real: most He and HeHolzschuch rows and some Westin-form ones.
    assert!(differ_from_bbm > 40, "{differ_from_bbm} rows differ");
}

#[test]
fn bbms_regular_exponent_breaks_the_energy_bound_that_the_papers_keeps() {
    // The albedo test of `tests` catches BBM's form: He() at 67.5° reflects ~6 times the
    // incident energy with v_xy²τ²/4, and 0.05 with the paper's exponent.
    let m = HeBase::new("He", vec![], 0.18, 3.0, Complex::scalar(1.3, 0.0), HE);
    let o = spherical::from_angles(0.0, 67.5f64.to_radians());
    let bbm = crate::testing::max_albedo(|i, o| with_bbm_series(&m, rules("He"), i, o), o);
    let ours = crate::testing::max_albedo(|i, o| m.brdf(i, o), o);
    assert!(bbm.0 > 4.0, "{bbm:?}");
    assert!(ours.0 < 0.1, "{ours:?}");
}
