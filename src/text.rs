//! User text inside messages: invisible characters escaped, long text shortened.
//!
//! Every message that quotes what a user wrote goes through [`quote`] (one name, token or
//! value) or, for a source excerpt under a caret, [`excerpt`]; [`sanitize`] is the last
//! guard on every line bbm prints to stderr. So a NUL, a byte-order mark or a zero-width
//! space shows as `\u{feff}` instead of nothing, and a 10 MB description or a
//! 100,000-character name costs a line, not megabytes.

use std::borrow::Cow;

/// Characters shown of a quoted piece of user text.
pub const QUOTE_CHARS: usize = 60;

/// Characters shown of a source line around an error (before and after the culprit).
pub const EXCERPT_CHARS: usize = 100;

/// Longest line [`sanitize`] lets through.
pub const MAX_LINE_CHARS: usize = 2000;

/// Whether a character cannot be seen (or is easily mistaken) when printed: control
/// characters, format characters such as zero-width spaces, bidirectional overrides and the
/// byte-order mark, and every blank other than the ASCII space.
pub fn is_invisible(c: char) -> bool {
    c.is_control()
        || (c.is_whitespace() && c != ' ')
        || matches!(c,
            '\u{00AD}' | '\u{034F}' | '\u{061C}' | '\u{115F}' | '\u{1160}' | '\u{17B4}'
            | '\u{17B5}' | '\u{180B}'..='\u{180F}' | '\u{200B}'..='\u{200F}'
            | '\u{202A}'..='\u{202E}' | '\u{2060}'..='\u{206F}' | '\u{3164}'
            | '\u{FE00}'..='\u{FE0F}' | '\u{FEFF}' | '\u{FFA0}' | '\u{FFF0}'..='\u{FFFB}'
            | '\u{E0000}'..='\u{E0FFF}')
}

/// How an invisible character is written: `\0`, `\t`, `\n`, `\r` or `\u{hex}`.
pub fn escape_char(c: char) -> String {
    match c {
        '\0' => "\\0".into(),
        '\t' => "\\t".into(),
        '\n' => "\\n".into(),
        '\r' => "\\r".into(),
        c => format!("\\u{{{:x}}}", c as u32),
    }
}

/// `s` with every invisible character escaped ([`escape_char`]).
pub fn escape_invisible(s: &str) -> Cow<'_, str> {
    if !s.chars().any(is_invisible) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if is_invisible(c) {
            out.push_str(&escape_char(c));
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// A piece of user text for a message (to be put between backticks): invisible characters
/// escaped and, beyond [`QUOTE_CHARS`] characters, shortened to its start with the length
/// said (`GGGG… (100000 characters)`).
pub fn quote(s: &str) -> String {
    let n = s.chars().count();
    if n <= QUOTE_CHARS {
        return escape_invisible(s).into_owned();
    }
    let head: String = s.chars().take(QUOTE_CHARS - 12).collect();
    format!("{}… ({n} characters)", escape_invisible(&head))
}

/// A source line for display under a caret: the line (invisible characters escaped, tabs
/// shown as one space so that columns stay put), cut to a window of about
/// [`EXCERPT_CHARS`] characters on each side of the culprit, which covers the characters
/// `start..end` of the line. Returns the text, the caret's column in it (0-based, in
/// characters) and the caret's width (at least 1).
pub fn excerpt(line: &str, start: usize, end: usize) -> (String, usize, usize) {
    // Display form of every character of the line.
    let shown: Vec<Cow<'_, str>> = line
        .chars()
        .map(|c| match c {
            '\t' => Cow::Borrowed(" "),
            c if is_invisible(c) => Cow::Owned(escape_char(c)),
            c => Cow::Owned(c.to_string()),
        })
        .collect();
    let n = shown.len();
    let start = start.min(n);
    let end = end.clamp(start, n);
    // The window: the culprit's start and up to EXCERPT_CHARS either side of it.
    let from = start.saturating_sub(EXCERPT_CHARS);
    let to = n.min(start.max(end.min(start + EXCERPT_CHARS)) + EXCERPT_CHARS);
    let width = |r: std::ops::Range<usize>| -> usize {
        shown[r].iter().map(|s| s.chars().count()).sum::<usize>()
    };
    let mut text = String::new();
    let mut col = 0;
    if from > 0 {
        text.push('…');
        col += 1;
    }
    for s in &shown[from..to] {
        text.push_str(s);
    }
    if to < n {
        text.push('…');
    }
    col += width(from..start);
    let caret = width(start..end.min(to)).max(1);
    (text, col, caret)
}

/// A message made safe to print: in every line, invisible characters other than tabs are
/// escaped, and a line longer than [`MAX_LINE_CHARS`] is cut with its length said.
pub fn sanitize(message: &str) -> Cow<'_, str> {
    let clean =
        |l: &str| !l.chars().any(|c| c != '\t' && is_invisible(c)) && l.len() <= MAX_LINE_CHARS;
    if message.split('\n').all(clean) {
        return Cow::Borrowed(message);
    }
    let lines: Vec<String> = message
        .split('\n')
        .map(|l| {
            let escaped: String = l
                .chars()
                .map(|c| {
                    if c != '\t' && is_invisible(c) {
                        escape_char(c)
                    } else {
                        c.to_string()
                    }
                })
                .collect();
            let n = escaped.chars().count();
            if n <= MAX_LINE_CHARS {
                escaped
            } else {
                let head: String = escaped.chars().take(MAX_LINE_CHARS - 40).collect();
                format!("{head}… ({} more characters)", n - (MAX_LINE_CHARS - 40))
            }
        })
        .collect();
    Cow::Owned(lines.join("\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invisible_characters_are_escaped() {
        assert_eq!(escape_invisible("GGX()"), "GGX()");
        assert_eq!(
            escape_invisible("a\u{0}b\u{feff}c\u{200b}d\u{1}e\u{a0}"),
            "a\\0b\\u{feff}c\\u{200b}d\\u{1}e\\u{a0}"
        );
        assert_eq!(quote("x\ny"), "x\\ny");
        // visible non-ASCII stays as it is
        assert_eq!(quote("αβ é"), "αβ é");
    }

    #[test]
    fn long_text_is_shortened_with_its_length() {
        let long = "G".repeat(100_000);
        let q = quote(&long);
        assert!(q.chars().count() < 80, "{q}");
        assert!(q.ends_with("… (100000 characters)"), "{q}");
        assert_eq!(quote(&"a".repeat(QUOTE_CHARS)), "a".repeat(QUOTE_CHARS));
    }

    #[test]
    fn an_excerpt_is_a_window_around_the_culprit() {
        // short lines are shown whole
        assert_eq!(excerpt("GGX(x = 1)", 4, 5), ("GGX(x = 1)".into(), 4, 1));
        // a long line is cut on both sides and the caret still points at the culprit
        let line = format!("{}X{}", "a".repeat(5000), "b".repeat(5000));
        let (text, col, width) = excerpt(&line, 5000, 5001);
        assert!(
            text.chars().count() <= 2 * EXCERPT_CHARS + 3,
            "{}",
            text.len()
        );
        assert!(text.starts_with('…') && text.ends_with('…'));
        assert_eq!(text.chars().nth(col), Some('X'));
        assert_eq!(width, 1);
        // an escaped character widens the line, and the caret follows
        let (text, col, width) = excerpt("a\u{feff}b", 2, 3);
        assert_eq!(text, "a\\u{feff}b");
        assert_eq!((col, width), (9, 1));
        let (_, col, width) = excerpt("a\u{feff}b", 1, 2);
        assert_eq!((col, width), (1, 8));
        // a culprit spanning megabytes gets a caret as wide as the window
        let (text, col, width) = excerpt(&"c".repeat(1_000_000), 0, 1_000_000);
        assert_eq!(col, 0);
        assert!(width <= text.chars().count() && width >= EXCERPT_CHARS);
    }

    #[test]
    fn sanitize_bounds_every_line() {
        assert!(matches!(sanitize("error: x\n  ok"), Cow::Borrowed(_)));
        let message = format!("error: `{}`\nhelp: \u{0}", "z".repeat(10_000));
        let s = sanitize(&message);
        let lines: Vec<&str> = s.lines().collect();
        assert!(
            lines[0].chars().count() <= MAX_LINE_CHARS,
            "{}",
            lines[0].len()
        );
        assert!(lines[0].contains("more characters"));
        assert_eq!(lines[1], "help: \\0");
    }
}
