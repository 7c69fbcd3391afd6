//! Exact derivatives over the registry: for every model written over bbm's number type, at
//! random parameters and directions away from kinks and bounds, the derivative of eval (per
//! channel) and of the pdf with respect to every input agrees with a Richardson-extrapolated
//! central difference of the f64 value to 1e-6 relative (1e-10 of the value's scale where it
//! is tiny); the values computed with derivatives are the f64 values bit for bit; the inputs
//! are the numbers `bbm fit` moves, in its order and with its names; and a planted wrong
//! derivative fails the comparison.

use bbm::grad::{Differentiable, DIRECTION_INPUTS};
use bbm::math::DVec3;
use bbm::tools::fit::space::{ModelTree, ParamSpace};
use bbm::{Bsdf, Component, Registry, Spectrum, TransportMode};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

const RADIANCE: TransportMode = TransportMode::Radiance;

/// A direction at polar angle θ and azimuth φ.
fn direction(theta: f64, phi: f64) -> DVec3 {
    DVec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

/// Random parameter values inside the middle of each number's typical range.
fn random_tree(tree: &ModelTree, rng: &mut Xoshiro256PlusPlus) -> ModelTree {
    let space = ParamSpace::new(tree.clone(), &[]).expect("free numbers");
    let mut t = tree.clone();
    for f in &space.free {
        let (lo, hi) = f.typical;
        let (lo, hi) = (lo.max(f.lower), hi.min(f.upper));
        let v = lo + (hi - lo) * rng.gen_range(0.2..0.8);
        t.set_number(f.node, f.param, f.index, v);
    }
    t
}

/// The model with input `j` moved by `h` (a parameter through the tree, or a direction).
struct Probe<'a> {
    tree: &'a ModelTree,
    space: &'a ParamSpace,
    wi: DVec3,
    wo: DVec3,
}

impl Probe<'_> {
    fn at(&self, j: usize, h: f64) -> (Box<dyn Bsdf>, DVec3, DVec3) {
        let (mut wi, mut wo) = (self.wi, self.wo);
        let mut tree = self.tree.clone();
        let p = self.space.free.len();
        if j < p {
            let f = &self.space.free[j];
            let node = nodes(&tree)[f.node].clone();
            let x = node.values[f.param].numbers()[f.index];
            tree.set_number(f.node, f.param, f.index, x + h);
        } else if j < p + 3 {
            wi[j - p] += h;
        } else {
            wo[j - p - 3] += h;
        }
        (tree.build().expect("rebuild"), wi, wo)
    }

    /// Richardson differences of eval and pdf along each of the first `n` inputs.
    fn numeric(&self, n: usize) -> Vec<[f64; 4]> {
        (0..n).map(|j| self.central(j, 1e-3)).collect()
    }

    /// The Richardson difference along input `j` with the relative step `scale`.
    fn central(&self, j: usize, scale: f64) -> [f64; 4] {
        let f = |h| {
            let (b, wi, wo) = self.at(j, h);
            values(b.as_ref(), wi, wo)
        };
        richardson(f, self.input(j), scale)
    }

    /// The plain central difference along input `j` with the relative step `scale`.
    fn fine(&self, j: usize, scale: f64) -> [f64; 4] {
        let h = scale * self.input(j).abs().max(0.05);
        let (a, b) = (self.at(j, h), self.at(j, -h));
        let (a, b) = (
            values(a.0.as_ref(), a.1, a.2),
            values(b.0.as_ref(), b.1, b.2),
        );
        [0, 1, 2, 3].map(|k| (a[k] - b[k]) / (2.0 * h))
    }

    /// The one-sided difference along input `j`, from the right (`side` 1) or the left (−1).
    fn one_sided(&self, j: usize, side: f64) -> [f64; 4] {
        let f = |h| {
            let (b, wi, wo) = self.at(j, h);
            values(b.as_ref(), wi, wo)
        };
        one_sided(f, self.input(j), side)
    }

    fn input(&self, j: usize) -> f64 {
        let p = self.space.free.len();
        if j < p {
            let f = &self.space.free[j];
            nodes(self.tree)[f.node].values[f.param].numbers()[f.index]
        } else if j < p + 3 {
            self.wi[j - p]
        } else {
            self.wo[j - p - 3]
        }
    }
}

fn nodes(t: &ModelTree) -> Vec<ModelTree> {
    let mut out = vec![t.clone()];
    for c in &t.children {
        out.extend(nodes(c));
    }
    out
}

/// Central differences with one Richardson step: error O(h⁴).
fn richardson(f: impl Fn(f64) -> [f64; 4], x: f64, scale: f64) -> [f64; 4] {
    let h = scale * x.abs().max(0.05);
    let c = |h: f64| {
        let (a, b) = (f(h), f(-h));
        [0, 1, 2, 3].map(|k| (a[k] - b[k]) / (2.0 * h))
    };
    let (c1, c2) = (c(h), c(h / 2.0));
    [0, 1, 2, 3].map(|k| (4.0 * c2[k] - c1[k]) / 3.0)
}

/// One-sided differences from `side` (±1), Richardson-extrapolated twice: error O(h³), with a
/// step ten times smaller than the central one's, so that one side of a kink near x (a table
/// node, a clamp) is clear of it.
fn one_sided(f: impl Fn(f64) -> [f64; 4], x: f64, side: f64) -> [f64; 4] {
    let h = side * 1e-4 * x.abs().max(0.05);
    let f0 = f(0.0);
    let d = |h: f64| {
        let a = f(h);
        [0, 1, 2, 3].map(|k| (a[k] - f0[k]) / h)
    };
    let (d1, d2, d4) = (d(h), d(h / 2.0), d(h / 4.0));
    let (e1, e2) = (
        [0, 1, 2, 3].map(|k| 2.0 * d2[k] - d1[k]),
        [0, 1, 2, 3].map(|k| 2.0 * d4[k] - d2[k]),
    );
    [0, 1, 2, 3].map(|k| (4.0 * e2[k] - e1[k]) / 3.0)
}

/// eval's three channels and the pdf.
fn values(b: &dyn Bsdf, wi: DVec3, wo: DVec3) -> [f64; 4] {
    let f = b.eval(wi, wo, Component::ALL, RADIANCE);
    [f[0], f[1], f[2], b.pdf(wi, wo, Component::ALL, RADIANCE)]
}

/// Whether an exact derivative agrees with a numeric one (1e-6 relative, or 1e-10 of the
/// value's scale).
fn agrees(e: f64, n: f64, value: f64) -> bool {
    (e - n).abs() <= 1e-6 * n.abs() + 1e-10 * value.abs().max(1e-3)
}

/// The first disagreement between exact and numeric derivatives, if any.
fn disagreement(
    exact: &[[f64; 4]],
    numeric: &[[f64; 4]],
    value: [f64; 4],
    names: &[String],
) -> Option<String> {
    for (j, (e, n)) in exact.iter().zip(numeric).enumerate() {
        for k in 0..4 {
            if !agrees(e[k], n[k], value[k]) {
                let what = ["eval[r]", "eval[g]", "eval[b]", "pdf"][k];
                return Some(format!(
                    "d {what} / d {}: exact {} vs numeric {}",
                    names[j], e[k], n[k]
                ));
            }
        }
    }
    None
}

/// Exact derivatives of eval and pdf at one pair, per input: [r, g, b, pdf].
fn exact(d: &Differentiable, wi: DVec3, wo: DVec3) -> ([f64; 4], Vec<[f64; 4]>) {
    let n = d.inputs().len();
    let (mut f, mut df) = ([Spectrum::ZERO], vec![[0.0; 3]; n]);
    let (mut p, mut dp) = ([0.0], vec![0.0; n]);
    d.eval(&[wi], &[wo], Component::ALL, RADIANCE, &mut f, &mut df)
        .expect("eval derivatives");
    d.pdf(&[wi], &[wo], Component::ALL, RADIANCE, &mut p, &mut dp)
        .expect("pdf derivatives");
    let value = [f[0][0], f[0][1], f[0][2], p[0]];
    let rows = (0..n)
        .map(|j| [df[j][0], df[j][1], df[j][2], dp[j]])
        .collect();
    (value, rows)
}

/// A seed from a model's name (FNV-1a).
fn name_seed(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

fn differentiable_models() -> Vec<Box<dyn Bsdf>> {
    Registry::global()
        .unwrap()
        .models()
        .iter()
        .filter(|r| r.differentiable.is_some())
        .map(|r| bbm::importer::build_example(r).expect("example"))
        .collect()
}

#[test]
fn derivatives_agree_with_differences_for_every_differentiable_model() {
    let models = differentiable_models();
    assert!(!models.is_empty());
    let mut failures = vec![];
    for base in &models {
        // Seeded by the name, so that a new model does not move every other model's points.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(name_seed(base.name()));
        let transmits = bbm::registry::declared_transmission(base.as_ref());
        let base = ModelTree::from_bsdf(base.as_ref()).unwrap();
        let (mut refracted, mut compared, mut unresolved) = (0, 0, 0);
        for _ in 0..4 {
            let tree = random_tree(&base, &mut rng);
            let b = tree.build().unwrap();
            let space = ParamSpace::new(tree.clone(), &[]).unwrap();
            let d = Differentiable::new(b.as_ref()).unwrap();
            let wi = direction(rng.gen_range(0.15..1.2), rng.gen_range(0.0..6.2));
            let wo = direction(rng.gen_range(0.15..1.2), rng.gen_range(0.0..6.2));
            for (wi, wo) in pairs(b.as_ref(), wi, wo) {
                let probe = Probe {
                    tree: &tree,
                    space: &space,
                    wi,
                    wo,
                };
                let (failure, resolved) = check_pair(&d, &probe, b.as_ref());
                if let Some(f) = failure {
                    failures.push(format!("{b} at wi {wi}, wo {wo}: {f}"));
                }
                compared += 4 * d.inputs().len();
                unresolved += resolved;
                refracted += (wi.z < 0.0 && values(b.as_ref(), wi, wo)[0] > 0.0) as usize;
            }
        }
        // A transmitting model's refraction was compared where it has a value.
        if transmits && refracted == 0 {
            failures.push(format!("{}: no refracted pair with a value", base.reg.name));
        }
        // Kinks and steps are rare at random points, not a way around the comparison (most
        // in HeHolzschuch, whose series runs without the rough approximation: 17 of 224).
        if unresolved > 0 {
            eprintln!(
                "{}: {unresolved} of {compared} met a kink or a step",
                base.reg.name
            );
        }
        if unresolved * 10 > compared {
            failures.push(format!(
                "{}: {unresolved} of {compared} derivatives met a kink or a step",
                base.reg.name
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The direction pairs tested for a model: (wi, wo) above the horizon and, for a model that
/// transmits, wi below it (refraction), so that the transmitted lobe's derivatives are
/// compared too.
fn pairs(b: &dyn Bsdf, wi: DVec3, wo: DVec3) -> Vec<(DVec3, DVec3)> {
    let mut out = vec![(wi, wo)];
    if bbm::registry::declared_transmission(b) {
        out.push((wi * DVec3::new(1.0, 1.0, -1.0), wo));
    }
    out
}

/// Values bit for bit and derivatives against differences at the probe's pair: the first
/// disagreement, if any, and how many derivatives met a kink or a step (see [`compare`]).
fn check_pair(d: &Differentiable, probe: &Probe, b: &dyn Bsdf) -> (Option<String>, usize) {
    let (value, rows) = exact(d, probe.wi, probe.wo);
    let plain = values(b, probe.wi, probe.wo);
    assert_eq!(
        value.map(f64::to_bits),
        plain.map(f64::to_bits),
        "{b}: values"
    );
    compare(&rows, probe, value, d.inputs())
}

/// The first disagreement of exact derivatives `rows` with the probe's differences, and how
/// many derivatives met a kink or a step. A difference disagrees with the exact derivative
/// for one of two reasons: the derivative is wrong, or the value is not smooth within the
/// stencil. The second shows in the differences themselves, and is resolved as follows.
/// - A kink (an interpolated table's node, a clamp): the one-sided differences from the left
///   and the right disagree with each other, and the exact derivative must be one of them (the
///   side the value takes).
/// - A step (He's series and Bagher's adaptive quadrature choose their terms and intervals on
///   the values, so the value jumps by about 1e-7 of itself where a choice changes): central
///   differences with two step sizes disagree with each other; no difference can then check the
///   derivative to 1e-6, and the comparison is left out. Where such steps are dense (He's
///   series at large roughness changes terms every ~1e-5 in a direction), the differences over
///   1e-3 and 1e-4 see the same staircase and agree with each other, so a step of 1e-5 is
///   tried too.
///
/// Before either, plain central differences with steps of 1e-6 and 5e-7 (a stencil that rarely
/// holds a step or a kink; truncation error ~1e-13, round-off ~1e-10 relative) that agree with
/// each other verify the derivative where the wider stencils could not.
///
/// A wrong derivative where the value is smooth is caught: there the differences agree with
/// each other and not with it.
fn compare(
    rows: &[[f64; 4]],
    probe: &Probe,
    value: [f64; 4],
    names: &[String],
) -> (Option<String>, usize) {
    let mut numeric = probe.numeric(names.len());
    if disagreement(rows, &numeric, value, names).is_none() {
        return (None, 0);
    }
    let mut resolved = 0;
    for (j, row) in rows.iter().enumerate() {
        for k in 0..4 {
            if agrees(row[k], numeric[j][k], value[k]) {
                continue;
            }
            // Verified after all where the value is smooth within a stencil of 1e-6.
            let fine = [1e-6, 5e-7].map(|scale| probe.fine(j, scale)[k]);
            if agrees(fine[0], fine[1], value[k]) && agrees(row[k], fine[0], value[k]) {
                numeric[j][k] = row[k];
                continue;
            }
            let (l, r) = (probe.one_sided(j, -1.0)[k], probe.one_sided(j, 1.0)[k]);
            let kink = !agrees(l, r, value[k])
                && (agrees(row[k], l, value[k]) || agrees(row[k], r, value[k]));
            let step = [3e-4, 1e-4, 1e-5]
                .iter()
                .any(|&scale| !agrees(numeric[j][k], probe.central(j, scale)[k], value[k]));
            if kink || step {
                resolved += 1;
                numeric[j][k] = row[k];
            }
        }
    }
    (disagreement(rows, &numeric, value, names), resolved)
}

#[test]
fn a_planted_wrong_derivative_is_caught() {
    let b = bbm::parse_bsdf("GGX(roughness = 0.3)").unwrap();
    let d = Differentiable::new(b.as_ref()).unwrap();
    let (wi, wo) = (direction(0.5, 0.3), direction(0.7, 2.5));
    let (value, mut rows) = exact(&d, wi, wo);
    let tree = ModelTree::from_bsdf(b.as_ref()).unwrap();
    let space = ParamSpace::new(tree.clone(), &[]).unwrap();
    let probe = Probe {
        tree: &tree,
        space: &space,
        wi,
        wo,
    };
    assert_eq!(compare(&rows, &probe, value, d.inputs()), (None, 0));
    let roughness = d
        .inputs()
        .iter()
        .position(|n| n == "GGX.roughness")
        .unwrap();
    rows[roughness][0] *= 1.0 + 1e-5;
    // Caught by the comparison, kink handling included (the lobe is smooth there).
    let caught = compare(&rows, &probe, value, d.inputs()).0.expect("caught");
    assert!(caught.contains("GGX.roughness"), "{caught}");
}

#[test]
fn inputs_are_the_numbers_bbm_fit_moves_then_the_directions() {
    for b in differentiable_models() {
        let d = Differentiable::new(b.as_ref()).unwrap();
        let space = ParamSpace::new(ModelTree::from_bsdf(b.as_ref()).unwrap(), &[]).unwrap();
        let fit: Vec<&str> = space.free.iter().map(|f| f.name.as_str()).collect();
        let want: Vec<&str> = fit.iter().copied().chain(DIRECTION_INPUTS).collect();
        let got: Vec<&str> = d.inputs().iter().map(String::as_str).collect();
        assert_eq!(got, want, "{b}");
        assert_eq!(d.parameter_count(), fit.len());
    }
}

#[test]
fn models_without_derivatives_and_bad_shapes_are_errors() {
    // Measured data has no parameters to differentiate: a MERL table, alone and in an
    // Aggregate with a model that has derivatives.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("flat.binary");
    let flat = bbm::parse_bsdf("Lambertian(albedo = 0.5)").unwrap();
    bbm::models::merl::write(&path, flat.as_ref()).unwrap();
    for s in ["Merl(\"{}\")", "Aggregate(GGX(), Merl(\"{}\"))"] {
        let b = bbm::parse_bsdf(&s.replace("{}", &path.display().to_string())).unwrap();
        let e = Differentiable::new(b.as_ref()).err().expect("an error");
        assert!(e.to_string().contains("`Merl` has no derivatives"), "{e}");
    }
    let b = bbm::parse_bsdf("GGX()").unwrap();
    let d = Differentiable::new(b.as_ref()).unwrap();
    let mut f = [Spectrum::ZERO; 2];
    let mut df = vec![[0.0; 3]; 3];
    let e = d
        .eval(
            &[DVec3::Z; 2],
            &[DVec3::Z; 2],
            Component::ALL,
            RADIANCE,
            &mut f,
            &mut df,
        )
        .expect_err("a shape error");
    assert!(e.to_string().contains("derivatives"), "{e}");
}

/// Registered models without derivatives, and why: everything else must have them.
const WITHOUT_DERIVATIVES: &[(&str, &str)] = &[
    ("Merl", "measured data: no parameters"),
    ("Rgl", "tabulated data: no parameters"),
];

#[test]
fn every_analytic_model_has_derivatives() {
    let missing: Vec<&str> = Registry::global()
        .unwrap()
        .models()
        .iter()
        .filter(|r| r.differentiable.is_none())
        .map(|r| r.name)
        .filter(|n| !WITHOUT_DERIVATIVES.iter().any(|(m, _)| m == n))
        .collect();
    assert!(
        missing.is_empty(),
        "models without derivatives: {missing:?}"
    );
}
