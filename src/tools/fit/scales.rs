//! Closed-form albedos: for an L2-type loss, the parameters flagged as scales (BBM's
//! DiffuseScale and SpecularScale) usually enter the model linearly, f = f₀ + Σ_j s_j b_j, so
//! for fixed shape parameters the best scales solve a small bounded linear least-squares
//! problem (variable projection). The linearity is not assumed: it is verified numerically when
//! the solver is set up (Ashikhmin-Shirley's diffuse term, for one, carries (1 − Rs)), and a
//! model that fails the check has its scales optimised with the other parameters.
//!
//! An RGB scale's number c scales channel c only; a scalar scale scales all three.

use super::loss::{chunks, Target};
use super::space::ParamSpace;
use crate::bsdf::{Bsdf, Component, TransportMode};
use crate::error::Result;
use crate::params::ParamKind;
use crate::spectrum::Spectrum;
use rayon::prelude::*;

/// One scale parameter: the free numbers (indices into [`ParamSpace::free`]) it owns.
#[derive(Clone, Debug)]
struct Group {
    numbers: Vec<usize>,
    rgb: bool,
}

/// Solves the scales of a model for given shape parameters.
#[derive(Clone, Debug)]
pub struct ScaleSolver {
    groups: Vec<Group>,
    /// Indices (into the free numbers) of the scale numbers, in column order.
    pub columns: Vec<usize>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

/// The scale numbers' values and the model's values they give on the target's pairs.
pub struct Solved {
    pub x: Vec<f64>,
    pub values: Vec<Spectrum>,
}

impl ScaleSolver {
    /// A solver for the scales of `space`, if it has some, the loss is quadratic and the model
    /// is verified linear in them at `x` (the full free vector); otherwise the reason why not.
    pub fn new(
        space: &ParamSpace,
        target: &Target,
        x: &[f64],
    ) -> std::result::Result<ScaleSolver, String> {
        if !target.loss.allows_linear_least_squares() {
            return Err(format!(
                "the {} loss is not quadratic in the model",
                target.loss.name()
            ));
        }
        let mut groups: Vec<Group> = vec![];
        for (i, f) in space.free.iter().enumerate() {
            if !f.is_scale() {
                continue;
            }
            if !matches!(f.kind, ParamKind::Rgb | ParamKind::Scalar) {
                return Err(format!("{} is a scale of an unsupported kind", f.name));
            }
            match groups
                .iter_mut()
                .find(|g| space.free[g.numbers[0]].param_name == f.param_name)
            {
                Some(g) => g.numbers.push(i),
                None => groups.push(Group {
                    numbers: vec![i],
                    rgb: f.kind == ParamKind::Rgb,
                }),
            }
        }
        if groups.is_empty() {
            return Err("the model has no free scale parameter".into());
        }
        let columns: Vec<usize> = groups.iter().flat_map(|g| g.numbers.clone()).collect();
        let solver = ScaleSolver {
            lower: columns.iter().map(|&i| space.free[i].lower).collect(),
            upper: columns.iter().map(|&i| space.free[i].upper).collect(),
            groups,
            columns,
        };
        solver.verify_linear(space, target, x)?;
        Ok(solver)
    }

    /// Models with the scales at 0 (the offset) and with each group's scales at 1.
    fn basis_models(&self, space: &ParamSpace, x: &[f64]) -> Result<Vec<Box<dyn Bsdf>>> {
        let mut base = x.to_vec();
        for &c in &self.columns {
            base[c] = 0.0_f64.clamp(space.free[c].lower, space.free[c].upper);
        }
        let mut models = vec![space.build(&base)?];
        for g in &self.groups {
            let mut y = base.clone();
            for &c in &g.numbers {
                y[c] = 1.0;
            }
            models.push(space.build(&y)?);
        }
        Ok(models)
    }

    /// f(x) = f₀ + Σ s b on a sample of the pairs, for the given and for other scales.
    fn verify_linear(
        &self,
        space: &ParamSpace,
        target: &Target,
        x: &[f64],
    ) -> std::result::Result<(), String> {
        if self.columns.iter().any(|&c| {
            let f = &space.free[c];
            f.lower > 0.0 || f.upper < 1.0
        }) {
            return Err("a scale's bounds exclude 0 or 1".into());
        }
        let models = self.basis_models(space, x).map_err(|e| e.to_string())?;
        let step = (target.len() / 256).max(1);
        let picks: Vec<usize> = (0..target.len()).step_by(step).collect();
        for trial in 0..2 {
            let mut y = x.to_vec();
            for (j, &c) in self.columns.iter().enumerate() {
                let f = &space.free[c];
                let v = 0.15 + 0.7 * (((j * 7 + trial * 3) % 10) as f64 / 10.0);
                y[c] = f.lower.max(0.0) + v * (f.upper.min(1.0) - f.lower.max(0.0));
            }
            let full = space.build(&y).map_err(|e| e.to_string())?;
            for &k in &picks {
                let (wi, wo) = (target.samples.wi[k], target.samples.wo[k]);
                let want = full.eval(wi, wo, Component::ALL, TransportMode::Radiance);
                let got = self.combine_at(&models, &y, |m| {
                    m.eval(wi, wo, Component::ALL, TransportMode::Radiance)
                });
                for c in 0..3 {
                    let tol = 1e-9 * (want[c].abs() + got[c].abs()) + 1e-300;
                    if (want[c] - got[c]).abs() > tol {
                        return Err(format!(
                            "the model is not linear in its scale parameters ({} and the others)",
                            space.free[self.columns[0]].param_name
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// f₀ + Σ_g Σ_c s (b_g − f₀) for one pair, with the scales taken from `x`.
    fn combine_at(
        &self,
        models: &[Box<dyn Bsdf>],
        x: &[f64],
        eval: impl Fn(&dyn Bsdf) -> Spectrum,
    ) -> Spectrum {
        let f0 = eval(models[0].as_ref());
        let mut out = f0;
        for (g, m) in self.groups.iter().zip(&models[1..]) {
            let b = eval(m.as_ref()) - f0;
            for (k, &c) in g.numbers.iter().enumerate() {
                out += self.column_part(g, k, b) * Spectrum::splat(x[c]);
            }
        }
        out
    }

    /// The part of a group's basis value that its k-th number scales.
    fn column_part(&self, g: &Group, k: usize, b: Spectrum) -> Spectrum {
        if g.rgb {
            let mut v = Spectrum::ZERO;
            let ch = k.min(2);
            v.0[ch] = b[ch];
            v
        } else {
            b
        }
    }

    /// The best scales for the shape parameters in `x` (the scale entries of `x` are ignored)
    /// and the model's values on the target's pairs with them.
    pub fn solve(&self, space: &ParamSpace, target: &Target, x: &[f64]) -> Result<Solved> {
        let models = self.basis_models(space, x)?;
        let n = self.columns.len();
        // Per work unit: the basis values (f₀ and one per column) and the normal equations.
        type Part = (Vec<Spectrum>, Vec<Vec<Spectrum>>, Vec<f64>, Vec<f64>);
        let parts: Vec<Part> = chunks(target.len())
            .map(|r| self.unit(&models, target, r, n))
            .collect();
        let mut gram = vec![0.0; n * n];
        let mut rhs = vec![0.0; n];
        for (_, _, g, h) in &parts {
            gram.iter_mut().zip(g).for_each(|(a, b)| *a += b);
            rhs.iter_mut().zip(h).for_each(|(a, b)| *a += b);
        }
        let s = bounded_least_squares(&gram, &rhs, &self.lower, &self.upper);
        let values: Vec<Spectrum> = parts
            .par_iter()
            .flat_map_iter(|(f0, cols, _, _)| {
                (0..f0.len()).map(|k| {
                    let mut v = f0[k];
                    for (j, col) in cols.iter().enumerate() {
                        v += col[k] * Spectrum::splat(s[j]);
                    }
                    v
                })
            })
            .collect();
        let mut full = x.to_vec();
        for (j, &c) in self.columns.iter().enumerate() {
            full[c] = s[j];
        }
        Ok(Solved { x: full, values })
    }

    fn unit(
        &self,
        models: &[Box<dyn Bsdf>],
        target: &Target,
        r: std::ops::Range<usize>,
        n: usize,
    ) -> (Vec<Spectrum>, Vec<Vec<Spectrum>>, Vec<f64>, Vec<f64>) {
        let s = &target.samples;
        let (wi, wo) = (&s.wi[r.clone()], &s.wo[r.clone()]);
        let eval = |m: &dyn Bsdf| {
            let mut out = vec![Spectrum::ZERO; wi.len()];
            m.eval_batch(wi, wo, Component::ALL, TransportMode::Radiance, &mut out);
            out
        };
        let f0 = eval(models[0].as_ref());
        let mut cols: Vec<Vec<Spectrum>> = Vec::with_capacity(n);
        for (g, m) in self.groups.iter().zip(&models[1..]) {
            let b: Vec<Spectrum> = eval(m.as_ref())
                .iter()
                .zip(&f0)
                .map(|(&b, &f)| b - f)
                .collect();
            for k in 0..g.numbers.len() {
                cols.push(b.iter().map(|&v| self.column_part(g, k, v)).collect());
            }
        }
        let mut gram = vec![0.0; n * n];
        let mut rhs = vec![0.0; n];
        for (local, k) in r.enumerate() {
            let q = target
                .loss
                .quadratic_weight(s.wi[k], s.wo[k], s.measure[k])
                .unwrap_or(0.0);
            if q == 0.0 {
                continue;
            }
            let resid = target.reference[k] - f0[local];
            for a in 0..n {
                let ca = cols[a][local];
                rhs[a] += q * (ca * resid).sum();
                for b in a..n {
                    gram[a * n + b] += q * (ca * cols[b][local]).sum();
                }
            }
        }
        for a in 0..n {
            for b in 0..a {
                gram[a * n + b] = gram[b * n + a];
            }
        }
        (f0, cols, gram, rhs)
    }
}

/// Solve `G x = h` (n × n, row major) by Gaussian elimination with partial pivoting.
fn solve_linear(g: &[f64], h: &[f64], n: usize) -> Vec<f64> {
    let mut a: Vec<f64> = g.to_vec();
    let mut b: Vec<f64> = h.to_vec();
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&i, &j| a[i * n + col].abs().total_cmp(&a[j * n + col].abs()))
            .unwrap_or(col);
        if piv != col {
            for k in 0..n {
                a.swap(col * n + k, piv * n + k);
            }
            b.swap(col, piv);
        }
        let p = a[col * n + col];
        if p == 0.0 {
            continue;
        }
        for i in col + 1..n {
            let m = a[i * n + col] / p;
            if m != 0.0 {
                for k in col..n {
                    a[i * n + k] -= m * a[col * n + k];
                }
                b[i] -= m * b[col];
            }
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|k| a[i * n + k] * x[k]).sum();
        let p = a[i * n + i];
        x[i] = if p == 0.0 { 0.0 } else { (b[i] - s) / p };
    }
    x
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Bound {
    Free,
    Lower,
    Upper,
}

/// Minimise ½ xᵀ G x − hᵀ x over lo ≤ x ≤ hi (G symmetric positive semi-definite, small):
/// an active-set method (Stark and Parker's BVLS on the normal equations). A tiny ridge keeps
/// a degenerate column (a lobe that is zero on every pair) solvable.
pub fn bounded_least_squares(g: &[f64], h: &[f64], lo: &[f64], hi: &[f64]) -> Vec<f64> {
    let n = h.len();
    let diag = (0..n).map(|i| g[i * n + i]).fold(0.0, f64::max);
    let ridge = 1e-13 * diag.max(1e-300);
    let mut x: Vec<f64> = (0..n).map(|i| 0.0_f64.clamp(lo[i], hi[i])).collect();
    let mut state: Vec<Bound> = (0..n)
        .map(|i| match x[i] {
            v if v <= lo[i] => Bound::Lower,
            v if v >= hi[i] => Bound::Upper,
            _ => Bound::Free,
        })
        .collect();
    for _ in 0..(20 * n + 50) {
        let free: Vec<usize> = (0..n).filter(|&i| state[i] == Bound::Free).collect();
        if !free.is_empty() {
            let m = free.len();
            let mut gf = vec![0.0; m * m];
            let mut hf = vec![0.0; m];
            for (a, &i) in free.iter().enumerate() {
                hf[a] = h[i]
                    - (0..n)
                        .filter(|&j| state[j] != Bound::Free)
                        .map(|j| g[i * n + j] * x[j])
                        .sum::<f64>();
                for (b, &j) in free.iter().enumerate() {
                    gf[a * m + b] = g[i * n + j] + if a == b { ridge } else { 0.0 };
                }
            }
            let z = solve_linear(&gf, &hf, m);
            let mut alpha: f64 = 1.0;
            let mut hit = None;
            for (a, &i) in free.iter().enumerate() {
                let (to, bound) = if z[a] < lo[i] {
                    (lo[i], Bound::Lower)
                } else if z[a] > hi[i] {
                    (hi[i], Bound::Upper)
                } else {
                    continue;
                };
                let t = ((to - x[i]) / (z[a] - x[i])).clamp(0.0, 1.0);
                if t < alpha {
                    alpha = t;
                    hit = Some((i, bound));
                }
            }
            for (a, &i) in free.iter().enumerate() {
                x[i] = (x[i] + alpha * (z[a] - x[i])).clamp(lo[i], hi[i]);
            }
            if let Some((i, bound)) = hit {
                x[i] = if bound == Bound::Lower { lo[i] } else { hi[i] };
                state[i] = bound;
                continue;
            }
        }
        // KKT: release the bound variable whose gradient most wants it inside.
        let grad: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| g[i * n + j] * x[j]).sum::<f64>() - h[i])
            .collect();
        let tol = 1e-12 * (diag.max(1e-300) + h.iter().fold(0.0_f64, |a, b| a.max(b.abs())));
        let release = (0..n)
            .filter_map(|i| match state[i] {
                Bound::Lower if grad[i] < -tol => Some((i, -grad[i])),
                Bound::Upper if grad[i] > tol => Some((i, grad[i])),
                _ => None,
            })
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match release {
            Some((i, _)) => state[i] = Bound::Free,
            None => break,
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounded_least_squares_matches_brute_force() {
        // 2-D: minimum of ½xᵀGx − hᵀx with and without active bounds.
        let g = [2.0, 0.5, 0.5, 1.0];
        let free = bounded_least_squares(&g, &[1.0, 1.0], &[-10.0; 2], &[10.0; 2]);
        let exact = solve_linear(&g, &[1.0, 1.0], 2);
        assert!((free[0] - exact[0]).abs() < 1e-12 && (free[1] - exact[1]).abs() < 1e-12);
        let q = |x: [f64; 2]| {
            0.5 * (g[0] * x[0] * x[0] + 2.0 * g[1] * x[0] * x[1] + g[3] * x[1] * x[1])
                - (-x[0] + 3.0 * x[1])
        };
        let x = bounded_least_squares(&g, &[-1.0, 3.0], &[0.0; 2], &[1.0; 2]);
        let mut best = (f64::INFINITY, [0.0; 2]);
        for a in 0..=200 {
            for b in 0..=200 {
                let p = [a as f64 / 200.0, b as f64 / 200.0];
                if q(p) < best.0 {
                    best = (q(p), p);
                }
            }
        }
        assert!(q([x[0], x[1]]) <= best.0 + 1e-12, "{x:?} vs {:?}", best.1);
        assert_eq!(x[0], 0.0);
        assert_eq!(x[1], 1.0);
    }

    #[test]
    fn a_degenerate_column_does_not_break_the_solve() {
        let g = [1.0, 0.0, 0.0, 0.0];
        let x = bounded_least_squares(&g, &[0.5, 0.0], &[0.0; 2], &[1.0; 2]);
        assert!((x[0] - 0.5).abs() < 1e-12 && x[1] == 0.0, "{x:?}");
    }
}
