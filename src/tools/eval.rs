//! `bbm eval BSDF`: evaluate a model on direction pairs.
//!
//! Input (stdin): one pair per line, `ix iy iz ox oy oz` (whitespace separated, local frame).
//! The directions are used as given, as BBM's models take them, so they must be unit vectors:
//! a direction whose length is off 1 by more than [`UNIT_TOLERANCE`] (a zero vector, say) is
//! an error naming its line, not a value (the policy the Python methods share,
//! [`crate::query`]). Blank lines and lines starting with `#` are
//! skipped; text after a `#` is a comment. A line is UTF-8 text of at most
//! [`crate::limits::MAX_INPUT_LINE`] bytes. Output (stdout): one line per pair,
//! `eval_r eval_g eval_b pdf refl_r refl_g refl_b` with refl = reflectance(out), for the
//! chosen unit and component, every number in the shortest form that parses back to the same
//! f64.

use crate::bsdf::{Bsdf, Component, TransportMode};
use crate::error::{Error, Result};
use crate::grad::Differentiable;
use crate::math::DVec3;
use crate::stream::{EVAL_UNIT_LINES, EVAL_UNIT_PAIRS};
use crate::tools::Context;
use std::io::{BufRead, Write};

/// A validated `eval` run.
#[derive(Clone, Debug)]
pub struct EvalConfig {
    pub bsdf: String,
    pub unit: TransportMode,
    pub component: Component,
    /// Also print the exact derivatives of eval and pdf ([`crate::grad`]).
    pub grad: bool,
}

/// The header comment of `eval --grad`: the name of every column.
pub fn grad_header(d: &Differentiable) -> String {
    let mut cols: Vec<String> = BASE_COLUMNS.iter().map(|c| c.to_string()).collect();
    for input in d.inputs() {
        for of in ["eval_r", "eval_g", "eval_b", "pdf"] {
            cols.push(format!("d({of})/d({input})"));
        }
    }
    format!("# columns: {}", cols.join(" "))
}

/// The columns every output line starts with.
const BASE_COLUMNS: [&str; 7] = [
    "eval_r", "eval_g", "eval_b", "pdf", "refl_r", "refl_g", "refl_b",
];

/// Format an f64 in the shortest form that round-trips (plain decimal for moderate
/// magnitudes, exponent form otherwise).
pub fn format_f64(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-5..1e16).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// How far from 1 the length of an input direction may be (hand-typed `0.707 0 0.707` is
/// within it): the shared policy's ([`crate::query`]).
pub use crate::query::UNIT_TOLERANCE;

/// A direction of line `number` checked by the shared policy ([`crate::query`]).
fn unit_direction(v: DVec3, which: &str, number: usize) -> Result<DVec3> {
    match crate::query::direction_problem(v) {
        None => Ok(crate::query::flushed(v)),
        Some(p) => Err(Error::Input(format!(
            "input line {number}: the {which} direction {p}; \
             bbm eval uses directions as given, so give unit vectors"
        ))),
    }
}

/// Parse one input line: `None` for a blank or comment line.
pub fn parse_line(line: &str, number: usize) -> Result<Option<(DVec3, DVec3)>> {
    let text = line.split('#').next().unwrap_or("").trim();
    if text.is_empty() {
        return Ok(None);
    }
    let mut v = [0.0f64; 6];
    let mut n = 0;
    for tok in text.split_whitespace() {
        if n == 6 {
            n += 1;
            break;
        }
        let shown = || crate::text::quote(tok);
        let x: f64 = tok.parse().map_err(|_| {
            Error::Input(format!(
                "input line {number}: `{}` is not a number (expected `ix iy iz ox oy oz`)",
                shown()
            ))
        })?;
        if !x.is_finite() {
            return Err(Error::Input(format!(
                "input line {number}: `{}` is not a finite number",
                shown()
            )));
        }
        v[n] = x;
        n += 1;
    }
    if n != 6 {
        let found = text.split_whitespace().count();
        return Err(Error::Input(format!(
            "input line {number}: expected 6 numbers `ix iy iz ox oy oz`, found {found}: `{}`",
            crate::text::quote(text)
        )));
    }
    let wi = unit_direction(DVec3::new(v[0], v[1], v[2]), "in", number)?;
    let wo = unit_direction(DVec3::new(v[3], v[4], v[5]), "out", number)?;
    Ok(Some((wi, wo)))
}

/// The lines of an input, each UTF-8 text of at most `max` bytes (without its `\n` or
/// `\r\n`); a longer line or one that is not UTF-8 is an error naming its line number,
/// found without reading the rest of that line. The first error ends the lines.
pub struct BoundedLines<R> {
    input: R,
    max: usize,
    number: usize,
    done: bool,
}

impl<R: BufRead> BoundedLines<R> {
    pub fn new(input: R, max: usize) -> Self {
        BoundedLines {
            input,
            max,
            number: 0,
            done: false,
        }
    }

    fn read_line(&mut self) -> Result<Option<String>> {
        // Up to `max` bytes of text and a `\r` before the `\n`.
        let mut line = Vec::new();
        let mut ended = false;
        loop {
            let buf = self.input.fill_buf().map_err(|e| Error::io("stdin", e))?;
            if buf.is_empty() {
                break;
            }
            let newline = buf.iter().position(|&b| b == b'\n');
            let take = newline.unwrap_or(buf.len());
            let room = (self.max + 1).saturating_sub(line.len());
            let truncated = take > room;
            line.extend_from_slice(&buf[..take.min(room)]);
            self.input
                .consume(take.min(room) + usize::from(newline.is_some() && !truncated));
            ended = newline.is_some() && !truncated;
            if truncated || ended {
                break;
            }
        }
        if !ended && line.is_empty() {
            return Ok(None);
        }
        if ended && line.ends_with(b"\r") {
            line.pop();
        }
        if line.len() > self.max {
            return Err(Error::Input(format!(
                "input line {}: longer than {} bytes (a line is one pair `ix iy iz ox oy oz`)",
                self.number, self.max
            )));
        }
        String::from_utf8(line).map(Some).map_err(|e| {
            Error::Input(format!(
                "input line {}: not UTF-8 text (invalid byte at column {})",
                self.number,
                e.utf8_error().valid_up_to() + 1
            ))
        })
    }
}

impl<R: BufRead> Iterator for BoundedLines<R> {
    type Item = Result<String>;
    fn next(&mut self) -> Option<Result<String>> {
        if self.done {
            return None;
        }
        self.number += 1;
        let r = self.read_line().transpose();
        self.done = !matches!(r, Some(Ok(_)));
        r
    }
}

/// The output line for one pair.
pub fn eval_line(
    bsdf: &dyn Bsdf,
    wi: DVec3,
    wo: DVec3,
    unit: TransportMode,
    c: Component,
) -> String {
    let e = bsdf.eval(wi, wo, c, unit);
    let p = bsdf.pdf(wi, wo, c, unit);
    let r = bsdf.reflectance(wo, c, unit);
    let nums = [e.0[0], e.0[1], e.0[2], p, r.0[0], r.0[1], r.0[2]];
    nums.map(format_f64).join(" ")
}

/// The output lines of a batch of pairs: one `eval_batch`, `pdf_batch` and
/// `reflectance_batch` call each.
pub fn eval_lines(
    bsdf: &dyn Bsdf,
    pairs: &[(DVec3, DVec3)],
    unit: TransportMode,
    c: Component,
) -> Vec<String> {
    let wi: Vec<DVec3> = pairs.iter().map(|p| p.0).collect();
    let wo: Vec<DVec3> = pairs.iter().map(|p| p.1).collect();
    let mut e = vec![crate::Spectrum::ZERO; pairs.len()];
    let mut p = vec![0.0; pairs.len()];
    let mut r = vec![crate::Spectrum::ZERO; pairs.len()];
    bsdf.eval_batch(&wi, &wo, c, unit, &mut e);
    bsdf.pdf_batch(&wi, &wo, c, unit, &mut p);
    bsdf.reflectance_batch(&wo, c, unit, &mut r);
    (0..pairs.len())
        .map(|k| {
            let (e, r) = (e[k].0, r[k].0);
            [e[0], e[1], e[2], p[k], r[0], r[1], r[2]]
                .map(format_f64)
                .join(" ")
        })
        .collect()
}

/// [`eval_lines`] followed on each line by the derivatives of eval (r, g, b) and pdf with
/// respect to every input of `d`, in the order of [`grad_header`].
pub fn grad_lines(
    d: &Differentiable,
    bsdf: &dyn Bsdf,
    pairs: &[(DVec3, DVec3)],
    unit: TransportMode,
    c: Component,
) -> Result<Vec<String>> {
    let wi: Vec<DVec3> = pairs.iter().map(|p| p.0).collect();
    let wo: Vec<DVec3> = pairs.iter().map(|p| p.1).collect();
    let (n, m) = (pairs.len(), d.inputs().len());
    let (mut e, mut de) = (vec![crate::Spectrum::ZERO; n], vec![[0.0; 3]; n * m]);
    let (mut p, mut dp) = (vec![0.0; n], vec![0.0; n * m]);
    let grad_err = |e: crate::grad::GradError| Error::Input(e.to_string());
    d.eval(&wi, &wo, c, unit, &mut e, &mut de)
        .map_err(grad_err)?;
    d.pdf(&wi, &wo, c, unit, &mut p, &mut dp)
        .map_err(grad_err)?;
    let base = eval_lines(bsdf, pairs, unit, c);
    Ok(base
        .into_iter()
        .enumerate()
        .map(|(k, line)| {
            let rows = (0..m).map(|j| {
                let [r, g, b] = de[k * m + j];
                [r, g, b, dp[k * m + j]].map(format_f64).join(" ")
            });
            std::iter::once(line)
                .chain(rows)
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect())
}

/// Evaluate every line of `input`, writing results to `out` in input order. Stops at the
/// first malformed line (the lines before it are printed, nothing after).
pub fn eval_stream(
    bsdf: &dyn Bsdf,
    grad: Option<&Differentiable>,
    unit: TransportMode,
    component: Component,
    input: impl BufRead,
    out: &mut dyn Write,
) -> Result<()> {
    use rayon::prelude::*;
    let werr = crate::console::output_error;
    let mut lines = BoundedLines::new(input, crate::limits::MAX_INPUT_LINE);
    if let Some(d) = grad {
        writeln!(out, "{}", grad_header(d)).map_err(werr)?;
    }
    let mut first = 1;
    loop {
        // A line that cannot be read ends the input after the lines before it.
        let mut chunk = Vec::with_capacity(EVAL_UNIT_LINES);
        let mut unreadable = None;
        for line in lines.by_ref().take(EVAL_UNIT_LINES) {
            match line {
                Ok(l) => chunk.push(l),
                Err(e) => unreadable = Some(e),
            }
        }
        if chunk.is_empty() && unreadable.is_none() {
            break;
        }
        let parsed: Vec<Result<Option<(DVec3, DVec3)>>> = chunk
            .par_iter()
            .enumerate()
            .map(|(i, line)| parse_line(line, first + i))
            .collect();
        // The pairs before the first malformed line, evaluated in batches.
        let mut pairs = vec![];
        let mut error = None;
        for r in parsed {
            match r {
                Ok(Some(p)) => pairs.push(p),
                Ok(None) => {}
                Err(e) => {
                    error = Some(e);
                    break;
                }
            }
        }
        let text: Vec<Vec<String>> = pairs
            .par_chunks(EVAL_UNIT_PAIRS)
            .map(|b| match grad {
                Some(d) => grad_lines(d, bsdf, b, unit, component),
                None => Ok(eval_lines(bsdf, b, unit, component)),
            })
            .collect::<Result<_>>()?;
        for t in text.iter().flatten() {
            writeln!(out, "{t}").map_err(werr)?;
        }
        if let Some(e) = error.or(unreadable) {
            return Err(e);
        }
        first += chunk.len();
    }
    out.flush().map_err(werr)
}

/// Run `eval` on stdin and stdout.
pub fn run(cfg: &EvalConfig, ctx: &Context) -> Result<()> {
    let imported = ctx.load_bsdf(&cfg.bsdf)?;
    let bsdf = imported.bsdf.as_ref();
    let grad = match cfg.grad {
        true => Some(Differentiable::new(bsdf).map_err(|e| Error::Input(e.to_string()))?),
        false => None,
    };
    let stdin = std::io::stdin();
    let mut out = crate::console::Stdout::new();
    let r = eval_stream(
        bsdf,
        grad.as_ref(),
        cfg.unit,
        cfg.component,
        stdin.lock(),
        &mut out,
    );
    match r {
        // The reader went away (`bbm eval ... | head`): not an error.
        Err(e) if crate::console::is_closed_pipe(&e) => Ok(()),
        r => r.and_then(|_| out.finish()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for v in [
            0.0,
            1.0,
            0.1,
            1.0 / 3.0,
            1e-300,
            -2.5e-7,
            123456.789,
            1e20,
            f64::MIN_POSITIVE,
        ] {
            let s = format_f64(v);
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        assert_eq!(format_f64(0.25), "0.25");
        assert_eq!(format_f64(1e-300), "1e-300");
    }

    #[test]
    fn lines_and_errors() {
        assert_eq!(parse_line("  ", 1).unwrap(), None);
        assert_eq!(parse_line("# comment", 1).unwrap(), None);
        let (i, o) = parse_line("0 0 1  0.6 0 0.8 # x", 1).unwrap().unwrap();
        assert_eq!((i, o), (DVec3::Z, DVec3::new(0.6, 0.0, 0.8)));
        let e = parse_line("0 0 1 0 0", 7).unwrap_err().to_string();
        assert!(e.contains("line 7") && e.contains("found 5"), "{e}");
        let e = parse_line("0 0 1 0 0 1 2", 3).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("found 7"), "{e}");
        let e = parse_line("0 0 x 0 0 1", 4).unwrap_err().to_string();
        assert!(e.contains("line 4") && e.contains("`x`"), "{e}");
        let e = parse_line("0 0 inf 0 0 1", 5).unwrap_err().to_string();
        assert!(e.contains("line 5") && e.contains("finite"), "{e}");
    }

    #[test]
    fn directions_must_be_unit_vectors() {
        let e = parse_line("0 0 0 0 0 1", 3).unwrap_err().to_string();
        assert!(
            e.contains("line 3") && e.contains("in direction") && e.contains("zero"),
            "{e}"
        );
        let e = parse_line("0 0 1 0 2 0", 4).unwrap_err().to_string();
        assert!(
            e.contains("out direction") && e.contains("normalised it is [0, 1, 0]"),
            "{e}"
        );
        // hand-typed three-digit values pass, as given
        let (i, _) = parse_line("0.707 0 0.707 0 0 1", 1).unwrap().unwrap();
        assert_eq!(i, DVec3::new(0.707, 0.0, 0.707));
    }

    fn read_all(input: &[u8], max: usize) -> Vec<std::result::Result<String, String>> {
        BoundedLines::new(input, max)
            .map(|r| r.map_err(|e| e.to_string()))
            .collect()
    }

    #[test]
    fn lines_are_bounded_and_checked_for_utf8() {
        let ok = |s: &str| Ok(s.to_string());
        assert_eq!(
            read_all(b"a\nb\r\n\nc", 8),
            [ok("a"), ok("b"), ok(""), ok("c")]
        );
        assert_eq!(read_all(b"12345678\r\nx", 8), [ok("12345678"), ok("x")]);
        let long = read_all(b"a\n123456789\nnever read", 8);
        assert_eq!(long.len(), 2);
        assert!(long[1]
            .as_ref()
            .unwrap_err()
            .contains("input line 2: longer than 8"));
        let bad = read_all(b"ok\nab\xffc\n", 8);
        assert_eq!(bad[0], ok("ok"));
        let e = bad[1].as_ref().unwrap_err();
        assert!(
            e.contains("input line 2") && e.contains("UTF-8") && e.contains("column 3"),
            "{e}"
        );
        // an endless line stops at the bound, without reading on
        let zeros = std::io::BufReader::new(std::io::repeat(0));
        let mut lines = BoundedLines::new(zeros, 4096);
        assert!(lines.next().unwrap().is_err());
        assert!(lines.next().is_none());
    }

    #[test]
    fn stream_prints_eval_pdf_reflectance() {
        let b = crate::parse_bsdf("Lambertian(albedo = [0.8, 0.5, 0.2])").unwrap();
        let input = "\n# pairs\n0 0 1 0 0 1\n";
        let mut out = Vec::new();
        eval_stream(
            b.as_ref(),
            None,
            TransportMode::Radiance,
            Component::ALL,
            input.as_bytes(),
            &mut out,
        )
        .unwrap();
        let text = String::from_utf8(out).unwrap();
        let nums: Vec<f64> = text
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        let pi = std::f64::consts::PI;
        assert_eq!(nums.len(), 7);
        assert_eq!(nums[0], 0.8 / pi);
        assert_eq!(nums[3], 1.0 / pi);
        assert_eq!(&nums[4..], &[0.8, 0.5, 0.2]);
        let mut out = Vec::new();
        let e = eval_stream(
            b.as_ref(),
            None,
            TransportMode::Radiance,
            Component::ALL,
            "0 0 1 0 0 1\n1 2\n".as_bytes(),
            &mut out,
        )
        .unwrap_err();
        assert!(e.to_string().contains("line 2"), "{e}");
        // the lines before an unreadable one are printed
        let mut out = Vec::new();
        let e = eval_stream(
            b.as_ref(),
            None,
            TransportMode::Radiance,
            Component::ALL,
            &b"0 0 1 0 0 1\n0 0 1 0 0 \xff\n"[..],
            &mut out,
        )
        .unwrap_err();
        assert!(e.to_string().contains("input line 2: not UTF-8"), "{e}");
        assert_eq!(String::from_utf8(out).unwrap().lines().count(), 1);
    }

    #[test]
    fn grad_prints_named_derivative_columns_after_the_values() {
        let b = crate::parse_bsdf("GGX(roughness = 0.3)").unwrap();
        let d = Differentiable::new(b.as_ref()).unwrap();
        let input = "0.6 0 0.8 0 0.6 0.8\n";
        let (mut plain, mut with) = (Vec::new(), Vec::new());
        let rad = TransportMode::Radiance;
        eval_stream(
            b.as_ref(),
            None,
            rad,
            Component::ALL,
            input.as_bytes(),
            &mut plain,
        )
        .unwrap();
        eval_stream(
            b.as_ref(),
            Some(&d),
            rad,
            Component::ALL,
            input.as_bytes(),
            &mut with,
        )
        .unwrap();
        let with = String::from_utf8(with).unwrap();
        let mut lines = with.lines();
        let header: Vec<&str> = lines.next().unwrap().split_whitespace().skip(2).collect();
        let row: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
        assert_eq!(header.len(), row.len());
        assert_eq!(header.len(), 7 + 4 * d.inputs().len());
        // The value columns are those of a plain run, to the digit.
        assert_eq!(row[..7].join(" "), String::from_utf8(plain).unwrap().trim());
        let k = header
            .iter()
            .position(|h| *h == "d(pdf)/d(GGX.roughness)")
            .unwrap();
        assert!(row[k].parse::<f64>().unwrap() != 0.0);
    }
}
