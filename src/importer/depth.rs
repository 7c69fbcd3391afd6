//! The nesting limit of BSDF descriptions, checked before parsing.
//!
//! Parsing, building, printing and evaluating a description all recurse once per level of
//! nesting, so a description nested thousands deep would overflow a stack somewhere. Both
//! syntaxes are scanned for their brackets first (skipping strings and comments) and a
//! description nested deeper than [`MAX_NESTING`] is refused with a caret at the first
//! bracket too deep.

use super::error::{Diagnostic, ImportError, Span};

/// Deepest nesting of brackets in a BSDF description: models in models, lists in lists (the
/// string syntax's `()`, `[]` and `{}`; JSON's objects and arrays). Composite models are
/// built, printed and evaluated recursively; this keeps the recursion far from the end of
/// any thread's stack.
pub const MAX_NESTING: usize = 100;

/// Which syntax a text is in (what a string and a comment look like).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Syntax {
    /// BBM's strings: `"..."` and `'...'` end at the line's end at the latest, `#` comments.
    Bsdf,
    /// JSON: `"..."` with backslash escapes.
    Json,
}

/// Refuse a text whose brackets (`(`, `[`, `{`) nest deeper than [`MAX_NESTING`].
pub fn check_nesting(src: &str, syntax: Syntax) -> Result<(), ImportError> {
    let bytes = src.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        match (bytes[i], syntax) {
            (b'(' | b'[' | b'{', _) => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(too_deep(src, i));
                }
            }
            (b')' | b']' | b'}', _) => depth = depth.saturating_sub(1),
            (b'#', Syntax::Bsdf) => i = end_of_line(bytes, i),
            (q @ (b'"' | b'\''), Syntax::Bsdf) => i = end_of_bsdf_string(bytes, i, q),
            (b'"', Syntax::Json) => i = end_of_json_string(bytes, i),
            _ => {}
        }
        i += 1;
    }
    Ok(())
}

/// The index of the line end at or after `i` (or the text's last byte).
fn end_of_line(b: &[u8], i: usize) -> usize {
    b[i..]
        .iter()
        .position(|&c| c == b'\n' || c == b'\r')
        .map_or(b.len(), |p| i + p)
}

/// The closing quote of a BBM string opened at `i` (strings end at a line's end).
fn end_of_bsdf_string(b: &[u8], i: usize, quote: u8) -> usize {
    b[i + 1..]
        .iter()
        .position(|&c| c == quote || c == b'\n')
        .map_or(b.len(), |p| i + 1 + p)
}

/// The closing quote of a JSON string opened at `i`.
fn end_of_json_string(b: &[u8], i: usize) -> usize {
    let mut j = i + 1;
    while j < b.len() {
        match b[j] {
            b'\\' => j += 2,
            b'"' => return j,
            _ => j += 1,
        }
    }
    b.len()
}

fn too_deep(src: &str, at: usize) -> ImportError {
    Diagnostic::new(
        format!("the description nests more than {MAX_NESTING} levels deep"),
        src,
        Some(Span::new(at, at + 1)),
    )
    .with_help(format!(
        "models within models and lists within lists may nest at most {MAX_NESTING} levels \
         (brackets and braces count alike)"
    ))
    .with_help("for a sum of many models, list them in one Aggregate(...) instead of nesting")
    .into()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nested(open: &str, inner: &str, close: &str, n: usize) -> String {
        format!("{}{inner}{}", open.repeat(n), close.repeat(n))
    }

    #[test]
    fn the_limit_is_exact() {
        let ok = nested("Aggregate(", "Lambertian()", ")", MAX_NESTING - 1);
        check_nesting(&ok, Syntax::Bsdf).unwrap();
        let deep = nested("Aggregate(", "Lambertian()", ")", MAX_NESTING);
        let e = check_nesting(&deep, Syntax::Bsdf).unwrap_err();
        let span = e.0.span.unwrap();
        assert_eq!(
            span.start,
            deep.rfind("Lambertian(").unwrap() + "Lambertian".len()
        );
        assert!(e.to_string().contains("more than 100 levels"), "{e}");
    }

    #[test]
    fn brackets_in_strings_and_comments_do_not_count() {
        let deep_text = format!("Merl(\"{}\") # {}\n", "(".repeat(500), "[".repeat(500));
        check_nesting(&deep_text, Syntax::Bsdf).unwrap();
        let json = format!(r#"{{"model": "Merl", "file": "\"{}"}}"#, "[".repeat(500));
        check_nesting(&json, Syntax::Json).unwrap();
        // an unterminated string ends at the line's end in the string syntax
        let open = format!("GGX('x\n{})", "[".repeat(MAX_NESTING + 1));
        assert!(check_nesting(&open, Syntax::Bsdf).is_err());
    }

    #[test]
    fn every_kind_of_bracket_counts() {
        let lists = nested("[", "1", "]", MAX_NESTING + 1);
        assert!(check_nesting(&format!("GGX({lists})"), Syntax::Bsdf).is_err());
        let json = nested("[", "1", "]", 5000);
        assert!(check_nesting(&json, Syntax::Json).is_err());
        let objects = nested(r#"{"a": "#, "1", "}", MAX_NESTING + 1);
        assert!(check_nesting(&objects, Syntax::Json).is_err());
    }
}
