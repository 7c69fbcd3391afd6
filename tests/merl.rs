//! Merl on synthetic MERL files (written to a temporary directory): loading, indexing, eval,
//! sampling, the string form and the errors for bad files.

use bbm::math::{spherical, DVec3};
use bbm::models::merl::{directions, encode, ENTRIES, SCALE};
use bbm::{parse_bsdf, Bsdf, Component, TransportMode};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// Write a MERL file whose *scaled* value at each index is `f(index)`.
fn write_file(dir: &Path, name: &str, f: impl Fn(usize) -> [f64; 3]) -> PathBuf {
    let raw: Vec<[f64; 3]> = (0..ENTRIES)
        .map(|k| {
            let v = f(k);
            [v[0] / SCALE[0], v[1] / SCALE[1], v[2] / SCALE[2]]
        })
        .collect();
    let path = dir.join(name);
    std::fs::write(&path, encode(&raw)).unwrap();
    path
}

fn merl(path: &Path) -> Box<dyn Bsdf> {
    parse_bsdf(&format!("Merl(\"{}\")", path.display())).unwrap()
}

/// A glossy lobe without a diffuse part (all its half vectors near the normal).
fn lobe(i: DVec3, o: DVec3) -> [f64; 3] {
    if i.z < 0.0 || o.z < 0.0 {
        return [0.0; 3];
    }
    let h = (i + o).normalize_or_zero();
    let spec = 2.0 * h.z.max(0.0).powi(40);
    [spec, 0.5 * spec, 0.25 * spec]
}

/// A smooth analytic reference: a Lambertian plus a Blinn-like lobe, RGB-tinted.
fn analytic(i: DVec3, o: DVec3) -> [f64; 3] {
    if i.z < 0.0 || o.z < 0.0 {
        return [0.0; 3];
    }
    let h = (i + o).normalize_or_zero();
    let spec = 2.0 * h.z.max(0.0).powi(40);
    [0.1 + spec, 0.2 + 0.5 * spec, 0.05 + 0.25 * spec]
}

#[test]
fn indices_through_a_file_and_the_bsdf_string() {
    let dir = tempfile::tempdir().unwrap();
    // Red holds the index, green a constant, blue is missing (negative → 0).
    let path = write_file(dir.path(), "index.binary", |k| [k as f64, 0.5, -1.0]);
    let m = merl(&path);
    let n = |x: f64, y: f64, z: f64| DVec3::new(x, y, z).normalize();
    let cases = [
        (DVec3::Z, DVec3::Z, 0.0),
        (
            DVec3::new(0.5, 0.0, 0.866),
            DVec3::new(-0.5, 0.0, 0.866),
            5400.0,
        ),
        (
            DVec3::new(-0.5, 0.0, 0.866),
            DVec3::new(0.5, 0.0, 0.866),
            5400.0,
        ),
        (
            DVec3::new(0.0, 0.5, 0.866),
            DVec3::new(0.0, -0.5, 0.866),
            5490.0,
        ),
        (n(0.3, -0.05, 0.9), n(-0.4, 0.1, 0.8), 311772.0),
        (n(0.6, 0.2, 0.7), n(0.1, 0.3, 0.9), 813017.0),
    ];
    for (i, o, k) in cases {
        let v = m.eval(i, o, Component::ALL, TransportMode::Radiance);
        assert!((v[0] - k).abs() <= 1e-9 * k, "{i} {o}: {v:?} vs {k}");
        assert!((v[1] - 0.5).abs() < 1e-12 && v[2] == 0.0);
        // Only component All answers (as BBM).
        assert!(m
            .eval(i, o, Component::DIFFUSE, TransportMode::Radiance)
            .is_zero());
        assert!(m
            .eval(i, o, Component::SPECULAR, TransportMode::Radiance)
            .is_zero());
    }
    assert!(m
        .eval(
            n(0.3, 0.0, -0.9),
            DVec3::Z,
            Component::ALL,
            TransportMode::Radiance
        )
        .is_zero());
    // Placeholder reflectance as BBM.
    let o = n(-0.4, 0.1, 0.8);
    assert_eq!(
        m.reflectance(o, Component::ALL, TransportMode::Radiance).0,
        [1.0; 3]
    );
    assert!(m
        .reflectance(o, Component::DIFFUSE, TransportMode::Radiance)
        .is_zero());
    // String form: Merl("<filename>").
    assert_eq!(
        bbm::bsdf::to_bsdf_string(m.as_ref()),
        format!("Merl(\"{}\")", path.display())
    );
}

#[test]
fn eval_reproduces_an_analytic_model() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(dir.path(), "analytic.binary", |k| {
        let (i, o) = directions(k);
        analytic(i, o)
    });
    let m = merl(&path);
    // At the cell corners the file's own values come back exactly.
    let mut k = 11usize;
    let mut exact = 0;
    for _ in 0..20_000 {
        k = (k * 7919 + 104_729) % ENTRIES;
        let (i, o) = directions(k);
        if (k / 180) % 90 == 0 || i.z < 0.0 || o.z < 0.0 {
            continue;
        }
        let v = m.eval(i, o, Component::ALL, TransportMode::Radiance);
        let a = analytic(i, o);
        for ch in 0..3 {
            // Exact up to the rounding of value/scale·scale.
            assert!(
                (v[ch] - a[ch]).abs() <= 1e-12 * a[ch],
                "cell {k}: {v:?} vs {a:?}"
            );
        }
        exact += 1;
    }
    assert!(exact > 3000);
    // Elsewhere the lookup is within the binning error of the model (nearest lower corner):
    // small for most pairs.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let mut errs = vec![];
    for _ in 0..4000 {
        let i = spherical::from_angles(rng.gen::<f64>() * 2.0 * PI, rng.gen::<f64>() * 1.4);
        let o = spherical::from_angles(rng.gen::<f64>() * 2.0 * PI, rng.gen::<f64>() * 1.4);
        let v = m.eval(i, o, Component::ALL, TransportMode::Radiance);
        let a = analytic(i, o);
        errs.push((v[0] - a[0]).abs() / a[0]);
        // Reciprocal by construction of the table (φ_d fold).
        let w = m.eval(o, i, Component::ALL, TransportMode::Radiance);
        assert!((w[0] - v[0]).abs() <= 0.05 * v[0] + 1e-3, "{v:?} vs {w:?}");
    }
    errs.sort_by(f64::total_cmp);
    let median = errs[errs.len() / 2];
    assert!(median < 0.01, "median relative error {median}");
}

#[test]
fn sampling_follows_the_pdf() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(dir.path(), "lobe.binary", |k| {
        let (i, o) = directions(k);
        lobe(i, o)
    });
    let m = merl(&path);
    let (c, u) = (Component::ALL, TransportMode::Radiance);
    // Components without energy: no sample, pdf 0 (BBM: NaN).
    let o = spherical::from_angles(0.3, 0.6);
    assert!(m.sample(o, [0.3, 0.7], Component::DIFFUSE, u).is_none());
    assert!(m.sample(o, [0.3, 0.7], Component::SPECULAR, u).is_none());
    assert_eq!(m.pdf(DVec3::Z, o, Component::DIFFUSE, u), 0.0);

    // ∫pdf over the hemisphere: ≈ 1 for the normal view (the lobe lies above the horizon),
    // ≤ 1 otherwise.
    let integrate = |wo: DVec3, nt: usize, np: usize| {
        let mut s = 0.0;
        let (dt, dp) = (PI / 2.0 / nt as f64, 2.0 * PI / np as f64);
        for a in 0..nt {
            let t = (a as f64 + 0.5) * dt;
            for b in 0..np {
                let wi = spherical::from_angles((b as f64 + 0.5) * dp, t);
                s += m.pdf(wi, wo, c, u) * t.sin() * dt * dp;
            }
        }
        s
    };
    let s = integrate(DVec3::Z, 3000, 8);
    assert!((s - 1.0).abs() < 5e-3, "∫pdf = {s}");
    let s = integrate(o, 1500, 300);
    assert!(s <= 1.0 + 5e-3, "∫pdf = {s}");

    // Sample histogram over (cos θ_i, φ_i) cells against the integrated pdf.
    const NT: usize = 16;
    const NP: usize = 16;
    let n = 200_000;
    let mut hist = vec![0usize; NT * NP];
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
    let cell = |w: DVec3| {
        let a = ((w.z * NT as f64) as usize).min(NT - 1);
        let b = ((spherical::phi(w) / (2.0 * PI) * NP as f64) as usize).min(NP - 1);
        a * NP + b
    };
    for _ in 0..n {
        let s = m.sample(o, [rng.gen(), rng.gen()], c, u).unwrap();
        let p = m.pdf(s.direction, o, c, u);
        assert!((s.pdf - p).abs() <= 1e-9 * p.max(1e-300));
        if s.direction.z > 0.0 {
            hist[cell(s.direction)] += 1;
        }
    }
    let sub = 24;
    let mut chi = 0.0;
    let mut cells = 0;
    for a in 0..NT {
        for b in 0..NP {
            // ∫ pdf over the cell (uniform in cos θ and φ: dω = d(cos θ) dφ).
            let mut e = 0.0;
            let (dz, dp) = (1.0 / (NT * sub) as f64, 2.0 * PI / (NP * sub) as f64);
            for x in 0..sub {
                let z = (a * sub + x) as f64 * dz + 0.5 * dz;
                let st = (1.0 - z * z).sqrt();
                for y in 0..sub {
                    let p = (b * sub + y) as f64 * dp + 0.5 * dp;
                    let wi = DVec3::new(st * p.cos(), st * p.sin(), z);
                    e += m.pdf(wi, o, c, u) * dz * dp;
                }
            }
            let e = e * n as f64;
            if e >= 20.0 {
                let obs = hist[a * NP + b] as f64;
                chi += (obs - e).powi(2) / e;
                cells += 1;
            }
        }
    }
    let stat = chi / cells as f64;
    assert!(
        cells > 20 && stat < 2.0,
        "χ²/cell = {stat} over {cells} cells"
    );
}

#[test]
fn bad_files_give_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.binary");
    let e = parse_bsdf(&format!("Merl(\"{}\")", missing.display()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.binary"), "{e}");

    let good = encode(&vec![[1.0; 3]; ENTRIES]);
    let short = dir.path().join("short.binary");
    std::fs::write(&short, &good[..good.len() - 8]).unwrap();
    let e = parse_bsdf(&format!("Merl(\"{}\")", short.display()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("short.binary") && e.contains("truncated"), "{e}");

    let mut wrong = good;
    wrong[0..4].copy_from_slice(&45u32.to_le_bytes());
    let bad = dir.path().join("dims.binary");
    std::fs::write(&bad, &wrong).unwrap();
    let e = parse_bsdf(&format!("Merl(\"{}\")", bad.display()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("dims.binary") && e.contains("not a recognized MERL"),
        "{e}"
    );

    // The file name is required.
    assert!(parse_bsdf("Merl()").is_err());
}
