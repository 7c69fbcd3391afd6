//! The BBM string importer: a pest grammar (`grammar/bsdf.pest`) parsed into [`ModelExpr`].

use super::ast::{Arg, Expr, ModelExpr};
use super::error::{Diagnostic, ImportError, Span};
use pest::iterators::Pair;
use pest::Parser;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/bsdf.pest"]
struct BsdfGrammar;

/// Human name of a grammar rule, for "expected ..." messages.
fn rule_name(r: &Rule) -> &'static str {
    match r {
        Rule::EOI => "end of input",
        Rule::WHITESPACE => "whitespace",
        Rule::COMMENT => "a comment",
        Rule::bsdf => "a BSDF description",
        Rule::model => "a model such as `GGX(roughness = 0.2)`",
        Rule::model_name => "a model name",
        Rule::arguments => "arguments",
        Rule::argument => "an argument",
        Rule::named_argument => "a named argument `name = value`",
        Rule::parameter_name => "a parameter name",
        Rule::value => "a value (number, [list], \"string\" or model)",
        Rule::vector => "a list `[a, b, c]`",
        Rule::number => "a number",
        Rule::string => "a quoted string",
        Rule::string_body | Rule::string_body_single => "string contents",
        Rule::identifier => "a name",
        Rule::sign => "a sign",
        Rule::special => "inf or nan",
        Rule::mantissa => "digits",
        Rule::exponent => "an exponent",
        Rule::bare_text => "text",
        Rule::bare_char => "a character",
        Rule::items => "list items",
    }
}

/// Parse a BSDF string into its syntax tree.
pub fn parse(src: &str) -> Result<ModelExpr, ImportError> {
    super::depth::check_nesting(src, super::depth::Syntax::Bsdf)?;
    // Track the literal tokens tried at the furthest position, for "expected `,` or `)`".
    pest::set_error_detail(true);
    let mut pairs = BsdfGrammar::parse(Rule::bsdf, src).map_err(|e| syntax_error(src, e))?;
    let bsdf = pairs.next().expect("bsdf rule");
    let model = bsdf.into_inner().next().expect("model");
    convert_model(src, model)
}

fn syntax_error(src: &str, e: pest::error::Error<Rule>) -> ImportError {
    use pest::error::InputLocation;
    let rule_pos = match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let (pos, expected) = match expected_at_furthest(&e) {
        Some((p, list)) if p >= rule_pos && !list.is_empty() => (p, list),
        _ => (rule_pos, expected_rules(&e)),
    };
    // At the end, point just after the last text rather than at trailing blank lines.
    let pos = if src[pos.min(src.len())..].trim().is_empty() {
        src.trim_end().len().min(pos)
    } else {
        pos
    };
    let (found, end) = found_at(src, pos);
    let message = if expected.is_empty() {
        format!("unexpected {found}")
    } else {
        let n = expected.len();
        let list = match n {
            1 => expected[0].clone(),
            _ => format!("{} or {}", expected[..n - 1].join(", "), expected[n - 1]),
        };
        format!("expected {list}, found {found}")
    };
    Diagnostic::new(
        format!("syntax error: {message}"),
        src,
        Some(Span::new(pos, end)),
    )
    .with_invisible_hint()
    .into()
}

/// What is at `pos`, for "found ...": a whole word or number, else one character.
pub(crate) fn found_at(src: &str, pos: usize) -> (String, usize) {
    let rest = &src[pos.min(src.len())..];
    let Some(c) = rest.chars().next().filter(|_| !rest.trim().is_empty()) else {
        return ("end of input".into(), pos);
    };
    let word = |c: char| c.is_alphanumeric() || matches!(c, '_' | '.' | '-' | '+');
    let len = if word(c) {
        rest.find(|c: char| !word(c)).unwrap_or(rest.len())
    } else {
        c.len_utf8()
    };
    let len = len.min(40);
    let len = (0..=len)
        .rev()
        .find(|&l| rest.is_char_boundary(l))
        .unwrap_or(0);
    (format!("`{}`", crate::text::quote(&rest[..len])), pos + len)
}

/// The "expected ..." list at the furthest position the parser reached, from pest's detailed
/// parse attempts (literal tokens and the rules that were trying to match there).
fn expected_at_furthest(e: &pest::error::Error<Rule>) -> Option<(usize, Vec<String>)> {
    // pest does not export the token and attempt types: read them through Display and Debug
    // (a token displays as its text; an attempt debugs as `Rule(name)` or `Token`).
    let att = e.parse_attempts()?;
    let tokens: Vec<String> = att
        .expected_tokens()
        .iter()
        .map(|t| t.to_string().to_ascii_lowercase())
        .collect();
    let has = |t: &str| tokens.iter().any(|x| x == t);
    let deepest: Vec<String> = att
        .call_stacks()
        .iter()
        .map(|c| format!("{:?}", c.deepest))
        .collect();
    let at = |r: Rule| deepest.contains(&format!("Rule({r:?})"));
    let mut out: Vec<String> = vec![];
    let value_start = has("[") || has("\"");
    if at(Rule::model_name) {
        out.push(if has("(") {
            "`(`".into()
        } else {
            "a model name".into()
        });
    } else if at(Rule::parameter_name) && at(Rule::value) {
        out.push("an argument".into());
    } else if at(Rule::value) || value_start {
        out.push("a value".into());
    } else if at(Rule::number) && !has(",") && !has(")") && !has("]") && !has("}") {
        out.push("digits".into());
    }
    let opens_value = !out.is_empty();
    for t in ["(", ",", ")", "]", "}", "="] {
        if has(t) && !(t == "(" && opens_value) {
            out.push(format!("`{t}`"));
        }
    }
    if out.is_empty() && at(Rule::bsdf) {
        out.push("end of input".into());
    }
    Some((att.max_position, out))
}

/// The "expected ..." list from the rules pest reports (when detailed attempts are missing).
fn expected_rules(e: &pest::error::Error<Rule>) -> Vec<String> {
    match &e.variant {
        pest::error::ErrorVariant::ParsingError { positives, .. } => {
            let mut names: Vec<String> = positives
                .iter()
                .filter(|r| !matches!(r, Rule::WHITESPACE | Rule::COMMENT))
                .map(|r| rule_name(r).to_string())
                .collect();
            names.dedup();
            names
        }
        pest::error::ErrorVariant::CustomError { message } => vec![message.clone()],
    }
}

fn span_of(p: &Pair<Rule>) -> Span {
    let s = p.as_span();
    Span::new(s.start(), s.end())
}

fn convert_model(src: &str, p: Pair<Rule>) -> Result<ModelExpr, ImportError> {
    let span = span_of(&p);
    let mut inner = p.into_inner();
    let name = inner.next().expect("model name");
    let mut args = vec![];
    if let Some(arguments) = inner.next() {
        for a in arguments.into_inner() {
            let a = a.into_inner().next().expect("argument");
            args.push(match a.as_rule() {
                Rule::named_argument => {
                    let mut it = a.into_inner();
                    let n = it.next().expect("name");
                    let v = convert_value(src, it.next().expect("value"))?;
                    Arg {
                        name: Some((n.as_str().to_string(), span_of(&n))),
                        value: v,
                    }
                }
                _ => Arg {
                    name: None,
                    value: convert_value(src, a)?,
                },
            });
        }
    }
    Ok(ModelExpr {
        name: name.as_str().to_string(),
        name_span: span_of(&name),
        args,
        span,
    })
}

fn convert_value(src: &str, p: Pair<Rule>) -> Result<Expr, ImportError> {
    let p = if p.as_rule() == Rule::value {
        p.into_inner().next().expect("value")
    } else {
        p
    };
    let span = span_of(&p);
    Ok(match p.as_rule() {
        Rule::number => {
            let text = p.as_str();
            let v: f64 = text.parse().map_err(|_| {
                ImportError::from(Diagnostic::new(
                    format!("invalid number `{}`", crate::text::quote(text)),
                    src,
                    Some(span),
                ))
            })?;
            if !v.is_finite() {
                return Err(Diagnostic::new(
                    format!("number `{}` is not finite", crate::text::quote(text)),
                    src,
                    Some(span),
                )
                .with_help("parameters must be finite numbers")
                .into());
            }
            Expr::Number(v, span)
        }
        Rule::vector => {
            let items = p
                .into_inner()
                .map(|v| convert_value(src, v))
                .collect::<Result<Vec<_>, _>>()?;
            Expr::Vector(items, span)
        }
        Rule::string => {
            let body = p.into_inner().next().map_or("", |b| b.as_str());
            Expr::Text(body.to_string(), span)
        }
        Rule::bare_text => Expr::Text(p.as_str().to_string(), span),
        Rule::model => Expr::Model(convert_model(src, p)?),
        r => unreachable!("unexpected rule {r:?}"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_nested_models_vectors_comments_and_trailing_commas() {
        let src = "Aggregate(\n  Lambertian(albedo = [0.1, 0.2, 3e-1]), # diffuse\n  GGX(0.5, roughness = .2,),\n)";
        let m = parse(src).unwrap();
        assert_eq!(m.name, "Aggregate");
        assert_eq!(m.args.len(), 2);
        let Expr::Model(l) = &m.args[0].value else {
            panic!()
        };
        assert_eq!(l.args[0].name.as_ref().unwrap().0, "albedo");
        let Expr::Vector(items, span) = &l.args[0].value else {
            panic!()
        };
        assert_eq!(&src[span.start..span.end], "[0.1, 0.2, 3e-1]");
        let nums: Vec<f64> = items
            .iter()
            .map(|e| {
                if let Expr::Number(v, _) = e {
                    *v
                } else {
                    f64::NAN
                }
            })
            .collect();
        assert_eq!(nums, [0.1, 0.2, 0.3]);
        let Expr::Model(g) = &m.args[1].value else {
            panic!()
        };
        assert!(g.args[0].name.is_none());
        let Expr::Number(v, span) = &g.args[1].value else {
            panic!()
        };
        assert_eq!((*v, &src[span.start..span.end]), (0.2, ".2"));
    }

    #[test]
    fn syntax_errors_name_what_was_expected() {
        let e = parse("GGX(roughness = )").unwrap_err().to_string();
        assert!(e.contains("expected a value"), "{e}");
        assert!(e.contains("1:17"), "{e}");
        let e = parse("GGX(roughness = 1e999)").unwrap_err().to_string();
        assert!(e.contains("not finite"), "{e}");
        assert!(parse("GGX(nan)").is_err());
    }
}
