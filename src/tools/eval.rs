//! `bbm eval BSDF`: evaluate a model on direction pairs.
//!
//! Input (stdin): one pair per line, `ix iy iz ox oy oz` (whitespace separated, local frame,
//! used as given: not normalised). Blank lines and lines starting with `#` are skipped; text
//! after a `#` is a comment. Output (stdout): one line per pair,
//! `eval_r eval_g eval_b pdf refl_r refl_g refl_b` with refl = reflectance(out), for the
//! chosen unit and component, every number in the shortest form that parses back to the same
//! f64.

use crate::bsdf::{Bsdf, Component, Unit};
use crate::error::{Error, Result};
use crate::math::DVec3;
use crate::tools::Context;
use std::io::{BufRead, Write};

/// A validated `eval` run.
#[derive(Clone, Debug)]
pub struct EvalConfig {
    pub bsdf: String,
    pub unit: Unit,
    pub component: Component,
}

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
        let x: f64 = tok.parse().map_err(|_| {
            Error::Input(format!(
                "input line {number}: `{tok}` is not a number (expected `ix iy iz ox oy oz`)"
            ))
        })?;
        if !x.is_finite() {
            return Err(Error::Input(format!(
                "input line {number}: `{tok}` is not a finite number"
            )));
        }
        v[n] = x;
        n += 1;
    }
    if n != 6 {
        let found = text.split_whitespace().count();
        return Err(Error::Input(format!(
            "input line {number}: expected 6 numbers `ix iy iz ox oy oz`, found {found}: `{text}`"
        )));
    }
    Ok(Some((
        DVec3::new(v[0], v[1], v[2]),
        DVec3::new(v[3], v[4], v[5]),
    )))
}

/// The output line for one pair.
pub fn eval_line(bsdf: &dyn Bsdf, wi: DVec3, wo: DVec3, unit: Unit, c: Component) -> String {
    let e = bsdf.eval(wi, wo, c, unit);
    let p = bsdf.pdf(wi, wo, c, unit);
    let r = bsdf.reflectance(wo, c, unit);
    let nums = [e.0[0], e.0[1], e.0[2], p, r.0[0], r.0[1], r.0[2]];
    nums.map(format_f64).join(" ")
}

/// Lines read and evaluated together (parsed in parallel, printed in input order).
const EVAL_CHUNK: usize = 1 << 14;
/// Pairs per batch call (the batches of a chunk run in parallel).
const EVAL_BATCH: usize = 1 << 13;

/// The output lines of a batch of pairs: one `eval_batch`, `pdf_batch` and
/// `reflectance_batch` call each.
pub fn eval_lines(
    bsdf: &dyn Bsdf,
    pairs: &[(DVec3, DVec3)],
    unit: Unit,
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

/// Evaluate every line of `input`, writing results to `out` in input order. Stops at the
/// first malformed line (the lines before it are printed, nothing after).
pub fn eval_stream(
    bsdf: &dyn Bsdf,
    unit: Unit,
    component: Component,
    input: impl BufRead,
    out: &mut dyn Write,
) -> Result<()> {
    use rayon::prelude::*;
    let werr = |e| Error::io("stdout", e);
    let mut lines = input.lines();
    let mut first = 1;
    loop {
        let mut chunk = Vec::with_capacity(EVAL_CHUNK);
        for line in lines.by_ref().take(EVAL_CHUNK) {
            chunk.push(line.map_err(|e| Error::io("stdin", e))?);
        }
        if chunk.is_empty() {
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
            .par_chunks(EVAL_BATCH)
            .map(|b| eval_lines(bsdf, b, unit, component))
            .collect();
        for t in text.iter().flatten() {
            writeln!(out, "{t}").map_err(werr)?;
        }
        if let Some(e) = error {
            out.flush().map_err(werr)?;
            return Err(e);
        }
        first += chunk.len();
    }
    out.flush().map_err(werr)
}

/// Run `eval` on stdin and stdout.
pub fn run(cfg: &EvalConfig, ctx: &Context) -> Result<()> {
    let imported = ctx.load_bsdf(&cfg.bsdf)?;
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let r = eval_stream(
        imported.bsdf.as_ref(),
        cfg.unit,
        cfg.component,
        stdin.lock(),
        &mut out,
    );
    match r {
        // The reader went away (`bbm eval ... | head`): not an error.
        Err(Error::Io { source, .. }) if source.kind() == std::io::ErrorKind::BrokenPipe => {
            drop(out); // its flush fails again, silently
            Ok(())
        }
        r => r,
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
    fn stream_prints_eval_pdf_reflectance() {
        let b = crate::parse_bsdf("Lambertian(albedo = [0.8, 0.5, 0.2])").unwrap();
        let input = "\n# pairs\n0 0 1 0 0 1\n";
        let mut out = Vec::new();
        eval_stream(
            b.as_ref(),
            Unit::Radiance,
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
            Unit::Radiance,
            Component::ALL,
            "0 0 1 0 0 1\n1 2\n".as_bytes(),
            &mut out,
        )
        .unwrap_err();
        assert!(e.to_string().contains("line 2"), "{e}");
    }
}
