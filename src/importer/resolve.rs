//! Turn a syntax tree into a model: look up the model, match arguments to its parameter
//! table, convert values to their kinds, and build it.

use super::ast::{Arg, Expr, ModelExpr};
use super::error::{Diagnostic, ImportError, Span, Warning};
use crate::bsdf::{Bsdf, ModelRegistration};
use crate::params::{ParamKind, ParamSpec, ParamValue, Params};
use crate::registry::Registry;
use crate::text::quote;

/// A composite's child models, and the arguments that are the model's own parameters.
type ChildrenAndOwn<'m> = (Vec<Box<dyn Bsdf>>, Vec<&'m Arg>);

/// Resolves syntax trees against the registry, collecting warnings.
pub struct Resolver<'a> {
    pub source: &'a str,
    pub registry: &'static Registry,
    /// Whether spans point into `source` (false for importers without positions).
    pub spans: bool,
    pub warnings: Vec<Warning>,
    /// One shared copy of `source` for every diagnostic (made with the first one).
    shared: std::cell::OnceCell<std::sync::Arc<str>>,
}

impl<'a> Resolver<'a> {
    pub fn new(source: &'a str, registry: &'static Registry, spans: bool) -> Self {
        Resolver {
            source,
            registry,
            spans,
            warnings: vec![],
            shared: std::cell::OnceCell::new(),
        }
    }

    fn diag(&self, msg: impl Into<String>, span: Span) -> Diagnostic {
        let source = self.shared.get_or_init(|| self.source.into()).clone();
        Diagnostic::new(msg, source, self.spans.then_some(span))
    }

    /// Build the model a tree describes: look it up, build its children, bind its
    /// arguments to its parameters, fill in the defaults, construct.
    pub fn build(&mut self, m: &ModelExpr) -> Result<Box<dyn Bsdf>, ImportError> {
        let reg = self.lookup(m)?;
        let (children, own) = self.children(m, reg)?;
        let slots = self.bind(m, reg.params, own)?;
        let values = self.with_defaults(m, reg.params, slots)?;
        let clamped = crate::params::clamped_to_bounds(reg.params, &values);
        let b = self.construct(m, reg, values.clone(), children)?;
        // Values outside their bounds are used as given where the model is finite with them
        // (the params layer's policy, crate::params::clamped_to_bounds).
        let Some(clamped) = clamped.filter(|_| !crate::registry::representable(b.as_ref())) else {
            return Ok(b);
        };
        let warnings = self.warnings.len();
        let (children, _) = self.children(m, reg)?;
        self.warnings.truncate(warnings);
        self.warn_clamped(m, reg.params, &values, &clamped);
        self.construct(m, reg, clamped, children)
    }

    fn construct(
        &self,
        m: &ModelExpr,
        reg: &ModelRegistration,
        values: Vec<ParamValue>,
        children: Vec<Box<dyn Bsdf>>,
    ) -> Result<Box<dyn Bsdf>, ImportError> {
        (reg.build)(&Params::new(reg.params, values), children).map_err(|e| {
            self.diag(format!("cannot build `{}`: {e}", m.name), m.span)
                .into()
        })
    }

    /// The warning of values clamped to their bounds: the model is not finite with them.
    fn warn_clamped(
        &mut self,
        m: &ModelExpr,
        specs: &[ParamSpec],
        given: &[ParamValue],
        clamped: &[ParamValue],
    ) {
        let changed: Vec<String> = specs
            .iter()
            .zip(given.iter().zip(clamped))
            .filter(|(_, (g, c))| g != c)
            .map(|(s, (g, c))| format!("`{} = {g}` to {c}", s.name))
            .collect();
        let d = self.diag(
            format!(
                "`{}` gives non-finite values with {}: clamped {}",
                m.name,
                if changed.len() == 1 {
                    "this value"
                } else {
                    "these values"
                },
                changed.join(", ")
            ),
            m.span,
        );
        self.warnings.push(Warning(d.with_help(
            "a value outside its bounds is used as given only where the model stays finite",
        )));
    }

    /// The registration of the model a tree names.
    fn lookup(&self, m: &ModelExpr) -> Result<&'static ModelRegistration, ImportError> {
        self.registry.get(&m.name).ok_or_else(|| {
            let mut d = self.diag(format!("unknown model `{}`", quote(&m.name)), m.name_span);
            if let Some(s) = self.registry.suggest(&m.name).first() {
                d = d.with_help(format!("did you mean `{s}`?"));
            }
            let names: Vec<_> = self.registry.names().collect();
            d.with_help(format!("known models: {}", names.join(", ")))
                .into()
        })
    }

    /// A composite's positional arguments are its child models (built here); named ones are
    /// its own parameters (if its table has any). Every argument of a plain model is its own.
    fn children<'m>(
        &mut self,
        m: &'m ModelExpr,
        reg: &ModelRegistration,
    ) -> Result<ChildrenAndOwn<'m>, ImportError> {
        if !reg.takes_children {
            return Ok((vec![], m.args.iter().collect()));
        }
        let mut children = vec![];
        let mut own = vec![];
        for a in &m.args {
            match &a.name {
                Some((n, s)) if reg.params.is_empty() => {
                    return Err(self
                        .diag(
                            format!(
                                "`{}` takes models, not named parameters (found `{} = ...`)",
                                m.name,
                                quote(n)
                            ),
                            *s,
                        )
                        .into());
                }
                Some(_) => own.push(a),
                None => children.push(self.child(m, &a.value)?),
            }
        }
        if children.is_empty() {
            let example = if reg.example.is_empty() {
                format!("{}(Lambertian(), GGX(roughness = 0.2))", m.name)
            } else {
                reg.example.to_string()
            };
            return Err(self
                .diag(format!("`{}()` needs at least one model", m.name), m.span)
                .with_help(format!("e.g. {example}"))
                .into());
        }
        Ok((children, own))
    }

    /// A composite's positional argument, which must be a model.
    fn child(&mut self, m: &ModelExpr, v: &Expr) -> Result<Box<dyn Bsdf>, ImportError> {
        let Expr::Model(child) = v else {
            let mut d = self.diag(
                format!("`{}` takes models, found {}", m.name, v.describe()),
                v.span(),
            );
            if let Expr::Text(t, _) = v {
                if self.registry.get(t).is_some() {
                    d = d.with_help(format!("a model needs parentheses: `{t}()`"));
                }
            }
            return Err(d.into());
        };
        self.build(child)
    }

    /// Each argument in the slot of its parameter, converted to the parameter's kind (a value
    /// outside its bounds is warned about and kept), with the span that gave it.
    fn bind(
        &mut self,
        m: &ModelExpr,
        specs: &[ParamSpec],
        own: Vec<&Arg>,
    ) -> Result<Vec<Option<(ParamValue, Span)>>, ImportError> {
        let mut slots: Vec<Option<(ParamValue, Span)>> = vec![None; specs.len()];
        let mut seen_named: Option<&str> = None;
        let mut positional = 0usize;
        for a in own {
            let (index, span) = match &a.name {
                Some((n, s)) => {
                    seen_named = Some(n);
                    (self.named_index(m, specs, n, *s)?, *s)
                }
                None => {
                    self.check_positional(m, specs, seen_named, positional, &a.value)?;
                    positional += 1;
                    (positional - 1, a.value.span())
                }
            };
            if let Some((_, first)) = &slots[index] {
                return Err(self.given_twice(&specs[index], *first, span));
            }
            let v = self.convert(&specs[index], &a.value)?;
            if !specs[index].in_bounds(&v) {
                self.warn_out_of_bounds(m, &specs[index], &v, a.value.span());
            }
            slots[index] = Some((v, span));
        }
        Ok(slots)
    }

    /// The index of the parameter a named argument names.
    fn named_index(
        &self,
        m: &ModelExpr,
        specs: &[ParamSpec],
        name: &str,
        span: Span,
    ) -> Result<usize, ImportError> {
        specs.iter().position(|p| p.name == name).ok_or_else(|| {
            let mut d = self.diag(
                format!("unknown parameter `{}` for model `{}`", quote(name), m.name),
                span,
            );
            if let Some(best) = crate::registry::suggest(name, specs.iter().map(|p| p.name)).first()
            {
                d = d.with_help(format!("did you mean `{best}`?"));
            }
            d.with_help(valid_list(specs)).into()
        })
    }

    /// Refuse a positional argument after a named one, or beyond the parameter table
    /// (`positional` arguments came before it).
    fn check_positional(
        &self,
        m: &ModelExpr,
        specs: &[ParamSpec],
        seen_named: Option<&str>,
        positional: usize,
        value: &Expr,
    ) -> Result<(), ImportError> {
        if let Some(named) = seen_named {
            return Err(self
                .diag(
                    format!("positional argument after the named argument `{named}`"),
                    value.span(),
                )
                .with_help(
                    "give every argument after a named one by name \
                     (BBM silently drops such an argument)",
                )
                .with_help(valid_list(specs))
                .into());
        }
        if positional >= specs.len() {
            return Err(self
                .diag(
                    format!(
                        "too many arguments for `{}`: it takes at most {}",
                        m.name,
                        specs.len()
                    ),
                    value.span(),
                )
                .with_help(valid_list(specs))
                .into());
        }
        Ok(())
    }

    /// The error of a parameter given a second time (at `span`; first at `first`).
    fn given_twice(&self, spec: &ParamSpec, first: Span, span: Span) -> ImportError {
        let (line, col) = self.diag("", first).line_col(first.start);
        let mut d = self.diag(format!("parameter `{}` is given twice", spec.name), span);
        if self.spans {
            d = d.with_help(format!("first given at {line}:{col}"));
        }
        d.with_help("give each parameter once (BBM keeps the last value)")
            .into()
    }

    fn warn_out_of_bounds(&mut self, m: &ModelExpr, spec: &ParamSpec, v: &ParamValue, span: Span) {
        let bounds = bounds_text(spec).unwrap_or_default();
        let d = self.diag(
            format!(
                "`{} = {v}` is outside its bounds {bounds} for `{}`",
                spec.name, m.name
            ),
            span,
        );
        self.warnings
            .push(Warning(d.with_help("the value is used as given")));
    }

    /// The value of every parameter: given, else its default (a parameter without one must
    /// be given).
    fn with_defaults(
        &self,
        m: &ModelExpr,
        specs: &[ParamSpec],
        slots: Vec<Option<(ParamValue, Span)>>,
    ) -> Result<Vec<ParamValue>, ImportError> {
        specs
            .iter()
            .zip(slots)
            .map(|(s, slot)| match (slot, &s.default) {
                (Some((v, _)), _) => Ok(v),
                (None, Some(d)) => Ok(d.clone()),
                (None, None) => Err(self
                    .diag(
                        format!("`{}` needs the parameter `{}`", m.name, s.name),
                        m.span,
                    )
                    .into()),
            })
            .collect()
    }

    fn numbers(&self, spec: &ParamSpec, e: &Expr, n: usize) -> Result<Vec<f64>, ImportError> {
        match e {
            Expr::Number(v, _) => Ok(vec![*v; n]),
            Expr::Vector(items, span) => {
                if items.len() != n && items.len() != 1 {
                    return Err(self
                        .diag(
                            format!(
                                "`{}` takes {n} numbers, found a list of {}",
                                spec.name,
                                items.len()
                            ),
                            *span,
                        )
                        .with_help(format!(
                            "give {} or one number for all {n}",
                            template(spec.kind)
                        ))
                        .into());
                }
                let nums = items
                    .iter()
                    .map(|i| match i {
                        Expr::Number(v, _) => Ok(*v),
                        other => Err(ImportError::from(self.diag(
                            format!("`{}` takes numbers, found {}", spec.name, other.describe()),
                            other.span(),
                        ))),
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(if nums.len() == 1 {
                    vec![nums[0]; n]
                } else {
                    nums
                })
            }
            other => Err(self
                .diag(
                    format!(
                        "`{}` takes {}, found {}",
                        spec.name,
                        spec.kind.describe(),
                        other.describe()
                    ),
                    other.span(),
                )
                .into()),
        }
    }

    fn convert(&self, spec: &ParamSpec, e: &Expr) -> Result<ParamValue, ImportError> {
        let wrong = |what: &str| -> ImportError {
            self.diag(
                format!("`{}` takes {what}, found {}", spec.name, e.describe()),
                e.span(),
            )
            .into()
        };
        Ok(match spec.kind {
            ParamKind::Scalar => match e {
                Expr::Number(v, _) => ParamValue::Scalar(*v),
                _ => return Err(wrong("a number")),
            },
            ParamKind::Vec2 => {
                let n = self.numbers(spec, e, 2)?;
                ParamValue::Vec2([n[0], n[1]])
            }
            ParamKind::Rgb => {
                let n = self.numbers(spec, e, 3)?;
                ParamValue::Rgb([n[0], n[1], n[2]])
            }
            ParamKind::Complex => match e {
                // A scalar is a real index of refraction: the imaginary part stays 0.
                Expr::Number(v, _) => ParamValue::Complex([*v, 0.0]),
                _ => {
                    let n = self.numbers(spec, e, 2)?;
                    ParamValue::Complex([n[0], n[1]])
                }
            },
            ParamKind::ComplexRgb | ParamKind::RgbPair => {
                let pair = match e {
                    Expr::Number(v, _) if spec.kind == ParamKind::ComplexRgb => [[*v; 3], [0.0; 3]],
                    Expr::Number(v, _) => [[*v; 3]; 2],
                    Expr::Vector(items, span) => {
                        if items.len() != 2 {
                            return Err(self
                                .diag(
                                    format!(
                                        "`{}` takes a pair [[r, g, b], [r, g, b]], found a list of {}",
                                        spec.name,
                                        items.len()
                                    ),
                                    *span,
                                )
                                .into());
                        }
                        let a = self.numbers(spec, &items[0], 3)?;
                        let b = self.numbers(spec, &items[1], 3)?;
                        [[a[0], a[1], a[2]], [b[0], b[1], b[2]]]
                    }
                    _ => return Err(wrong("a pair of RGB values")),
                };
                if spec.kind == ParamKind::ComplexRgb {
                    ParamValue::ComplexRgb(pair)
                } else {
                    ParamValue::RgbPair(pair)
                }
            }
            ParamKind::Text => match e {
                Expr::Text(s, _) => ParamValue::Text(s.clone().into()),
                _ => return Err(wrong("a quoted string")),
            },
            ParamKind::Bool => match e {
                Expr::Text(s, _) if s.eq_ignore_ascii_case("true") => ParamValue::Bool(true),
                Expr::Text(s, _) if s.eq_ignore_ascii_case("false") => ParamValue::Bool(false),
                Expr::Number(v, _) if *v == 1.0 => ParamValue::Bool(true),
                Expr::Number(v, _) if *v == 0.0 => ParamValue::Bool(false),
                _ => return Err(wrong("true or false")),
            },
        })
    }
}

/// What a list for `kind` looks like, for messages.
fn template(kind: ParamKind) -> &'static str {
    match kind {
        ParamKind::Rgb | ParamKind::ComplexRgb | ParamKind::RgbPair => "[r, g, b]",
        ParamKind::Complex => "[re, im]",
        _ => "[u, v]",
    }
}

/// A bound as written in messages and `bbm list`: `FLT_MAX` for BBM's "no upper bound", and
/// BBM's single-precision bounds in their shortest single-precision form (`1.1920929e-7`
/// for FLT_EPSILON rather than its 17 digits as a double).
pub fn format_bound(v: f64) -> String {
    if v == crate::params::FLT_MAX {
        return "FLT_MAX".into();
    }
    if v == -crate::params::FLT_MAX {
        return "-FLT_MAX".into();
    }
    let single = v as f32;
    if f64::from(single) == v && v != 0.0 && !(1e-5..1e16).contains(&v.abs()) {
        format!("{single:e}")
    } else if f64::from(single) == v {
        format!("{single}")
    } else {
        crate::params::format_number(v)
    }
}

/// A parameter's bounds, e.g. `[0, 1]` (the same for every number) or
/// `[1, 0] to [5, 10]`; `None` for a parameter without bounds.
pub fn bounds_text(spec: &ParamSpec) -> Option<String> {
    let (lo, hi) = (
        spec.lower.as_ref()?.numbers(),
        spec.upper.as_ref()?.numbers(),
    );
    let same = |v: &[f64]| v.iter().all(|x| x.to_bits() == v[0].to_bits());
    if !lo.is_empty() && same(&lo) && same(&hi) {
        return Some(format!(
            "[{}, {}]",
            format_bound(lo[0]),
            format_bound(hi[0])
        ));
    }
    // Two halves (complex: real and imaginary part), each the same for every number.
    let halves = match spec.kind {
        ParamKind::Complex => Some(("re", "im")),
        ParamKind::ComplexRgb => Some(("re", "im")),
        ParamKind::RgbPair => Some(("first", "second")),
        _ => None,
    };
    if let Some((a, b)) = halves {
        let h = lo.len() / 2;
        if same(&lo[..h]) && same(&lo[h..]) && same(&hi[..h]) && same(&hi[h..]) {
            return Some(format!(
                "{a} [{}, {}], {b} [{}, {}]",
                format_bound(lo[0]),
                format_bound(hi[0]),
                format_bound(lo[h]),
                format_bound(hi[h])
            ));
        }
    }
    let (l, u) = (spec.lower.as_ref()?, spec.upper.as_ref()?);
    Some(format!("{l} to {u}").replace(
        &crate::params::format_number(crate::params::FLT_MAX),
        "FLT_MAX",
    ))
}

fn valid_list(specs: &[ParamSpec]) -> String {
    if specs.is_empty() {
        "this model has no parameters".into()
    } else {
        format!(
            "valid parameters: {}",
            specs.iter().map(|p| p.name).collect::<Vec<_>>().join(", ")
        )
    }
}
