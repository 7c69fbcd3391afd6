//! One fitting problem: a parameter space scored against a target, with the scale parameters
//! solved in closed form where the loss and the model allow it. The optimisers see only the
//! remaining ("moving") numbers.

use super::loss::Target;
use super::scales::ScaleSolver;
use super::space::ParamSpace;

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
        let moving = (0..space.free.len())
            .filter(|i| !solved.contains(i))
            .collect();
        Problem {
            space,
            target,
            scales,
            scales_note,
            moving,
            base,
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
    pub fn to_y(&self, z: &[f64]) -> Vec<f64> {
        self.moving
            .iter()
            .zip(z)
            .map(|(&i, &x)| self.space.free[i].transform.to_y(x))
            .collect()
    }
}
