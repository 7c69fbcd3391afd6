//! Turn a syntax tree into a model: look up the model, match arguments to its parameter
//! table, convert values to their kinds, and build it.

use super::ast::{Expr, ModelExpr};
use super::error::{Diagnostic, ImportError, Span, Warning};
use crate::bsdf::Bsdf;
use crate::params::{ParamKind, ParamSpec, ParamValue, Params};
use crate::registry::Registry;
use crate::text::quote;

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

    /// Build the model a tree describes.
    pub fn build(&mut self, m: &ModelExpr) -> Result<Box<dyn Bsdf>, ImportError> {
        let reg = self.registry.get(&m.name).ok_or_else(|| {
            let mut d = self.diag(format!("unknown model `{}`", quote(&m.name)), m.name_span);
            if let Some(s) = self.registry.suggest(&m.name).first() {
                d = d.with_help(format!("did you mean `{s}`?"));
            }
            let names: Vec<_> = self.registry.names().collect();
            d.with_help(format!("known models: {}", names.join(", ")))
        })?;

        // A composite's positional arguments are its child models; named ones are its own
        // parameters (if its table has any).
        let mut children = vec![];
        let mut own: Vec<&super::ast::Arg> = vec![];
        for a in &m.args {
            if !reg.takes_children {
                own.push(a);
                continue;
            }
            if let Some((n, s)) = &a.name {
                if reg.params.is_empty() {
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
                own.push(a);
                continue;
            }
            match &a.value {
                Expr::Model(child) => children.push(self.build(child)?),
                v => {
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
                }
            }
        }
        if reg.takes_children && children.is_empty() {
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

        let specs = reg.params;
        let mut slots: Vec<Option<(ParamValue, Span)>> = vec![None; specs.len()];
        let mut seen_named: Option<&str> = None;
        let mut positional = 0usize;
        for a in own {
            let (index, span) = match &a.name {
                Some((n, s)) => {
                    seen_named = Some(n);
                    let i = specs.iter().position(|p| p.name == n).ok_or_else(|| {
                        let mut d = self.diag(
                            format!("unknown parameter `{}` for model `{}`", quote(n), m.name),
                            *s,
                        );
                        if let Some(best) =
                            super::super::registry::suggest(n, specs.iter().map(|p| p.name)).first()
                        {
                            d = d.with_help(format!("did you mean `{best}`?"));
                        }
                        d.with_help(valid_list(specs))
                    })?;
                    (i, *s)
                }
                None => {
                    if let Some(named) = seen_named {
                        return Err(self
                            .diag(
                                format!("positional argument after the named argument `{named}`"),
                                a.value.span(),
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
                                a.value.span(),
                            )
                            .with_help(valid_list(specs))
                            .into());
                    }
                    positional += 1;
                    (positional - 1, a.value.span())
                }
            };
            if let Some((_, first)) = &slots[index] {
                let (line, col) = self.diag("", *first).line_col(first.start);
                let mut d = self.diag(
                    format!("parameter `{}` is given twice", specs[index].name),
                    span,
                );
                if self.spans {
                    d = d.with_help(format!("first given at {line}:{col}"));
                }
                return Err(d
                    .with_help("give each parameter once (BBM keeps the last value)")
                    .into());
            }
            let v = self.convert(&specs[index], &a.value)?;
            if !specs[index].in_bounds(&v) {
                let bounds = bounds_text(&specs[index]).unwrap_or_default();
                self.warnings.push(Warning(
                    self.diag(
                        format!(
                            "`{} = {v}` is outside its bounds {bounds} for `{}`",
                            specs[index].name, m.name
                        ),
                        a.value.span(),
                    )
                    .with_help("the value is used as given"),
                ));
            }
            slots[index] = Some((v, span));
        }
        let mut values = Vec::with_capacity(specs.len());
        for (s, slot) in specs.iter().zip(slots) {
            match (slot, &s.default) {
                (Some((v, _)), _) => values.push(v),
                (None, Some(d)) => values.push(d.clone()),
                (None, None) => {
                    return Err(self
                        .diag(
                            format!("`{}` needs the parameter `{}`", m.name, s.name),
                            m.span,
                        )
                        .into())
                }
            }
        }
        (reg.build)(&Params::new(specs, values), children).map_err(|e| {
            self.diag(format!("cannot build `{}`: {e}", m.name), m.span)
                .into()
        })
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
