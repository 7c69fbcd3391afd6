//! Radiance HDR (RGBE) pictures, the `.hdr` environment maps of the rendering world (Ward,
//! "Real Pixels", Graphics Gems II, 1991): a text header ended by a blank line, the resolution
//! line `-Y H +X W` (top row first, left to right; the only orientation panoramas use), then
//! scanlines flat, in the old run-length form or in the new per-channel run-length form. A
//! pixel (R, G, B, E) is R·2^(E−136) (Ward's rgbe.c; 0 when E = 0).
//!
//! A small reader of our own: the format is a page of code, and the general image crates bring
//! a dozen codecs along. Every size is checked before anything is allocated; a truncated or
//! inconsistent file is an error naming what is wrong, never a panic.

use crate::error::{Error, Result};
use crate::spectrum::Spectrum;

/// Longest header (bytes before the pixels) read: real headers take a few hundred.
const MAX_HEADER: usize = 1 << 16;

/// Decode a Radiance HDR file's bytes into (width, height, pixels top row first).
pub fn decode(bytes: &[u8], name: &str) -> Result<(usize, usize, Vec<Spectrum>)> {
    let bad =
        |what: &str| Error::Input(format!("{name}: not a readable Radiance HDR file: {what}"));
    if !bytes.starts_with(b"#?") {
        return Err(bad("it does not start with `#?RADIANCE`"));
    }
    let (header, rest) = split_header(bytes).ok_or_else(|| bad("no end of the header"))?;
    for line in header.lines() {
        if let Some(f) = line.strip_prefix("FORMAT=") {
            if f.trim() != "32-bit_rle_rgbe" {
                return Err(bad(&format!(
                    "pixel format `{}` (only 32-bit_rle_rgbe)",
                    f.trim()
                )));
            }
        }
    }
    let nl = rest
        .iter()
        .position(|&b| b == b'\n')
        .ok_or_else(|| bad("no resolution line"))?;
    let res =
        std::str::from_utf8(&rest[..nl]).map_err(|_| bad("a resolution line that is not text"))?;
    let (width, height) = resolution(res).ok_or_else(|| {
        bad(&format!(
            "resolution `{}` (only `-Y H +X W`)",
            crate::text::quote(res)
        ))
    })?;
    super::check_size(width, height, name)?;
    let mut data = &rest[nl + 1..];
    let mut pixels = Vec::with_capacity(width * height);
    let mut line = vec![[0u8; 4]; width];
    for y in 0..height {
        data = scanline(data, &mut line)
            .ok_or_else(|| bad(&format!("scanline {y} is cut short or malformed")))?;
        pixels.extend(line.iter().map(|&p| rgbe_to_rgb(p)));
    }
    Ok((width, height, pixels))
}

/// The header's text and the bytes after the blank line that ends it.
fn split_header(bytes: &[u8]) -> Option<(&str, &[u8])> {
    let end = bytes
        .windows(2)
        .take(MAX_HEADER)
        .position(|w| w == b"\n\n")?;
    let header = std::str::from_utf8(&bytes[..end]).ok()?;
    Some((header, &bytes[end + 2..]))
}

/// `-Y H +X W` → (W, H).
fn resolution(line: &str) -> Option<(usize, usize)> {
    let parts: Vec<&str> = line.split_whitespace().collect();
    match parts.as_slice() {
        ["-Y", h, "+X", w] => Some((w.parse().ok()?, h.parse().ok()?)),
        _ => None,
    }
}

/// One RGBE pixel in linear RGB.
fn rgbe_to_rgb(p: [u8; 4]) -> Spectrum {
    if p[3] == 0 {
        return Spectrum::ZERO;
    }
    let f = 2f64.powi(p[3] as i32 - 136);
    Spectrum::new(p[0] as f64 * f, p[1] as f64 * f, p[2] as f64 * f)
}

/// Read one scanline into `line`; the bytes after it, or `None` when the data is malformed.
fn scanline<'a>(data: &'a [u8], line: &mut [[u8; 4]]) -> Option<&'a [u8]> {
    let w = line.len();
    let new_rle = (8..=0x7fff).contains(&w)
        && data.len() >= 4
        && data[0] == 2
        && data[1] == 2
        && data[2] & 0x80 == 0
        && ((data[2] as usize) << 8 | data[3] as usize) == w;
    if new_rle {
        rle_channels(&data[4..], line)
    } else {
        old_scanline(data, line)
    }
}

/// The new run-length form: each channel of the line in turn, as runs (a count above 128: the
/// next byte that many minus 128 times) and literals (a count of 1 to 128: that many bytes).
fn rle_channels<'a>(mut data: &'a [u8], line: &mut [[u8; 4]]) -> Option<&'a [u8]> {
    let w = line.len();
    for c in 0..4 {
        let mut x = 0;
        while x < w {
            let (&count, rest) = data.split_first()?;
            if count > 128 {
                let n = (count - 128) as usize;
                let (&v, rest) = rest.split_first()?;
                line.get_mut(x..x + n)?.iter_mut().for_each(|p| p[c] = v);
                (x, data) = (x + n, rest);
            } else {
                let n = count as usize;
                if n == 0 || rest.len() < n {
                    return None;
                }
                for (p, &v) in line.get_mut(x..x + n)?.iter_mut().zip(&rest[..n]) {
                    p[c] = v;
                }
                (x, data) = (x + n, &rest[n..]);
            }
        }
    }
    Some(data)
}

/// Flat pixels, with the old run-length form: (1, 1, 1, n) repeats the previous pixel
/// n·2^shift times, the shift growing by 8 with each run in a row of runs.
fn old_scanline<'a>(mut data: &'a [u8], line: &mut [[u8; 4]]) -> Option<&'a [u8]> {
    let (mut x, mut shift) = (0usize, 0u32);
    while x < line.len() {
        let p: [u8; 4] = data.get(..4)?.try_into().ok()?;
        data = &data[4..];
        if p[..3] == [1, 1, 1] && x > 0 && shift < 24 {
            let n = (p[3] as usize) << shift;
            let prev = line[x - 1];
            line.get_mut(x..x + n)?.iter_mut().for_each(|q| *q = prev);
            x += n;
            shift += 8;
        } else {
            line[x] = p;
            x += 1;
            shift = 0;
        }
    }
    Some(data)
}

/// Encode pixels as a Radiance HDR file (new run-length form where the width allows; flat
/// otherwise), for the tests: the reader's round trip and its hostile variants.
#[cfg(any(test, feature = "test-support"))]
pub fn encode(width: usize, height: usize, pixels: &[Spectrum]) -> Vec<u8> {
    let mut out =
        format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {height} +X {width}\n").into_bytes();
    for row in pixels.chunks(width) {
        let rgbe: Vec<[u8; 4]> = row.iter().map(|p| rgb_to_rgbe(*p)).collect();
        if !(8..=0x7fff).contains(&width) {
            rgbe.iter().for_each(|p| out.extend_from_slice(p));
            continue;
        }
        out.extend_from_slice(&[2, 2, (width >> 8) as u8, width as u8]);
        for c in 0..4 {
            for chunk in rgbe.chunks(128) {
                out.push(chunk.len() as u8);
                out.extend(chunk.iter().map(|p| p[c]));
            }
        }
    }
    out
}

#[cfg(any(test, feature = "test-support"))]
fn rgb_to_rgbe(p: Spectrum) -> [u8; 4] {
    let m = p.max_channel();
    if m < 1e-32 {
        return [0; 4];
    }
    let e = m.log2().floor() as i32 + 1;
    let f = 256.0 / 2f64.powi(e);
    let q = |v: f64| (v * f).floor().clamp(0.0, 255.0) as u8;
    [q(p[0]), q(p[1]), q(p[2]), (e + 128) as u8]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pixels(w: usize, h: usize) -> Vec<Spectrum> {
        (0..w * h)
            .map(|k| Spectrum::new(0.25 * (k % 7) as f64, 2.0, 0.5 + (k % 3) as f64 * 8.0))
            .collect()
    }

    /// Values that RGBE holds exactly (few significant bits) come back exactly, in the new
    /// run-length form (width 8 to 32767) and flat.
    #[test]
    fn round_trip_in_both_forms() {
        for (w, h) in [(16, 3), (300, 2), (5, 4), (1, 1)] {
            let px = pixels(w, h);
            let (rw, rh, got) = decode(&encode(w, h, &px), "t.hdr").unwrap();
            assert_eq!((rw, rh), (w, h));
            assert_eq!(got, px, "{w} x {h}");
        }
    }

    #[test]
    fn runs_of_both_forms_decode() {
        // new form, width 8: channel runs (130 = run of 2) and literals
        let mut f = b"#?RADIANCE\n\n-Y 1 +X 8\n".to_vec();
        f.extend_from_slice(&[2, 2, 0, 8]);
        for c in [128u8, 64, 32, 129] {
            f.extend_from_slice(&[136, c]); // a run of 8
        }
        let (_, _, px) = decode(&f, "t").unwrap();
        assert_eq!(px, vec![Spectrum::new(1.0, 0.5, 0.25); 8]);
        // old form: one pixel, then (1, 1, 1, 3) repeats it three times
        let mut f = b"#?RGBE\n\n-Y 1 +X 4\n".to_vec();
        f.extend_from_slice(&[128, 128, 128, 129, 1, 1, 1, 3]);
        let (_, _, px) = decode(&f, "t").unwrap();
        assert_eq!(px, vec![Spectrum::ONE; 4]);
    }

    #[test]
    fn hostile_files_are_errors_not_panics() {
        let good = encode(16, 3, &pixels(16, 3));
        for cut in [0, 5, 20, good.len() - 1, good.len() - 40] {
            assert!(decode(&good[..cut], "t").is_err(), "cut at {cut}");
        }
        let header = |res: &str| format!("#?RADIANCE\n\n{res}\n").into_bytes();
        for res in [
            "+Y 3 +X 16",
            "-Y 3",
            "-Y x +X 16",
            "-Y 99999999 +X 99999999",
            "-Y 0 +X 4",
        ] {
            let e = decode(&header(res), "t.hdr").unwrap_err().to_string();
            assert!(e.starts_with("t.hdr"), "{e}");
        }
        let e = decode(
            b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 1\n\0\0\0\0",
            "t",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("xyze"), "{e}");
        assert!(decode(b"P6\n1 1\n255\n", "t").is_err());
        // a run past the end of the line; a zero count; an old run with nothing before it
        let mut f = header("-Y 1 +X 8");
        f.extend_from_slice(&[2, 2, 0, 8, 137, 1]);
        assert!(decode(&f, "t").is_err());
        let mut f = header("-Y 1 +X 8");
        f.extend_from_slice(&[2, 2, 0, 8, 0, 1]);
        assert!(decode(&f, "t").is_err());
        let mut f = header("-Y 1 +X 2");
        f.extend_from_slice(&[1, 1, 1, 200, 1, 1, 1, 1]);
        assert!(decode(&f, "t").is_ok_and(|(_, _, p)| p[0].is_finite()));
        let mut f = header("-Y 1 +X 2");
        f.extend_from_slice(&[9, 9, 9, 130, 1, 1, 1, 255]);
        assert!(decode(&f, "t").is_err());
    }
}
