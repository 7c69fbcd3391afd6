//! The JSON importer: `{"model": "CookTorrance", "roughness": 0.2}`; Aggregate takes
//! `"models": [...]`. Numbers, arrays (nested for complex values), strings and nested model
//! objects map to the same syntax tree as the string importer, with byte spans, so errors get
//! the same caret; every error also names its JSON path (`$.models[1].roughness`).
//!
//! Keys other than `"model"` and `"models"` are named parameters. JSON has no infinity or NaN;
//! a number that overflows (`1e999`) is reported as not finite.

use super::ast::{Arg, Expr, ModelExpr};
use super::error::{Diagnostic, ImportError, Span};
use crate::text::quote;
use pest::iterators::Pair;
use pest::Parser;

#[derive(pest_derive::Parser)]
#[grammar_inline = r#"
WHITESPACE = _{ " " | "\t" | "\r" | "\n" }
json   = { SOI ~ value ~ EOI }
value  = _{ object | array | string | number | boolean | null }
object = { "{" ~ (pair ~ ("," ~ pair)*)? ~ "}" }
pair   = { string ~ ":" ~ value }
array  = { "[" ~ (value ~ ("," ~ value)*)? ~ "]" }
string = @{ "\"" ~ (!("\"" | "\\" | '\u{00}'..'\u{1F}') ~ ANY | escape)* ~ "\"" }
escape = _{ "\\" ~ ("\"" | "\\" | "/" | "b" | "f" | "n" | "r" | "t" | "u" ~ ASCII_HEX_DIGIT{4}) }
number = @{ "-"? ~ ("0" | ASCII_NONZERO_DIGIT ~ ASCII_DIGIT*) ~ ("." ~ ASCII_DIGIT+)? ~ (^"e" ~ ("+" | "-")? ~ ASCII_DIGIT+)? }
boolean = { "true" | "false" }
null   = { "null" }
"#]
struct JsonGrammar;

fn rule_name(r: &Rule) -> &'static str {
    match r {
        Rule::EOI => "end of input",
        Rule::WHITESPACE => "whitespace",
        Rule::json => "a JSON document",
        Rule::value => "a JSON value",
        Rule::object => "an object `{...}`",
        Rule::pair => "a key `\"name\": value`",
        Rule::array => "an array `[...]`",
        Rule::string => "a quoted string",
        Rule::escape => "an escape sequence",
        Rule::number => "a number",
        Rule::boolean => "true or false",
        Rule::null => "null",
    }
}

/// A JSON value with its byte span.
#[derive(Debug)]
enum Json<'a> {
    Object(Vec<(String, Span, Json<'a>)>, Span),
    Array(Vec<Json<'a>>, Span),
    Str(String, Span),
    Number(&'a str, Span),
    Other(&'a str, Span),
}

impl Json<'_> {
    fn span(&self) -> Span {
        match self {
            Json::Object(_, s)
            | Json::Array(_, s)
            | Json::Str(_, s)
            | Json::Number(_, s)
            | Json::Other(_, s) => *s,
        }
    }
}

fn span_of(p: &Pair<Rule>) -> Span {
    Span::new(p.as_span().start(), p.as_span().end())
}

fn unescape(quoted: &str) -> String {
    // The grammar admits only valid JSON strings, which serde_json decodes.
    serde_json::from_str::<String>(quoted).unwrap_or_else(|_| quoted.trim_matches('"').into())
}

fn convert(p: Pair<'_, Rule>) -> Json<'_> {
    let span = span_of(&p);
    match p.as_rule() {
        Rule::object => Json::Object(
            p.into_inner()
                .map(|pair| {
                    let mut it = pair.into_inner();
                    let k = it.next().expect("key");
                    let v = it.next().expect("value");
                    (unescape(k.as_str()), span_of(&k), convert(v))
                })
                .collect(),
            span,
        ),
        Rule::array => Json::Array(p.into_inner().map(convert).collect(), span),
        Rule::string => Json::Str(unescape(p.as_str()), span),
        Rule::number => Json::Number(p.as_str(), span),
        _ => Json::Other(p.as_str(), span),
    }
}

fn parse_json(src: &str) -> Result<Json<'_>, ImportError> {
    let mut pairs = JsonGrammar::parse(Rule::json, src).map_err(|e| syntax_error(src, e))?;
    let doc = pairs.next().expect("json");
    Ok(convert(doc.into_inner().next().expect("value")))
}

fn syntax_error(src: &str, e: pest::error::Error<Rule>) -> ImportError {
    use pest::error::{ErrorVariant, InputLocation};
    let pos = match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let (found, end) = super::string::found_at(src, pos);
    let message = match &e.variant {
        ErrorVariant::ParsingError { positives, .. } if !positives.is_empty() => {
            let mut names: Vec<&str> = positives.iter().map(rule_name).collect();
            names.dedup();
            let expected = match names.len() {
                1 => names[0].to_string(),
                n => format!("{} or {}", names[..n - 1].join(", "), names[n - 1]),
            };
            format!("expected {expected}, found {found}")
        }
        ErrorVariant::ParsingError { .. } => format!("unexpected {found}"),
        ErrorVariant::CustomError { message } => message.clone(),
    };
    let mut d = Diagnostic::new(
        format!("invalid JSON: {message}"),
        src,
        Some(Span::new(pos, end)),
    );
    d = d.with_invisible_hint();
    let before = src[..pos].trim_end();
    if before.ends_with(',') && (found == "`}`" || found == "`]`") {
        d = d.with_help("JSON allows no comma before a closing bracket");
    }
    if found.starts_with("`'") {
        d = d.with_help("JSON strings take double quotes");
    } else if found != "end of input" && found.chars().nth(1).is_some_and(char::is_alphabetic) {
        d = d.with_help("JSON keys and strings are written in double quotes");
    }
    d.into()
}

/// Parse a JSON model description into the shared syntax tree.
pub fn parse(src: &str) -> Result<ModelExpr, ImportError> {
    super::depth::check_nesting(src, super::depth::Syntax::Json)?;
    let v = parse_json(src)?;
    model(src, &v, "$")
}

fn err(src: &str, path: &str, msg: String, span: Span) -> ImportError {
    Diagnostic::new(format!("{msg} (at {path})"), src, Some(span)).into()
}

fn model(src: &str, v: &Json, path: &str) -> Result<ModelExpr, ImportError> {
    let Json::Object(members, span) = v else {
        return Err(err(
            src,
            path,
            format!(
                "expected a model object `{{\"model\": \"Name\", ...}}`, found {}",
                describe(v)
            ),
            v.span(),
        )
        .into_help("e.g. {\"model\": \"GGX\", \"roughness\": 0.2}"));
    };
    let Members {
        name,
        models,
        mut args,
    } = members_of(src, members, path)?;
    let Some((name, name_span)) = name else {
        return Err(err(
            src,
            path,
            "missing \"model\": \"<name>\"".into(),
            Span::new(span.start, span.start + 1),
        )
        .into_help("every model object names its model, e.g. {\"model\": \"GGX\"}"));
    };
    if let Some((list, kspan)) = models {
        // The children come first, as positional arguments.
        let children = children(src, name, list, kspan, &format!("{path}.models"))?;
        args.splice(0..0, children);
    }
    Ok(ModelExpr {
        name: name.to_string(),
        name_span,
        args,
        span: *span,
    })
}

/// The keys of a model object: `"model"`, `"models"` and the parameters (in order).
struct Members<'j> {
    name: Option<(&'j str, Span)>,
    models: Option<(&'j Json<'j>, Span)>,
    args: Vec<Arg>,
}

fn members_of<'j>(
    src: &str,
    members: &'j [(String, Span, Json<'j>)],
    path: &str,
) -> Result<Members<'j>, ImportError> {
    let mut m = Members {
        name: None,
        models: None,
        args: vec![],
    };
    for (k, kspan, val) in members {
        let here = format!("{path}.{}", quote(k));
        let twice = || err(src, &here, format!("key {k:?} is given twice"), *kspan);
        match k.as_str() {
            "model" => {
                if m.name.is_some() {
                    return Err(twice());
                }
                let Json::Str(n, s) = val else {
                    return Err(err(
                        src,
                        &here,
                        format!("\"model\" takes a model name, found {}", describe(val)),
                        val.span(),
                    ));
                };
                m.name = Some((n, *s));
            }
            "models" => {
                if m.models.is_some() {
                    return Err(twice());
                }
                m.models = Some((val, *kspan));
            }
            _ => m.args.push(Arg {
                name: Some((k.clone(), *kspan)),
                value: value(src, val, &here)?,
            }),
        }
    }
    Ok(m)
}

/// The child models of `"models": [...]` (at `path`) of the model `name`, as positional
/// arguments.
fn children(
    src: &str,
    name: &str,
    list: &Json,
    kspan: Span,
    path: &str,
) -> Result<Vec<Arg>, ImportError> {
    let takes_children = crate::registry::Registry::global()
        .ok()
        .and_then(|r| r.get(name))
        .is_none_or(|r| r.takes_children);
    if !takes_children {
        return Err(err(
            src,
            path,
            format!("`{}` does not take child models", quote(name)),
            kspan,
        )
        .into_help("only composite models such as Aggregate take \"models\": [...]"));
    }
    let Json::Array(items, _) = list else {
        return Err(err(
            src,
            path,
            format!(
                "\"models\" takes an array of models, found {}",
                describe(list)
            ),
            list.span(),
        ));
    };
    items
        .iter()
        .enumerate()
        .map(|(i, m)| {
            Ok(Arg {
                name: None,
                value: Expr::Model(model(src, m, &format!("{path}[{i}]"))?),
            })
        })
        .collect()
}

fn describe(v: &Json) -> String {
    match v {
        Json::Object(..) => "an object".into(),
        Json::Array(..) => "an array".into(),
        Json::Str(..) => "a string".into(),
        Json::Number(..) => "a number".into(),
        Json::Other(t, _) => format!("`{t}`"),
    }
}

fn value(src: &str, v: &Json, path: &str) -> Result<Expr, ImportError> {
    Ok(match v {
        Json::Number(text, span) => {
            let x: f64 = text.parse().map_err(|_| {
                err(
                    src,
                    path,
                    format!("invalid number `{}`", quote(text)),
                    *span,
                )
            })?;
            if !x.is_finite() {
                return Err(err(
                    src,
                    path,
                    format!("number `{}` is not finite", quote(text)),
                    *span,
                )
                .into_help("parameters must be finite numbers"));
            }
            Expr::Number(x, *span)
        }
        Json::Array(items, span) => Expr::Vector(
            items
                .iter()
                .enumerate()
                .map(|(i, x)| value(src, x, &format!("{path}[{i}]")))
                .collect::<Result<_, _>>()?,
            *span,
        ),
        Json::Str(s, span) => Expr::Text(s.clone(), *span),
        Json::Object(..) => Expr::Model(model(src, v, path)?),
        // A switch, as a whole value only (the resolver checks that the parameter is one).
        Json::Other(t @ ("true" | "false"), span) if !path.ends_with(']') => {
            Expr::Text(t.to_string(), *span)
        }
        Json::Other(t, span) => {
            return Err(err(
                src,
                path,
                format!("expected a number, an array, a string or a model object, found `{t}`"),
                *span,
            ))
        }
    })
}

/// The JSON path of the value, key or model whose span is `span` (for messages from the
/// resolver), e.g. `$.models[1].roughness`.
pub fn path_at(src: &str, span: Span) -> Option<String> {
    let v = parse_json(src).ok()?;
    find(&v, span, "$")
}

fn find(v: &Json, span: Span, path: &str) -> Option<String> {
    if v.span() == span {
        return Some(path.to_string());
    }
    match v {
        Json::Object(members, _) => members.iter().find_map(|(k, ks, val)| {
            let here = format!("{path}.{}", quote(k));
            if *ks == span {
                Some(here)
            } else {
                find(val, span, &here)
            }
        }),
        Json::Array(items, _) => items
            .iter()
            .enumerate()
            .find_map(|(i, x)| find(x, span, &format!("{path}[{i}]"))),
        _ => None,
    }
}

trait IntoHelp {
    fn into_help(self, h: &str) -> ImportError;
}
impl IntoHelp for ImportError {
    fn into_help(self, h: &str) -> ImportError {
        let ImportError(d) = self;
        ImportError::from(d.with_help(h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_models_and_aggregates_with_spans() {
        let src = r#"{"model": "Aggregate", "models": [{"model": "Lambertian", "albedo": [0.1, 0.2, 3e-1]}, {"model": "GGX", "roughness": 0.2}]}"#;
        let m = parse(src).unwrap();
        assert_eq!(m.name, "Aggregate");
        assert_eq!(m.args.len(), 2);
        let Expr::Model(l) = &m.args[0].value else {
            panic!()
        };
        assert_eq!(l.name, "Lambertian");
        let Expr::Vector(items, span) = &l.args[0].value else {
            panic!()
        };
        assert_eq!(&src[span.start..span.end], "[0.1, 0.2, 3e-1]");
        assert_eq!(items[2], Expr::Number(0.3, items[2].span()));
        assert_eq!(path_at(src, *span).as_deref(), Some("$.models[0].albedo"));
        let Expr::Model(g) = &m.args[1].value else {
            panic!()
        };
        let (_, ks) = g.args[0].name.as_ref().unwrap();
        assert_eq!(&src[ks.start..ks.end], "\"roughness\"");
        assert_eq!(path_at(src, g.span).as_deref(), Some("$.models[1]"));
        assert_eq!(
            path_at(src, g.name_span).as_deref(),
            Some("$.models[1].model")
        );
    }

    #[test]
    fn errors_name_the_json_path() {
        let e = parse(r#"{"roughness": 1}"#).unwrap_err().to_string();
        assert!(
            e.contains("missing \"model\"") && e.contains("(at $)"),
            "{e}"
        );
        let e =
            parse(r#"{"model": "Aggregate", "models": [{"model": "GGX", "albedo": [1, true]}]}"#)
                .unwrap_err()
                .to_string();
        assert!(e.contains("(at $.models[0].albedo[1])"), "{e}");
        assert!(e.contains("found `true`"), "{e}");
        let e = parse("{\"model\": ").unwrap_err().to_string();
        assert!(e.contains("invalid JSON: expected"), "{e}");
        assert!(e.contains("1:11"), "{e}");
        let e = parse(r#"{"model": "GGX", "roughness": 1e999}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not finite") && e.contains("$.roughness"), "{e}");
        let e = parse(r#"{"model": "GGX", "models": []}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not take child models"), "{e}");
    }

    #[test]
    fn strings_are_unescaped() {
        let m = parse(r#"{"model": "Merl", "filename": "a\"b\u00e9.binary"}"#).unwrap();
        assert_eq!(
            m.args[0].value,
            Expr::Text("a\"bé.binary".into(), m.args[0].value.span())
        );
    }
}
