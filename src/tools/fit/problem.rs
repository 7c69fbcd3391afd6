//! One fitting problem: a parameter space scored against a target, with the scale parameters
//! solved in closed form where the loss and the model allow it. The optimisers see only the
//! remaining ("moving") numbers.

use super::loss::Target;
use super::scales::ScaleSolver;
use super::space::ParamSpace;
use crate::grad::Differentiable;

/// A model's free numbers against a target.
pub struct Problem<'a> {
    pub space: ParamSpace,
    pub target: &'a Target,
    pub scales: Option<ScaleSolver>,
    /// Why the scales are not solved in closed form (when they are not).
    pub scales_note: Option<String>,
    /// Indices (into the free numbers) of the numbers the optimiser moves.
    pub moving: Vec<usize>,
    /// The free numbers at the start (the values of the non-moving ones before solving).
    pub base: Vec<f64>,
    /// For each moving number, its index among the model's derivative inputs; `None` when
    /// the model has no exact derivatives (then gradients are not offered).
    gradient_inputs: Option<Vec<usize>>,
}

impl<'a> Problem<'a> {
    /// Set up the problem; `closed_form` asks for the scales to be solved where possible.
    pub fn new(space: ParamSpace, target: &'a Target, closed_form: bool) -> Problem<'a> {
        let base = space.start();
        let (scales, scales_note) = if closed_form {
            match ScaleSolver::new(&space, target, &base) {
                Ok(s) => (Some(s), None),
                Err(why) => (None, Some(why)),
            }
        } else {
            (None, Some("closed-form scales were turned off".into()))
        };
        let solved: &[usize] = scales.as_ref().map_or(&[], |s| &s.columns);
        let moving: Vec<usize> = (0..space.free.len())
            .filter(|i| !solved.contains(i))
            .collect();
        let gradient_inputs = gradient_inputs(&space, &base, &moving);
        Problem {
            space,
            target,
            scales,
            scales_note,
            moving,
            base,
            gradient_inputs,
        }
    }

    /// True when the model gives exact derivatives of the loss.
    pub fn has_gradient(&self) -> bool {
        self.gradient_inputs.is_some()
    }

    /// The loss, its exact gradient with respect to the moving numbers `z`, and the full free
    /// vector (scales solved). With closed-form scales, the gradient is the partial derivative
    /// at the solved scales: they minimise the loss for the other numbers, so their own change
    /// contributes nothing to first order (the envelope theorem of variable projection).
    /// `None` for a model without derivatives; NaN and a zero gradient where the model
    /// cannot be built.
    pub fn evaluate_with_gradient(&self, z: &[f64]) -> Option<(f64, Vec<f64>, Vec<f64>)> {
        let inputs = self.gradient_inputs.as_ref()?;
        let failed = |x| Some((f64::NAN, vec![0.0; z.len()], x));
        let mut x = self.full(z);
        if let Some(s) = &self.scales {
            match s.solve(&self.space, self.target, &x) {
                Ok(solved) => x = solved.x,
                Err(_) => return failed(x),
            }
        }
        let Ok(model) = self.space.build(&x) else {
            return failed(x);
        };
        let Ok(d) = Differentiable::new(model.as_ref()) else {
            return failed(x);
        };
        match self.target.loss_and_gradient(&d) {
            Ok((loss, g)) => Some((loss, inputs.iter().map(|&j| g[j]).collect(), x)),
            Err(_) => failed(x),
        }
    }

    /// The full free vector with the moving numbers set to `z`.
    pub fn full(&self, z: &[f64]) -> Vec<f64> {
        let mut x = self.base.clone();
        for (&i, &v) in self.moving.iter().zip(z) {
            x[i] = v;
        }
        x
    }

    /// The loss and the full free vector (scales solved) for moving numbers `z`. A model that
    /// cannot be built there scores NaN.
    pub fn evaluate(&self, z: &[f64]) -> (f64, Vec<f64>) {
        let x = self.full(z);
        match &self.scales {
            Some(s) => match s.solve(&self.space, self.target, &x) {
                Ok(solved) => (self.target.loss_of_values(&solved.values), solved.x),
                Err(_) => (f64::NAN, x),
            },
            None => match self.space.build(&x) {
                Ok(m) => (self.target.loss_of(m.as_ref()), x),
                Err(_) => (f64::NAN, x),
            },
        }
    }

    /// The moving numbers of a full free vector.
    pub fn moving_of(&self, x: &[f64]) -> Vec<f64> {
        self.moving.iter().map(|&i| x[i]).collect()
    }

    /// Bounds of the moving numbers.
    pub fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let f = &self.space.free;
        (
            self.moving.iter().map(|&i| f[i].lower).collect(),
            self.moving.iter().map(|&i| f[i].upper).collect(),
        )
    }

    /// Moving numbers from unbounded coordinates, and back.
    pub fn to_x(&self, y: &[f64]) -> Vec<f64> {
        self.moving
            .iter()
            .zip(y)
            .map(|(&i, &y)| self.space.free[i].transform.to_x(y))
            .collect()
    }
    /// dz/dy of [`Problem::to_x`] per moving number.
    pub fn slopes(&self, y: &[f64]) -> Vec<f64> {
        self.moving
            .iter()
            .zip(y)
            .map(|(&i, &y)| self.space.free[i].transform.slope(y))
            .collect()
    }
    pub fn to_y(&self, z: &[f64]) -> Vec<f64> {
        self.moving
            .iter()
            .zip(z)
            .map(|(&i, &x)| self.space.free[i].transform.to_y(x))
            .collect()
    }
}

/// Where each moving number sits among the model's derivative inputs (matched by name), if
/// the model at `x` is differentiable.
fn gradient_inputs(space: &ParamSpace, x: &[f64], moving: &[usize]) -> Option<Vec<usize>> {
    let model = space.build(x).ok()?;
    let d = Differentiable::new(model.as_ref()).ok()?;
    let names = &d.inputs()[..d.parameter_count()];
    moving
        .iter()
        .map(|&i| names.iter().position(|n| *n == space.free[i].name))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse_bsdf;
    use crate::tools::fit::directions::DirectionSet;
    use crate::tools::fit::loss::LossKind;
    use crate::tools::fit::space::ModelTree;

    #[test]
    fn the_gradient_with_solved_scales_is_the_derivative_of_the_projected_loss() {
        let r = parse_bsdf("Aggregate(Lambertian(albedo = 0.2), GGX(roughness = 0.2))").unwrap();
        let samples = DirectionSet::Stratified { n: 6, seed: 5 }.samples();
        let target = Target::new(r.as_ref(), samples, LossKind::L2).unwrap();
        let m = parse_bsdf("Aggregate(Lambertian(), GGX(roughness = 0.35, eta = 1.4))").unwrap();
        let space = ParamSpace::new(ModelTree::from_bsdf(m.as_ref()).unwrap(), &[]).unwrap();
        let p = Problem::new(space, &target, true);
        assert!(p.scales.is_some() && p.has_gradient());
        let z = p.moving_of(&p.base);
        let (loss, g, _) = p.evaluate_with_gradient(&z).unwrap();
        assert!((loss - p.evaluate(&z).0).abs() <= 1e-12 * loss);
        for (j, &gj) in g.iter().enumerate() {
            let h = 1e-5 * z[j].abs().max(0.1);
            let at = |d: f64| {
                let mut q = z.clone();
                q[j] += d;
                p.evaluate(&q).0
            };
            let numeric = (at(h) - at(-h)) / (2.0 * h);
            assert!(
                (gj - numeric).abs() <= 1e-4 * numeric.abs().max(1e-9),
                "{}: {gj} vs {numeric}",
                p.space.free[p.moving[j]].name
            );
        }
    }

    #[test]
    fn a_model_without_derivatives_offers_no_gradient() {
        // Measured data has no derivatives: an Aggregate with a MERL table has none.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.binary");
        let r = parse_bsdf("Lambertian(albedo = 0.2)").unwrap();
        crate::models::merl::write(&path, r.as_ref()).unwrap();
        let samples = DirectionSet::Stratified { n: 4, seed: 5 }.samples();
        let target = Target::new(r.as_ref(), samples, LossKind::Log).unwrap();
        let m = format!("Aggregate(Lambertian(), Merl(\"{}\"))", path.display());
        let m = parse_bsdf(&m).unwrap();
        let space = ParamSpace::new(ModelTree::from_bsdf(m.as_ref()).unwrap(), &[]).unwrap();
        let p = Problem::new(space, &target, false);
        assert!(!p.moving.is_empty());
        assert!(!p.has_gradient());
        assert!(p.evaluate_with_gradient(&p.moving_of(&p.base)).is_none());
    }
}
