//! The syntax tree shared by all importers: a model call with arguments.

use super::error::Span;

/// A value in a BSDF description.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    Number(f64, Span),
    Vector(Vec<Expr>, Span),
    Text(String, Span),
    Model(ModelExpr),
}

impl Expr {
    pub fn span(&self) -> Span {
        match self {
            Expr::Number(_, s) | Expr::Vector(_, s) | Expr::Text(_, s) => *s,
            Expr::Model(m) => m.span,
        }
    }
    /// What the value is, for messages ("a number", "a list of 3 values", ...).
    pub fn describe(&self) -> String {
        match self {
            Expr::Number(..) => "a number".into(),
            Expr::Vector(v, _) => format!(
                "a list of {} value{}",
                v.len(),
                if v.len() == 1 { "" } else { "s" }
            ),
            Expr::Text(t, _) if t == "true" || t == "false" => format!("the switch value `{t}`"),
            Expr::Text(t, _) => format!("the text `{}`", crate::text::quote(t)),
            Expr::Model(m) => format!("a model `{}`", m.name),
        }
    }
}

/// One argument: `value` or `name = value`.
#[derive(Clone, Debug, PartialEq)]
pub struct Arg {
    pub name: Option<(String, Span)>,
    pub value: Expr,
}

/// `Name(args)`.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelExpr {
    pub name: String,
    pub name_span: Span,
    pub args: Vec<Arg>,
    pub span: Span,
}
