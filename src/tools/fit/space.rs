//! The parameter space of a fit: which numbers of a model (tree) are free, their names, bounds
//! and the unbounded coordinates the optimisers move in.
//!
//! A model is held as a [`ModelTree`] (registration, parameter values, children) so that it can
//! be rebuilt with new numbers. The free numbers are every number of every non-text parameter
//! that is not flagged [`ParamFlags::DEPENDENT`] (BBM's rule: a dependent parameter follows the
//! others) and not fixed by the user. Names are `Model.param` (`GGX.roughness`), with `[k]`
//! after a model name that occurs more than once in the tree (`GGX[2].roughness`); a bare
//! parameter name is accepted where it is unambiguous.

use crate::bsdf::Bsdf;
use crate::error::{Error, Result};
use crate::params::{
    node_labels, number_suffix, ParamFlags, ParamKind, ParamSpec, ParamValue, Params,
};
use crate::registry::{ModelRegistration, Registry};

/// A model with its parameter values and children, rebuildable with new values.
#[derive(Clone, Debug)]
pub struct ModelTree {
    pub reg: &'static ModelRegistration,
    pub values: Vec<ParamValue>,
    pub children: Vec<ModelTree>,
}

impl ModelTree {
    /// The tree of a built model (its registered name, values and children).
    pub fn from_bsdf(b: &dyn Bsdf) -> Result<ModelTree> {
        let registry = Registry::global()?;
        let reg = registry
            .get(b.name())
            .ok_or_else(|| Error::Other(format!("model `{}` is not registered", b.name())))?;
        let values = b.param_values();
        if values.len() != reg.params.len() {
            return Err(Error::Other(format!(
                "model `{}` reports {} parameters, its table has {}",
                reg.name,
                values.len(),
                reg.params.len()
            )));
        }
        let children = b
            .children()
            .iter()
            .map(|c| ModelTree::from_bsdf(c.as_ref()))
            .collect::<Result<_>>()?;
        Ok(ModelTree {
            reg,
            values,
            children,
        })
    }

    /// Build the model.
    pub fn build(&self) -> Result<Box<dyn Bsdf>> {
        let children = self
            .children
            .iter()
            .map(ModelTree::build)
            .collect::<Result<_>>()?;
        Ok((self.reg.build)(
            &Params::new(self.reg.params, self.values.clone()),
            children,
        )?)
    }

    /// Every node, depth first (parents before children).
    fn nodes(&self) -> Vec<&ModelTree> {
        let mut out = vec![self];
        for c in &self.children {
            out.extend(c.nodes());
        }
        out
    }

    /// The `index`-th node in depth-first order (parents before children).
    fn node_mut(&mut self, index: usize) -> Option<&mut ModelTree> {
        fn walk<'a>(t: &'a mut ModelTree, k: &mut usize) -> Option<&'a mut ModelTree> {
            if *k == 0 {
                return Some(t);
            }
            *k -= 1;
            t.children.iter_mut().find_map(|c| walk(c, k))
        }
        let mut k = index;
        walk(self, &mut k)
    }

    /// Set one number of one parameter of the `node`-th node (depth-first order).
    pub fn set_number(&mut self, node: usize, param: usize, index: usize, v: f64) {
        let values = &mut self.node_mut(node).expect("node index").values;
        let mut n = values[param].numbers();
        n[index] = v;
        values[param] = ParamValue::from_numbers(values[param].kind(), &n)
            .expect("a numeric parameter rebuilds from its numbers");
    }
}

/// How a bounded number maps to the unbounded coordinate the optimisers move in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Transform {
    /// x = lo + (hi − lo)·σ(y) (logistic), for finite bounds.
    Logistic { lo: f64, hi: f64 },
    /// x = lo + e^y, for a bound below only.
    LogAbove { lo: f64 },
    /// x = hi − e^y, for a bound above only.
    LogBelow { hi: f64 },
    /// x = s·y, for an unbounded number (s: its typical width).
    Linear { s: f64 },
}

/// BBM marks "no bound" with ±FLT_MAX; anything that large is treated as unbounded.
const UNBOUNDED: f64 = 1e30;

impl Transform {
    fn new(lo: f64, hi: f64, typical: (f64, f64)) -> Transform {
        match (lo > -UNBOUNDED, hi < UNBOUNDED) {
            (true, true) => Transform::Logistic { lo, hi },
            (true, false) => Transform::LogAbove { lo },
            (false, true) => Transform::LogBelow { hi },
            (false, false) => Transform::Linear {
                s: (typical.1 - typical.0).abs().max(1e-6),
            },
        }
    }

    /// The number for an unbounded coordinate (always within the bounds).
    pub fn to_x(self, y: f64) -> f64 {
        match self {
            Transform::Logistic { lo, hi } => {
                let s = 1.0 / (1.0 + (-y).exp());
                (lo + (hi - lo) * s).clamp(lo, hi)
            }
            Transform::LogAbove { lo } => lo + y.min(700.0).exp(),
            Transform::LogBelow { hi } => hi - y.min(700.0).exp(),
            Transform::Linear { s } => s * y,
        }
    }

    /// dx/dy at `y` (0 where [`Transform::to_x`] saturates).
    pub fn slope(self, y: f64) -> f64 {
        match self {
            Transform::Logistic { lo, hi } => {
                let s = 1.0 / (1.0 + (-y).exp());
                (hi - lo) * s * (1.0 - s)
            }
            Transform::LogAbove { .. } if y > 700.0 => 0.0,
            Transform::LogBelow { .. } if y > 700.0 => 0.0,
            Transform::LogAbove { .. } => y.exp(),
            Transform::LogBelow { .. } => -y.exp(),
            Transform::Linear { s } => s,
        }
    }

    /// The coordinate of a number, which is first moved a hair inside open bounds.
    pub fn to_y(self, x: f64) -> f64 {
        match self {
            Transform::Logistic { lo, hi } => {
                let margin = 1e-9 * (hi - lo);
                let s = ((x - lo) / (hi - lo)).clamp(margin / (hi - lo), 1.0 - margin / (hi - lo));
                (s / (1.0 - s)).ln()
            }
            Transform::LogAbove { lo } => (x - lo).max(1e-300).ln(),
            Transform::LogBelow { hi } => (hi - x).max(1e-300).ln(),
            Transform::Linear { s } => x / s,
        }
    }
}

/// One free number of the model.
#[derive(Clone, Debug)]
pub struct FreeNumber {
    /// `Model.param` or `Model.param[c]` for one number of a multi-number value.
    pub name: String,
    /// The qualified name of its parameter (`GGX.albedo`).
    pub param_name: String,
    pub node: usize,
    pub param: usize,
    pub index: usize,
    pub lower: f64,
    pub upper: f64,
    /// Plausible range, for random starts.
    pub typical: (f64, f64),
    pub flags: ParamFlags,
    pub kind: ParamKind,
    pub transform: Transform,
}

impl FreeNumber {
    /// True for an albedo-like number (BBM's DiffuseScale or SpecularScale).
    pub fn is_scale(&self) -> bool {
        self.flags.0 & (ParamFlags::DIFFUSE_SCALE.0 | ParamFlags::SPECULAR_SCALE.0) != 0
    }
}

/// The free numbers of a model and how to rebuild it from them.
#[derive(Clone, Debug)]
pub struct ParamSpace {
    pub tree: ModelTree,
    pub free: Vec<FreeNumber>,
    /// Qualified names of every numeric parameter (free or not), for messages.
    pub all_names: Vec<String>,
}

/// A parameter of a model tree: its qualified name, its name, its node and its index.
type TreeParam = (String, &'static str, usize, usize);

/// Which of `params` the names in `fixed` fix (qualified names, or bare names where
/// unambiguous).
fn fixed_mask(params: &[TreeParam], fixed: &[String], all_names: &[String]) -> Result<Vec<bool>> {
    let mut is_fixed = vec![false; params.len()];
    for name in fixed {
        let hits: Vec<usize> = (0..params.len())
            .filter(|&k| params[k].0 == *name || params[k].1 == name.as_str())
            .collect();
        let exact: Vec<usize> = hits
            .iter()
            .copied()
            .filter(|&k| params[k].0 == *name)
            .collect();
        let chosen = if exact.len() == 1 { exact } else { hits };
        match chosen.len() {
            1 => is_fixed[chosen[0]] = true,
            0 => return Err(unknown_parameter(name, all_names)),
            _ => {
                let list: Vec<&str> = chosen.iter().map(|&k| params[k].0.as_str()).collect();
                return Err(Error::Usage(format!(
                    "`{name}` names several parameters ({}): give the qualified name",
                    list.join(", ")
                )));
            }
        }
    }
    Ok(is_fixed)
}

/// The free numbers of one parameter (a number pinned by its bounds is not free).
fn free_numbers(
    spec: &ParamSpec,
    value: &ParamValue,
    qualified: &str,
    node: usize,
    param: usize,
) -> Vec<FreeNumber> {
    let lower = spec.lower.as_ref().map(ParamValue::numbers);
    let upper = spec.upper.as_ref().map(ParamValue::numbers);
    let count = value.numbers().len();
    let mut free = vec![];
    for i in 0..count {
        let lo = lower.as_ref().map_or(f64::NEG_INFINITY, |l| l[i]);
        let hi = upper.as_ref().map_or(f64::INFINITY, |u| u[i]);
        if lo >= hi {
            continue;
        }
        let typical = spec.typical.unwrap_or((lo, hi));
        free.push(FreeNumber {
            name: format!("{qualified}{}", number_suffix(spec.kind, i, count)),
            param_name: qualified.to_string(),
            node,
            param,
            index: i,
            lower: lo,
            upper: hi,
            typical: (typical.0.max(lo), typical.1.min(hi)),
            flags: spec.flags,
            kind: spec.kind,
            transform: Transform::new(lo, hi, typical),
        });
    }
    free
}

impl ParamSpace {
    /// The free numbers of `tree`, less the parameters named in `fixed` (qualified names,
    /// `Model.param`, or bare parameter names when unambiguous). An unknown or ambiguous name,
    /// or a model left with no free number, is an error.
    pub fn new(tree: ModelTree, fixed: &[String]) -> Result<ParamSpace> {
        let nodes = tree.nodes();
        let names: Vec<&str> = nodes.iter().map(|n| n.reg.name).collect();
        let labels = node_labels(&names);
        let mut params: Vec<TreeParam> = vec![];
        for (ni, (node, label)) in nodes.iter().zip(&labels).enumerate() {
            for (pi, spec) in node.reg.params.iter().enumerate() {
                if !matches!(spec.kind, ParamKind::Text | ParamKind::Bool) {
                    params.push((format!("{label}.{}", spec.name), spec.name, ni, pi));
                }
            }
        }
        let all_names: Vec<String> = params.iter().map(|p| p.0.clone()).collect();
        let is_fixed = fixed_mask(&params, fixed, &all_names)?;
        let mut free = vec![];
        for (k, (qualified, _, ni, pi)) in params.iter().enumerate() {
            let spec = &nodes[*ni].reg.params[*pi];
            if !is_fixed[k] && !spec.flags.contains(ParamFlags::DEPENDENT) {
                free.extend(free_numbers(
                    spec,
                    &nodes[*ni].values[*pi],
                    qualified,
                    *ni,
                    *pi,
                ));
            }
        }
        if free.is_empty() {
            return Err(Error::Usage(format!(
                "the model `{}` has no free parameter to fit{}",
                to_string(&tree),
                if fixed.is_empty() {
                    String::new()
                } else {
                    " (every parameter is fixed or dependent)".into()
                }
            )));
        }
        Ok(ParamSpace {
            tree,
            free,
            all_names,
        })
    }

    /// The current numbers of the free parameters, clamped into their bounds.
    pub fn start(&self) -> Vec<f64> {
        let nodes = self.tree.nodes();
        self.free
            .iter()
            .map(|f| {
                let v = nodes[f.node].values[f.param].numbers()[f.index];
                v.clamp(f.lower, f.upper)
            })
            .collect()
    }

    /// The tree with the free numbers set to `x`.
    pub fn tree_at(&self, x: &[f64]) -> ModelTree {
        let mut t = self.tree.clone();
        for (f, &v) in self.free.iter().zip(x) {
            t.set_number(f.node, f.param, f.index, v);
        }
        t
    }

    /// Build the model with the free numbers set to `x`.
    pub fn build(&self, x: &[f64]) -> Result<Box<dyn Bsdf>> {
        self.tree_at(x).build()
    }

    /// Numbers from unbounded coordinates.
    pub fn to_x(&self, y: &[f64]) -> Vec<f64> {
        self.free
            .iter()
            .zip(y)
            .map(|(f, &y)| f.transform.to_x(y))
            .collect()
    }

    /// Unbounded coordinates of numbers.
    pub fn to_y(&self, x: &[f64]) -> Vec<f64> {
        self.free
            .iter()
            .zip(x)
            .map(|(f, &x)| f.transform.to_y(x))
            .collect()
    }
}

fn to_string(tree: &ModelTree) -> String {
    tree.build()
        .map(|b| crate::bsdf::to_bsdf_string(b.as_ref()))
        .unwrap_or_else(|_| tree.reg.name.to_string())
}

fn unknown_parameter(name: &str, all: &[String]) -> Error {
    let bare: Vec<&str> = all
        .iter()
        .map(|n| n.rsplit('.').next().unwrap_or(n))
        .collect();
    let near = crate::registry::suggest(name, all.iter().map(String::as_str).chain(bare));
    let mut msg = format!("the model has no parameter `{name}`");
    if let Some(s) = near.first() {
        msg.push_str(&format!(" (did you mean `{s}`?)"));
    }
    if all.is_empty() {
        msg.push_str("; it has no numeric parameters");
    } else {
        msg.push_str(&format!("; its parameters: {}", all.join(", ")));
    }
    Error::Usage(msg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parse_bsdf;

    fn space(s: &str, fixed: &[&str]) -> Result<ParamSpace> {
        let fixed: Vec<String> = fixed.iter().map(|s| s.to_string()).collect();
        ParamSpace::new(
            ModelTree::from_bsdf(parse_bsdf(s).unwrap().as_ref())?,
            &fixed,
        )
    }

    #[test]
    fn free_numbers_are_named_and_rebuilt() {
        let s = space("Aggregate(Lambertian(), GGX(roughness = 0.3))", &["eta"]).unwrap();
        let names: Vec<&str> = s.free.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "Lambertian.albedo[r]",
                "Lambertian.albedo[g]",
                "Lambertian.albedo[b]",
                "GGX.albedo[r]",
                "GGX.albedo[g]",
                "GGX.albedo[b]",
                "GGX.roughness"
            ]
        );
        let mut x = s.start();
        assert_eq!(x[6], 0.3);
        x[6] = 0.25;
        x[0] = 0.1;
        let b = s.build(&x).unwrap();
        assert_eq!(
            crate::bsdf::to_bsdf_string(b.as_ref()),
            "Aggregate(Lambertian(albedo = [0.1, 0.5, 0.5]), GGX(albedo = [0.5, 0.5, 0.5], roughness = 0.25, eta = 1.3))"
        );
    }

    #[test]
    fn repeated_models_get_indices_and_names_are_checked() {
        let s = space(
            "Aggregate(GGX(), GGX())",
            &["GGX[1].albedo", "GGX[2].albedo"],
        )
        .unwrap();
        let names: Vec<&str> = s.free.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "GGX[1].roughness",
                "GGX[1].eta",
                "GGX[2].roughness",
                "GGX[2].eta"
            ]
        );
        let e = space("Aggregate(GGX(), GGX())", &["roughness"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("several parameters"), "{e}");
        let e = space("GGX()", &["rougness"]).unwrap_err().to_string();
        assert!(
            e.contains("no parameter `rougness`") && e.contains("did you mean `roughness`?"),
            "{e}"
        );
        let e = space("GGX()", &["albedo", "roughness", "eta"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("no free parameter"), "{e}");
    }

    #[test]
    fn transforms_stay_within_bounds_and_invert() {
        for t in [
            Transform::new(0.0, 1.0, (0.0, 1.0)),
            Transform::new(0.0, f32::MAX as f64, (1.0, 1e4)),
            Transform::new(-(f32::MAX as f64), 2.0, (0.0, 1.0)),
            Transform::new(-(f32::MAX as f64), f32::MAX as f64, (-1.0, 1.0)),
        ] {
            for x in [0.25, 0.75, 1.5] {
                let y = t.to_y(x);
                if let Transform::Logistic { .. } = t {
                    if x > 1.0 {
                        continue;
                    }
                }
                assert!((t.to_x(y) - x).abs() < 1e-12, "{t:?} {x}");
            }
            for y in [-1e6, -30.0, 0.0, 30.0, 1e6] {
                assert!(t.to_x(y).is_finite(), "{t:?} {y}");
            }
        }
        let t = Transform::new(0.0, 1.0, (0.0, 1.0));
        assert!(t.to_y(0.0).is_finite() && t.to_y(1.0).is_finite());
        assert!((0.0..=1.0).contains(&t.to_x(-1e6)));
    }
}
