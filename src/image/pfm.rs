//! Portable float maps: `PF` (RGB) / `Pf` (grey), a header `width height`, a scale whose sign
//! gives the byte order (negative: little endian), then 32-bit floats, rows from the bottom
//! of the image to the top.

use super::Image;
use crate::error::{Error, Result};

/// The bytes of an RGB PFM file (little endian, scale −1, as BBM writes them).
pub fn encode(img: &Image) -> Vec<u8> {
    let mut out = Vec::with_capacity(img.width() * img.height() * 12 + 32);
    write(img, &mut out).expect("writing to a vector does not fail");
    out
}

/// Bytes of whole rows [`write`] hands to `out` at once (at least one row): a block as large
/// as a 64 KB `BufWriter` goes straight to the file instead of being copied into the buffer.
const WRITE_BLOCK: usize = 1 << 16;

/// Write an RGB PFM file to `out` a block of rows at a time (no copy of the whole file in
/// memory).
pub fn write(img: &Image, out: &mut impl std::io::Write) -> std::io::Result<()> {
    let (w, h) = (img.width(), img.height());
    write_header(w, h, out)?;
    if w == 0 || h == 0 {
        return Ok(());
    }
    let rows = (WRITE_BLOCK / (w * 12)).max(1);
    let mut bytes = Vec::with_capacity(rows * w * 12);
    let mut y = h;
    while y > 0 {
        let n = rows.min(y);
        encode_rows(&img.pixels()[(y - n) * w..y * w], w, &mut bytes);
        out.write_all(&bytes)?;
        y -= n;
    }
    Ok(())
}

/// The header of an RGB PFM file of `w` x `h` pixels.
pub fn write_header(w: usize, h: usize, out: &mut impl std::io::Write) -> std::io::Result<()> {
    write!(out, "PF\n{w} {h}\n-1.000000\n")
}

/// The bytes of whole rows of `w` pixels (given from the top down) as the file stores them,
/// from the bottom row up, into `bytes` (cleared first): files are written from the bottom
/// of the image to the top, a block of rows at a time.
pub fn encode_rows(rows: &[[f64; 3]], w: usize, bytes: &mut Vec<u8>) {
    bytes.clear();
    bytes.resize(rows.len() * 12, 0);
    for (dst, row) in bytes
        .chunks_exact_mut(w * 12)
        .zip(rows.chunks_exact(w).rev())
    {
        for (d, p) in dst.chunks_exact_mut(12).zip(row) {
            d[0..4].copy_from_slice(&(p[0] as f32).to_le_bytes());
            d[4..8].copy_from_slice(&(p[1] as f32).to_le_bytes());
            d[8..12].copy_from_slice(&(p[2] as f32).to_le_bytes());
        }
    }
}

/// Read a PFM file (RGB or grey, either byte order) into an image with row 0 at the top.
pub fn decode(bytes: &[u8]) -> Result<Image> {
    let bad = |m: &str| Error::Input(format!("not a PFM file: {m}"));
    // Three whitespace-separated header tokens after the magic, then one whitespace byte.
    let mut pos = 0;
    let mut tokens = Vec::new();
    while tokens.len() < 4 {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err(bad("truncated header"));
        }
        tokens.push(std::str::from_utf8(&bytes[start..pos]).map_err(|_| bad("header"))?);
    }
    pos += 1; // the single whitespace byte that ends the header
    let channels = match tokens[0] {
        "PF" => 3,
        "Pf" => 1,
        _ => return Err(bad("magic is not PF or Pf")),
    };
    let w: usize = tokens[1].parse().map_err(|_| bad("width"))?;
    let h: usize = tokens[2].parse().map_err(|_| bad("height"))?;
    let scale: f64 = tokens[3].parse().map_err(|_| bad("scale"))?;
    let little = scale < 0.0;
    let n = w
        .checked_mul(h)
        .and_then(|p| p.checked_mul(channels * 4))
        .ok_or_else(|| bad("size"))?;
    let data = bytes
        .get(pos..pos + n)
        .ok_or_else(|| bad("fewer pixels than the header says"))?;
    let mut img = Image::new(w, h);
    let mut it = data.chunks_exact(4).map(|b| {
        let b = [b[0], b[1], b[2], b[3]];
        (if little {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        }) as f64
    });
    for y in (0..h).rev() {
        for x in 0..w {
            let p = if channels == 3 {
                [it.next().unwrap(), it.next().unwrap(), it.next().unwrap()]
            } else {
                [it.next().unwrap(); 3]
            };
            img.set(x, y, p);
        }
    }
    Ok(img)
}

/// Read a PFM file from disk.
pub fn read(path: &std::path::Path) -> Result<Image> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    decode(&bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_stored_bottom_to_top() {
        let mut img = Image::new(2, 2);
        img.set(0, 0, [1.0, 2.0, 3.0]); // top left
        img.set(1, 1, [4.0, 5.0, 6.0]); // bottom right
        let b = encode(&img);
        let header = b"PF\n2 2\n-1.000000\n";
        assert!(b.starts_with(header));
        let floats: Vec<f32> = b[header.len()..]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        // first stored row is the bottom one: (0,1) then (1,1)
        assert_eq!(&floats[3..6], &[4.0, 5.0, 6.0]);
        // last stored row is the top one: (0,0) first
        assert_eq!(&floats[6..9], &[1.0, 2.0, 3.0]);
        assert_eq!(decode(&b).unwrap(), img);
    }

    /// Blocks of rows (several per block, a partial last block, rows wider than a block)
    /// give the file a row at a time would.
    #[test]
    fn block_writes_equal_row_by_row_encoding() {
        for (w, h) in [(3, 5000), (700, 11), (6000, 3), (1, 1)] {
            let mut img = Image::new(w, h);
            for y in 0..h {
                for x in 0..w {
                    img.set(x, y, [x as f64, y as f64 + 0.25, (x * y) as f64 - 1.5]);
                }
            }
            let mut want = format!("PF\n{w} {h}\n-1.000000\n").into_bytes();
            for y in (0..h).rev() {
                for x in 0..w {
                    for c in img.get(x, y) {
                        want.extend_from_slice(&(c as f32).to_le_bytes());
                    }
                }
            }
            assert!(encode(&img) == want, "{w} x {h}");
        }
    }

    #[test]
    fn reads_big_endian_and_grey() {
        let mut b = b"Pf\n1 2\n1.0\n".to_vec();
        b.extend(0.5f32.to_be_bytes()); // bottom
        b.extend(2.0f32.to_be_bytes()); // top
        let img = decode(&b).unwrap();
        assert_eq!(img.get(0, 0), [2.0; 3]);
        assert_eq!(img.get(0, 1), [0.5; 3]);
        assert!(decode(b"PF\n4 4\n-1\n").is_err());
        assert!(decode(b"P6\n1 1\n255\n...").is_err());
    }
}
