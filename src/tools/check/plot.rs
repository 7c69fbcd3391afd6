//! The chi-square plot (as Mitsuba's and Nori's `warptest`): observed histogram, expected
//! counts and their signed difference side by side, φ along x and θ down y. Observed and
//! expected share one colour scale; the difference is red where more samples landed than the
//! pdf predicts and blue where fewer did. Written as 8-bit PNG, float PFM or float EXR; always
//! to a temporary file that is then renamed.

use crate::error::{Error, Result};
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Png,
    Pfm,
    Exr,
}

/// The image format of a path by extension.
pub fn format_of(path: &Path) -> Result<Format> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("png") => Ok(Format::Png),
        Some("pfm") => Ok(Format::Pfm),
        Some("exr") => Ok(Format::Exr),
        _ => Err(Error::Usage(format!(
            "{}: unknown plot format (use .png, .pfm or .exr)",
            path.display()
        ))),
    }
}

/// A heat ramp (black, purple, orange, yellow, white) for t in [0, 1], linear RGB.
fn ramp(t: f64) -> [f64; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [0.0, 0.0, 0.0],
        [0.25, 0.02, 0.45],
        [0.85, 0.25, 0.1],
        [0.98, 0.8, 0.15],
        [1.0, 1.0, 1.0],
    ];
    let t = t.clamp(0.0, 1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    [
        a[0] + f * (b[0] - a[0]),
        a[1] + f * (b[1] - a[1]),
        a[2] + f * (b[2] - a[2]),
    ]
}

fn diverging(t: f64) -> [f64; 3] {
    let t = t.clamp(-1.0, 1.0);
    if t >= 0.0 {
        [1.0, 1.0 - t, 1.0 - t]
    } else {
        [1.0 + t, 1.0 + t, 1.0]
    }
}

/// Render the three panels into a linear RGB buffer (row 0 at the top): (width, height, rgb).
pub fn render(
    nt: usize,
    np: usize,
    observed: &[f64],
    expected: &[f64],
) -> (usize, usize, Vec<f32>) {
    let scale = (480 / np.max(1))
        .max(1)
        .min((480 / nt.max(1)).max(1))
        .max(2);
    let (pw, ph) = (np * scale, nt * scale);
    let gap = 8;
    let w = 3 * pw + 2 * gap;
    let h = ph;
    let max = observed
        .iter()
        .chain(expected)
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        .max(1e-300);
    let dmax = observed
        .iter()
        .zip(expected)
        .map(|(o, e)| (o - e).abs())
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        .max(1e-300);
    let mut img = vec![0.5f32; w * h * 3];
    for y in 0..h {
        let t = y / scale;
        for panel in 0..3 {
            for x in 0..pw {
                let k = t * np + x / scale;
                let (o, e) = (observed[k], expected[k]);
                let c = match panel {
                    0 => ramp(o / max),
                    1 => ramp(e / max),
                    _ => diverging((o - e) / dmax),
                };
                let px = panel * (pw + gap) + x;
                let i = (y * w + px) * 3;
                for ch in 0..3 {
                    img[i + ch] = c[ch] as f32;
                }
            }
        }
    }
    (w, h, img)
}

/// Write the three panels to `path` (.png, .pfm or .exr).
pub fn write_histograms(
    path: &Path,
    nt: usize,
    np: usize,
    observed: &[f64],
    expected: &[f64],
) -> Result<()> {
    let format = match format_of(path)? {
        Format::Png => crate::image::ImageFormat::Png,
        Format::Pfm => crate::image::ImageFormat::Pfm,
        Format::Exr => crate::image::ImageFormat::Exr,
    };
    let (w, h, img) = render(nt, np, observed, expected);
    let pixels = img
        .chunks_exact(3)
        .map(|c| [c[0] as f64, c[1] as f64, c[2] as f64])
        .collect();
    // The image writer's atomic write: a failure or a signal leaves no temporary file.
    crate::image::write_image(
        path,
        format,
        &crate::image::Image::from_pixels(w, h, pixels)?,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panels_show_the_difference_sign() {
        let obs = [10.0, 0.0, 5.0, 5.0];
        let exp = [5.0, 5.0, 5.0, 5.0];
        let (w, h, img) = render(2, 2, &obs, &exp);
        assert_eq!(h % 2, 0);
        let pw = (w - 16) / 3;
        // Difference panel, top-left bin: more observed than expected -> red.
        let px = |x: usize, y: usize| {
            let i = (y * w + x) * 3;
            [img[i], img[i + 1], img[i + 2]]
        };
        let red = px(2 * (pw + 8), 0);
        assert!(red[0] == 1.0 && red[1] < 0.1, "{red:?}");
        let blue = px(2 * (pw + 8) + pw - 1, 0);
        assert!(blue[2] == 1.0 && blue[0] < 0.1, "{blue:?}");
        assert!(format_of(Path::new("a.jpg")).is_err());
    }

    #[test]
    fn writes_every_format_atomically() {
        let dir = tempfile::tempdir().unwrap();
        for ext in ["png", "pfm", "exr"] {
            let p = dir.path().join(format!("plot.{ext}"));
            write_histograms(&p, 2, 4, &[1.0; 8], &[2.0; 8]).unwrap();
            let bytes = std::fs::read(&p).unwrap();
            assert!(bytes.len() > 16, "{ext}");
        }
        // Only the three images remain (no temporary files).
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
    }
}
