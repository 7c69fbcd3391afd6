//! Import errors and warnings, rendered rustc-style with a caret under the culprit.

use std::fmt;
use std::sync::Arc;

/// A byte range in the source text.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Span {
        Span { start, end }
    }
}

/// A diagnostic about a BSDF description: message, location in the source and help lines.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    pub message: String,
    /// The full source text (for the excerpt), shared by the diagnostics of one text.
    pub source: Arc<str>,
    /// Where the source came from (a file name), if not the command line.
    pub origin: Option<String>,
    pub span: Option<Span>,
    /// Extra lines printed as `= help: ...`.
    pub help: Vec<String>,
}

impl Diagnostic {
    pub fn new(
        message: impl Into<String>,
        source: impl Into<Arc<str>>,
        span: Option<Span>,
    ) -> Self {
        Diagnostic {
            message: message.into(),
            source: source.into(),
            origin: None,
            span,
            help: vec![],
        }
    }
    pub fn with_help(mut self, h: impl Into<String>) -> Self {
        self.help.push(h.into());
        self
    }
    /// For a syntax error: a help line naming the first invisible character of the source
    /// (other than blanks the syntax allows), which is the likely culprit.
    pub fn with_invisible_hint(self) -> Self {
        let allowed = |c: char| matches!(c, ' ' | '\t' | '\r' | '\n' | '\u{0B}' | '\u{0C}');
        let found = self
            .source
            .char_indices()
            .find(|&(_, c)| crate::text::is_invisible(c) && !allowed(c));
        match found {
            Some((at, c)) => {
                let (line, col) = self.line_col(at);
                let h = format!(
                    "the text holds an invisible character, `{}` at {line}:{col}; delete it",
                    crate::text::escape_char(c)
                );
                self.with_help(h)
            }
            None => self,
        }
    }
    pub fn with_origin(mut self, o: impl Into<String>) -> Self {
        self.origin = Some(o.into());
        self
    }

    /// 1-based (line, column) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = floor_boundary(&self.source, offset.min(self.source.len()));
        let before = &self.source[..offset];
        let line = before.matches('\n').count() + 1;
        let col = before
            .rsplit('\n')
            .next()
            .map(|s| s.chars().count())
            .unwrap_or(0)
            + 1;
        (line, col)
    }

    /// The line of a byte offset: its text (without the line break) and where it starts.
    fn line_at(&self, offset: usize) -> (&str, usize) {
        let src = &*self.source;
        let offset = floor_boundary(src, offset.min(src.len()));
        let start = src[..offset].rfind('\n').map_or(0, |p| p + 1);
        let end = src[start..].find('\n').map_or(src.len(), |p| start + p);
        (src[start..end].trim_end_matches('\r'), start)
    }

    fn render(&self, f: &mut fmt::Formatter<'_>, level: &str) -> fmt::Result {
        writeln!(f, "{level}: {}", self.message)?;
        let gutter = self
            .span
            .map_or(1, |s| self.line_col(s.start).0.to_string().len());
        let pad = " ".repeat(gutter);
        if let Some(span) = self.span {
            let (line, col) = self.line_col(span.start);
            match &self.origin {
                Some(o) => writeln!(f, "{pad}--> {o}:{line}:{col}")?,
                None => writeln!(f, "{pad}--> {line}:{col}")?,
            }
            // A window of the line around the culprit, invisible characters escaped.
            let (text, line_start) = self.line_at(span.start);
            let chars_to = |offset: usize| {
                let o = floor_boundary(text, offset.saturating_sub(line_start).min(text.len()));
                text[..o].chars().count()
            };
            let (shown, caret_col, width) = crate::text::excerpt(
                text,
                chars_to(span.start),
                chars_to(span.end.max(span.start)),
            );
            writeln!(f, "{pad} |")?;
            writeln!(f, "{line} | {shown}")?;
            writeln!(f, "{pad} | {}{}", " ".repeat(caret_col), "^".repeat(width))?;
        }
        for h in &self.help {
            writeln!(f, "{pad} = help: {h}")?;
        }
        Ok(())
    }
}

/// The largest char boundary of `s` at or before `i`.
fn floor_boundary(s: &str, mut i: usize) -> usize {
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// A BSDF description that cannot be imported.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct ImportError(pub Box<Diagnostic>);

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.render(f, "error")
    }
}

impl From<Diagnostic> for ImportError {
    fn from(d: Diagnostic) -> Self {
        ImportError(Box::new(d))
    }
}

/// A non-fatal remark (e.g. a value outside its bounds), rendered like an error.
#[derive(Clone, Debug, PartialEq)]
pub struct Warning(pub Diagnostic);

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.render(f, "warning")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_a_caret_under_the_span() {
        let src = "Aggregate(\n  GGX(roughnes = 0.2))";
        let d = Diagnostic::new("unknown parameter `roughnes`", src, Some(Span::new(17, 25)))
            .with_help("valid parameters: albedo, roughness, eta");
        let s = ImportError::from(d).to_string();
        let expected = "error: unknown parameter `roughnes`\n --> 2:7\n  |\n2 |   GGX(roughnes = 0.2))\n  |       ^^^^^^^^\n  = help: valid parameters: albedo, roughness, eta\n";
        assert_eq!(s, expected);
    }

    #[test]
    fn a_huge_line_is_shown_as_a_window_with_invisible_characters_escaped() {
        let src = format!("GGX({}\u{feff}oops = 1)", "x".repeat(10_000_000));
        let at = src.find('\u{feff}').unwrap();
        let d = Diagnostic::new(
            "unknown parameter",
            src.as_str(),
            Some(Span::new(at, at + 7)),
        );
        let s = ImportError::from(d).to_string();
        assert!(s.len() < 600, "{} bytes", s.len());
        let lines: Vec<&str> = s.lines().collect();
        let text = lines[3].split_once("| ").unwrap().1;
        let carets = lines[4].split_once("| ").unwrap().1;
        let col = carets.find('^').unwrap(); // spaces: bytes are characters
        let from: String = text.chars().skip(col).collect();
        assert!(from.starts_with("\\u{feff}oops"), "{text}\n{carets}");
        assert_eq!(carets.trim().len(), "\\u{feff}oops".len());
    }
}
