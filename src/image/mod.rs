//! RGB images and their files.
//!
//! [`Image`] holds linear RGB in f64, row 0 at the top. Files are chosen by extension
//! ([`ImageFormat::from_path`], checked before any work starts): `.pfm` (float RGB, little
//! endian, rows bottom to top, scale −1), `.ppm` (binary P6, 8-bit sRGB), `.exr` (float RGB,
//! via the `exr` crate) and `.png` (8-bit sRGB). Files are encoded in memory and written with
//! [`crate::files::write_atomic`], so a failure never leaves a partial or clobbered image.
//!
//! PFM and EXR keep raw values. PNG and PPM are display formats: [`write_output`] passes
//! the image through a display transform ([`display`]: exposure, [`colormap`]) and, unless
//! bare, [`annotate`]s it (colour bar, lat-long axes).

pub mod annotate;
pub mod colormap;
pub mod display;
pub mod exposure;
pub mod pfm;

pub use annotate::{Layout, Picture};
pub use display::{DisplayOptions, Transform};

use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// A linear RGB image, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    width: usize,
    height: usize,
    data: Vec<[f64; 3]>,
}

impl Image {
    /// A black image.
    pub fn new(width: usize, height: usize) -> Image {
        Image {
            width,
            height,
            data: vec![[0.0; 3]; width * height],
        }
    }
    /// An image from row-major pixels (row 0 at the top).
    pub fn from_pixels(width: usize, height: usize, data: Vec<[f64; 3]>) -> Result<Image> {
        if data.len() != width * height {
            return Err(Error::Other(format!(
                "image of {width} x {height} needs {} pixels, got {}",
                width * height,
                data.len()
            )));
        }
        Ok(Image {
            width,
            height,
            data,
        })
    }
    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }
    /// The pixel at column `x`, row `y` (row 0 at the top).
    #[inline]
    pub fn get(&self, x: usize, y: usize) -> [f64; 3] {
        self.data[y * self.width + x]
    }
    #[inline]
    pub fn set(&mut self, x: usize, y: usize, v: [f64; 3]) {
        self.data[y * self.width + x] = v;
    }
    /// All pixels, row-major, row 0 at the top.
    pub fn pixels(&self) -> &[[f64; 3]] {
        &self.data
    }
    pub fn pixels_mut(&mut self) -> &mut [[f64; 3]] {
        &mut self.data
    }
    /// Multiply every value by `s`.
    pub fn scale(&mut self, s: f64) {
        if s != 1.0 {
            for p in &mut self.data {
                for c in p {
                    *c *= s;
                }
            }
        }
    }
}

/// The image file formats bbm writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    Pfm,
    Ppm,
    Exr,
    Png,
}

impl ImageFormat {
    pub const EXTENSIONS: &'static str = ".pfm, .ppm, .exr or .png";

    /// The format named by a file's extension (case-insensitive); an error names the
    /// extension and the supported ones.
    pub fn from_path(path: &Path) -> Result<ImageFormat> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("pfm") => Ok(ImageFormat::Pfm),
            Some("ppm") => Ok(ImageFormat::Ppm),
            Some("exr") => Ok(ImageFormat::Exr),
            Some("png") => Ok(ImageFormat::Png),
            Some(e) => Err(Error::Usage(format!(
                "unsupported image extension `.{e}` of `{}` (expected {})",
                path.display(),
                Self::EXTENSIONS
            ))),
            None => Err(Error::Usage(format!(
                "output file `{}` has no extension (expected {})",
                path.display(),
                Self::EXTENSIONS
            ))),
        }
    }

    /// Whether the format is an 8-bit display format (PNG, PPM) rather than raw floats.
    pub fn is_display(self) -> bool {
        matches!(self, ImageFormat::Ppm | ImageFormat::Png)
    }

    /// Bytes per pixel that encoding takes beside the image (the file's bytes and the
    /// encoder's buffers, generously; for the display formats also the display transform's
    /// levels and the annotated picture, at most a few times the image's pixels).
    pub fn encoding_bytes_per_pixel(self) -> u64 {
        match self {
            ImageFormat::Pfm => 12,
            ImageFormat::Ppm => 40,
            ImageFormat::Png => 48,
            ImageFormat::Exr => 32,
        }
    }

    /// Encode an image into the bytes of a file of this format.
    pub fn encode(self, img: &Image) -> Result<Vec<u8>> {
        match self {
            ImageFormat::Pfm => Ok(pfm::encode(img)),
            ImageFormat::Ppm => Ok(encode_ppm(img)),
            ImageFormat::Png => encode_png(img),
            ImageFormat::Exr => encode_exr(img),
        }
    }
}

/// The sRGB transfer function of a linear value, clamped to [0, 1].
#[inline]
pub fn linear_to_srgb(v: f64) -> f64 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// A linear value as an 8-bit sRGB code.
#[inline]
pub fn srgb8(v: f64) -> u8 {
    (linear_to_srgb(v) * 255.0).round() as u8
}

fn srgb_bytes(img: &Image) -> Vec<u8> {
    img.pixels()
        .iter()
        .flat_map(|p| p.map(srgb8))
        .collect::<Vec<u8>>()
}

fn encode_ppm(img: &Image) -> Vec<u8> {
    ppm_bytes(img.width(), img.height(), &srgb_bytes(img))
}

fn ppm_bytes(width: usize, height: usize, rgb: &[u8]) -> Vec<u8> {
    let mut out = format!("P6\n{width} {height}\n255\n").into_bytes();
    out.extend_from_slice(rgb);
    out
}

fn encode_png(img: &Image) -> Result<Vec<u8>> {
    png_bytes(img.width(), img.height(), &srgb_bytes(img), None)
}

/// The PNG of 8-bit sRGB pixels; `description` (the display transform) goes into a tEXt
/// chunk, so the file itself says how to read its colours.
pub fn png_bytes(
    width: usize,
    height: usize,
    rgb: &[u8],
    description: Option<&str>,
) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    let err = |e: png::EncodingError| Error::Other(format!("PNG encoding failed: {e}"));
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        if let Some(d) = description {
            // tEXt holds Latin-1: the ellipsis and non-Latin letters are spelled out.
            let latin1: String = d
                .replace('…', "...")
                .chars()
                .map(|c| if (c as u32) < 256 { c } else { '?' })
                .collect();
            enc.add_text_chunk("Description".into(), latin1)
                .map_err(err)?;
        }
        let mut w = enc.write_header().map_err(err)?;
        w.write_image_data(rgb).map_err(err)?;
        w.finish().map_err(err)?;
    }
    Ok(out)
}

fn encode_exr(img: &Image) -> Result<Vec<u8>> {
    use exr::prelude::*;
    let (w, h) = (img.width(), img.height());
    let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
        let p = img.get(x, y);
        (p[0] as f32, p[1] as f32, p[2] as f32)
    });
    let image = exr::image::Image::from_channels((w, h), channels);
    let mut cursor = std::io::Cursor::new(Vec::new());
    image
        .write()
        .non_parallel()
        .to_buffered(&mut cursor)
        .map_err(|e| crate::error::Error::Other(format!("EXR encoding failed: {e}")))?;
    Ok(cursor.into_inner())
}

/// Check an image size: positive and at most [`crate::limits::MAX_PIXELS`] pixels.
pub fn check_size(width: usize, height: usize) -> Result<()> {
    use crate::limits::MAX_PIXELS;
    if width == 0 || height == 0 {
        return Err(Error::Usage(format!(
            "the image size must be positive, got {width} x {height}"
        )));
    }
    if width.saturating_mul(height) > MAX_PIXELS {
        return Err(Error::Usage(format!(
            "the image size {width} x {height} exceeds {MAX_PIXELS} pixels"
        )));
    }
    Ok(())
}

/// The memory an image of `width × height` pixels takes while it is made and written in
/// `format`: its f64 pixels and the encoding.
pub fn memory_needed(width: usize, height: usize, format: ImageFormat) -> u64 {
    let pixel = std::mem::size_of::<[f64; 3]>() as u64 + format.encoding_bytes_per_pixel();
    (width as u64)
        .saturating_mul(height as u64)
        .saturating_mul(pixel)
}

/// Write `img` to `path` in `format`, atomically (temporary file, then rename).
pub fn write_image(path: &Path, format: ImageFormat, img: &Image) -> Result<()> {
    if format == ImageFormat::Pfm {
        // Streamed through a small buffer: a 1024 x 1024 image is 12 MB of output.
        return write_atomic(path, |f| {
            let mut w = std::io::BufWriter::with_capacity(1 << 16, f);
            pfm::write(img, &mut w)?;
            w.flush()
        });
    }
    let bytes = format.encode(img)?;
    write_atomic(path, |f| f.write_all(&bytes))
}

pub use crate::files::write_atomic;

/// The picture of an image for a display format: the transform applied, annotated for the
/// layout unless `bare`.
pub fn picture(img: &Image, t: &Transform, layout: Layout, bare: bool) -> Result<Picture> {
    let rgb = t.apply(img);
    if bare {
        return Ok(Picture::bare(img.width(), img.height(), rgb));
    }
    annotate::annotate(rgb, img.width(), img.height(), layout, t.bar())
}

/// The bytes of a picture in a display format (PNG with the transform's description).
pub fn encode_picture(format: ImageFormat, pic: &Picture, description: &str) -> Result<Vec<u8>> {
    match format {
        ImageFormat::Png => png_bytes(pic.width, pic.height, &pic.rgb, Some(description)),
        _ => Ok(ppm_bytes(pic.width, pic.height, &pic.rgb)),
    }
}

/// Write a tool's output image: raw values for PFM and EXR; for PNG and PPM the display
/// transform of `display` and its annotation. Returns the transform's description for the
/// summary line (`None` for raw outputs).
pub fn write_output(
    path: &Path,
    format: ImageFormat,
    img: &Image,
    display: &DisplayOptions,
    layout: Layout,
) -> Result<Option<String>> {
    if !format.is_display() {
        write_image(path, format, img)?;
        return Ok(None);
    }
    let t = Transform::of(img, display)?;
    let pic = picture(img, &t, layout, display.bare)?;
    let description = t.describe();
    let bytes = encode_picture(format, &pic, &description)?;
    write_atomic(path, |f| f.write_all(&bytes))?;
    Ok(Some(description))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gradient(w: usize, h: usize) -> Image {
        let mut img = Image::new(w, h);
        for y in 0..h {
            for x in 0..w {
                img.set(x, y, [x as f64 / w as f64, y as f64 / h as f64, 0.25]);
            }
        }
        img
    }

    #[test]
    fn format_by_extension() {
        assert_eq!(
            ImageFormat::from_path(Path::new("a/b.PFM")).unwrap(),
            ImageFormat::Pfm
        );
        assert_eq!(
            ImageFormat::from_path(Path::new("x.png")).unwrap(),
            ImageFormat::Png
        );
        let e = ImageFormat::from_path(Path::new("x.jpg"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(".jpg") && e.contains(".pfm"), "{e}");
        assert!(ImageFormat::from_path(Path::new("noext")).is_err());
    }

    #[test]
    fn srgb_transfer_matches_the_standard() {
        // IEC 61966-2-1: 0.5 linear is 0.735357 encoded, 0.0031308 is the knee.
        assert!((linear_to_srgb(0.5) - 0.735_356_983).abs() < 1e-6);
        assert_eq!(srgb8(0.0), 0);
        assert_eq!(srgb8(1.0), 255);
        assert_eq!(srgb8(7.0), 255);
        assert_eq!(srgb8(-1.0), 0);
        assert_eq!(srgb8(f64::NAN), 0);
        assert_eq!(srgb8(0.5), 188);
    }

    #[test]
    fn ppm_layout() {
        let img = gradient(3, 2);
        let b = encode_ppm(&img);
        assert!(b.starts_with(b"P6\n3 2\n255\n"));
        assert_eq!(b.len(), 11 + 3 * 2 * 3);
        // pixel (1, 1): top row first, so it is the 5th pixel
        let p = &b[11 + 4 * 3..11 + 5 * 3];
        assert_eq!(p, &[srgb8(1.0 / 3.0), srgb8(0.5), srgb8(0.25)]);
    }

    #[test]
    fn png_decodes_to_the_srgb_bytes() {
        let img = gradient(5, 4);
        let bytes = encode_png(&img).unwrap();
        let dec = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut r = dec.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size()];
        let info = r.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (5, 4));
        assert_eq!(&buf[..info.buffer_size()], &srgb_bytes(&img)[..]);
    }

    #[test]
    fn exr_decodes_to_the_floats() {
        use exr::prelude::*;
        let img = gradient(6, 3);
        let bytes = encode_exr(&img).unwrap();
        let read = read()
            .no_deep_data()
            .largest_resolution_level()
            .rgb_channels(
                |res, _| vec![[0f32; 3]; res.width() * res.height()],
                |px: &mut Vec<[f32; 3]>, pos, (r, g, b): (f32, f32, f32)| {
                    px[pos.y() * 6 + pos.x()] = [r, g, b];
                },
            )
            .first_valid_layer()
            .all_attributes()
            .from_buffered(std::io::Cursor::new(bytes))
            .unwrap();
        let px = &read.layer_data.channel_data.pixels;
        for y in 0..3 {
            for x in 0..6 {
                assert_eq!(px[y * 6 + x], img.get(x, y).map(|v| v as f32));
            }
        }
    }
}
