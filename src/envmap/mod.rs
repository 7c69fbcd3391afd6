//! Environment maps: radiance arriving from every direction, as a latitude-longitude image,
//! with importance sampling proportional to its radiance (for the environment-lit sphere of
//! `bbm render-sphere --envmap` and `bbm explore`).
//!
//! Orientation, in the camera space of render-sphere (x right, y up, z toward the viewer):
//! pixel (x, y) of a W × H map covers φ ∈ 2π[x, x+1)/W and θ ∈ π[y, y+1)/H, θ measured from
//! +y (the top row is straight up) and the direction is (−sin θ sin φ, cos θ, sin θ cos φ).
//! So the centre of the map (φ = π) lies straight ahead of the camera, behind the sphere, its
//! right half to the right (+x), as a panorama looked at from the camera; the map's left and
//! right edges meet behind the camera (+z).
//!
//! Radiance is piecewise constant per pixel. A pixel is drawn with probability proportional
//! to its mean channel times its solid angle, then a direction uniformly in the pixel's solid
//! angle (uniform in cos θ and φ), so the solid-angle density is constant over a pixel:
//! pdf = mean(L) / Σ mean(L)·Ω.

pub mod builtin;
pub mod hdr;
pub mod load;

use crate::error::{Error, Result};
use crate::math::DVec3;
use crate::spectrum::Spectrum;
use std::f64::consts::PI;

/// Most pixels of an environment map (a 8192 × 4096 panorama): its pixels and sampling tables
/// take 32 bytes a pixel.
pub const MAX_ENVMAP_PIXELS: usize = 1 << 25;

/// A latitude-longitude environment map with its sampling tables.
#[derive(Clone, Debug)]
pub struct EnvMap {
    width: usize,
    height: usize,
    /// Row-major, the top row (θ = 0) first.
    pixels: Vec<Spectrum>,
    /// cos θ at the top edge of each row, and at the bottom of the last (height + 1 values).
    cos_edges: Vec<f64>,
    /// Cumulative row weights Σ mean(L)·Ω, normalised to end at 1 (height + 1 values).
    row_cdf: Vec<f64>,
    /// Per row, cumulative pixel weights normalised to end at 1 (width + 1 values a row).
    col_cdf: Vec<f64>,
    /// Σ mean(L)·Ω over the sphere: 0 for a black map, which then draws nothing.
    total: f64,
    /// What the map is ("sky", a file name), for messages.
    name: String,
}

/// A direction drawn from an environment map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvSample {
    /// Unit direction toward the environment, camera space.
    pub direction: DVec3,
    /// The radiance arriving from it.
    pub radiance: Spectrum,
    /// Its solid-angle density.
    pub pdf: f64,
}

impl EnvMap {
    /// A map from its pixels (row-major, top row first), refused when empty, larger than
    /// [`MAX_ENVMAP_PIXELS`], or with a negative or non-finite value (named by position).
    pub fn from_pixels(
        width: usize,
        height: usize,
        pixels: Vec<Spectrum>,
        name: &str,
    ) -> Result<EnvMap> {
        check_size(width, height, name)?;
        if pixels.len() != width * height {
            return Err(Error::Input(format!(
                "{name}: {} pixels for a {width} x {height} map",
                pixels.len()
            )));
        }
        if let Some(k) = pixels.iter().position(|p| !valid_radiance(*p)) {
            let p = pixels[k].0;
            return Err(Error::Input(format!(
                "{name}: pixel ({}, {}) is [{}, {}, {}]; radiance must be finite and not negative",
                k % width,
                k / width,
                p[0],
                p[1],
                p[2]
            )));
        }
        let cos_edges = (0..=height)
            .map(|y| (PI * y as f64 / height as f64).cos())
            .collect();
        let mut map = EnvMap {
            width,
            height,
            pixels,
            cos_edges,
            row_cdf: Vec::new(),
            col_cdf: Vec::new(),
            total: 0.0,
            name: name.to_string(),
        };
        map.build_tables();
        Ok(map)
    }

    /// The row and column distributions of [`EnvMap::sample`].
    fn build_tables(&mut self) {
        let (w, h) = (self.width, self.height);
        let dphi = 2.0 * PI / w as f64;
        self.col_cdf = vec![0.0; h * (w + 1)];
        self.row_cdf = vec![0.0; h + 1];
        for y in 0..h {
            let cdf = &mut self.col_cdf[y * (w + 1)..(y + 1) * (w + 1)];
            let row = &self.pixels[y * w..(y + 1) * w];
            let sum = cumulate(row.iter().map(|p| p.mean()), cdf);
            let omega = dphi * (self.cos_edges[y] - self.cos_edges[y + 1]);
            self.row_cdf[y + 1] = self.row_cdf[y] + sum * omega;
        }
        self.total = self.row_cdf[h];
        if self.total > 0.0 {
            let t = self.total;
            self.row_cdf.iter_mut().for_each(|c| *c /= t);
            self.row_cdf[h] = 1.0;
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }
    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn pixels(&self) -> &[Spectrum] {
        &self.pixels
    }

    /// The pixel (x, y) a direction falls in.
    #[inline]
    pub fn pixel_of(&self, d: DVec3) -> (usize, usize) {
        let theta = d.y.clamp(-1.0, 1.0).acos();
        let mut phi = (-d.x).atan2(d.z);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let y = ((theta / PI * self.height as f64) as usize).min(self.height - 1);
        let x = ((phi / (2.0 * PI) * self.width as f64) as usize).min(self.width - 1);
        (x, y)
    }

    /// The radiance arriving from direction `d` (a unit vector, camera space).
    #[inline]
    pub fn radiance(&self, d: DVec3) -> Spectrum {
        let (x, y) = self.pixel_of(d);
        self.pixels[y * self.width + x]
    }

    /// The solid-angle density with which [`EnvMap::sample`] draws `d`.
    #[inline]
    pub fn pdf(&self, d: DVec3) -> f64 {
        if self.total <= 0.0 {
            return 0.0;
        }
        let (x, y) = self.pixel_of(d);
        self.pixels[y * self.width + x].mean() / self.total
    }

    /// Draw a direction from two uniform numbers in [0, 1): a row by its weight, a pixel of
    /// it by its weight, then uniformly in the pixel's solid angle, each step reusing what is
    /// left of its number. `None` for a black map.
    pub fn sample(&self, u: [f64; 2]) -> Option<EnvSample> {
        if self.total <= 0.0 {
            return None;
        }
        let (y, ty) = pick(&self.row_cdf, u[0]);
        let w1 = self.width + 1;
        let (x, tx) = pick(&self.col_cdf[y * w1..(y + 1) * w1], u[1]);
        let (c0, c1) = (self.cos_edges[y], self.cos_edges[y + 1]);
        let cos_t = (c0 + (c1 - c0) * ty).clamp(-1.0, 1.0);
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        let phi = 2.0 * PI * (x as f64 + tx) / self.width as f64;
        let direction = DVec3::new(-sin_t * phi.sin(), cos_t, sin_t * phi.cos());
        let radiance = self.pixels[y * self.width + x];
        Some(EnvSample {
            direction,
            radiance,
            pdf: radiance.mean() / self.total,
        })
    }

    /// The direction at the centre of pixel (x, y) (in θ and φ).
    pub fn pixel_centre(&self, x: usize, y: usize) -> DVec3 {
        centre_direction(x, y, self.width, self.height)
    }

    /// The solid angle of a pixel of row `y`.
    pub fn pixel_solid_angle(&self, y: usize) -> f64 {
        2.0 * PI / self.width as f64 * (self.cos_edges[y] - self.cos_edges[y + 1])
    }
}

/// The direction at the centre of pixel (x, y) of a `w` × `h` map.
pub fn centre_direction(x: usize, y: usize, w: usize, h: usize) -> DVec3 {
    let theta = PI * (y as f64 + 0.5) / h as f64;
    let phi = 2.0 * PI * (x as f64 + 0.5) / w as f64;
    let (st, ct) = theta.sin_cos();
    DVec3::new(-st * phi.sin(), ct, st * phi.cos())
}

/// A map size: positive and at most [`MAX_ENVMAP_PIXELS`].
pub fn check_size(width: usize, height: usize, name: &str) -> Result<()> {
    if width == 0 || height == 0 || width.saturating_mul(height) > MAX_ENVMAP_PIXELS {
        return Err(Error::Input(format!(
            "{name}: an environment map of {width} x {height} pixels; it must have at least \
             one and at most {MAX_ENVMAP_PIXELS} pixels"
        )));
    }
    Ok(())
}

fn valid_radiance(p: Spectrum) -> bool {
    p.0.iter().all(|v| v.is_finite() && *v >= 0.0)
}

/// Fill `cdf` (one longer than `weights`) with the running sums of `weights` divided by their
/// total (a uniform distribution when they sum to 0); returns the total.
fn cumulate(weights: impl Iterator<Item = f64>, cdf: &mut [f64]) -> f64 {
    let n = cdf.len() - 1;
    cdf[0] = 0.0;
    for (k, w) in weights.enumerate() {
        cdf[k + 1] = cdf[k] + w;
    }
    let sum = cdf[n];
    for (k, c) in cdf.iter_mut().enumerate() {
        *c = if sum > 0.0 {
            *c / sum
        } else {
            k as f64 / n as f64
        };
    }
    cdf[n] = 1.0;
    sum
}

/// The bin of `u` in a normalised cdf that has weight (never a bin of zero weight), and the
/// position of `u` within it, in [0, 1).
#[inline]
fn pick(cdf: &[f64], u: f64) -> (usize, f64) {
    let n = cdf.len() - 1;
    // u = 1 (the end of the last bin that has weight) is allowed too.
    let k = if u < 1.0 {
        cdf.partition_point(|&c| c <= u)
    } else {
        cdf.partition_point(|&c| c < 1.0)
    };
    let k = k.clamp(1, n) - 1;
    let width = cdf[k + 1] - cdf[k];
    let t = if width > 0.0 {
        // Kept off the bin's far edge, which rounding could move into the next bin.
        ((u - cdf[k]) / width).clamp(0.0, 1.0 - 1e-7)
    } else {
        0.5
    };
    (k, t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    fn gradient_map(w: usize, h: usize) -> EnvMap {
        let px = (0..w * h)
            .map(|k| {
                let (x, y) = (k % w, k / w);
                Spectrum::new(
                    1.0 + x as f64,
                    0.5 + y as f64,
                    if x == 3 { 0.0 } else { 2.0 },
                )
            })
            .collect();
        EnvMap::from_pixels(w, h, px, "test").unwrap()
    }

    #[test]
    fn a_pixel_centre_falls_in_its_pixel_and_the_orientation_is_documented() {
        let m = gradient_map(16, 8);
        for y in 0..8 {
            for x in 0..16 {
                assert_eq!(m.pixel_of(m.pixel_centre(x, y)), (x, y));
            }
        }
        // straight up is the top row; ahead of the camera (−z) the centre; +x its right half
        assert_eq!(m.pixel_of(DVec3::Y).1, 0);
        assert_eq!(m.pixel_of(-DVec3::Y).1, 7);
        assert_eq!(m.pixel_of(-DVec3::Z), (8, 4));
        assert_eq!(m.pixel_of(DVec3::X), (12, 4));
        assert_eq!(m.pixel_of(-DVec3::X), (4, 4));
        assert_eq!(m.pixel_of(DVec3::new(1e-9, 0.0, 1.0)).0, 15);
    }

    /// Every drawn direction has the density `pdf` gives it, and the radiance of its pixel.
    #[test]
    fn samples_carry_the_pdf_and_radiance_of_their_direction() {
        let m = gradient_map(16, 8);
        let mut rng = crate::stream::for_check(1, 2, 3);
        for _ in 0..20_000 {
            let s = m.sample(crate::stream::uniform_pair(&mut rng)).unwrap();
            assert!((s.direction.length() - 1.0).abs() < 1e-12);
            let rel = (s.pdf - m.pdf(s.direction)).abs() / s.pdf;
            assert!(rel < 1e-12, "{s:?}");
            assert_eq!(s.radiance, m.radiance(s.direction));
        }
    }

    /// The histogram of drawn pixels follows mean(L)·Ω / total (a χ²-like bound per pixel).
    #[test]
    fn pixels_are_drawn_in_proportion_to_radiance_times_solid_angle() {
        let m = gradient_map(16, 8);
        let n = 400_000;
        let mut count = vec![0usize; 16 * 8];
        let mut rng = crate::stream::for_check(4, 5, 6);
        for _ in 0..n {
            let s = m.sample([rng.gen(), rng.gen()]).unwrap();
            let (x, y) = m.pixel_of(s.direction);
            count[y * 16 + x] += 1;
        }
        let mut sum_p = 0.0;
        for y in 0..8 {
            for x in 0..16 {
                let p = m.pixels[y * 16 + x].mean() / m.total * m.pixel_solid_angle(y);
                sum_p += p;
                let expect = p * n as f64;
                let got = count[y * 16 + x] as f64;
                assert!((got - expect).abs() <= 5.0 * expect.sqrt() + 1.0, "{x} {y}");
            }
        }
        assert!((sum_p - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_black_map_draws_nothing_and_zero_weight_pixels_are_never_drawn() {
        let black = EnvMap::from_pixels(4, 2, vec![Spectrum::ZERO; 8], "b").unwrap();
        assert!(black.sample([0.3, 0.7]).is_none());
        assert_eq!(black.pdf(DVec3::Z), 0.0);
        let mut px = vec![Spectrum::ZERO; 8];
        px[5] = Spectrum::ONE;
        let one = EnvMap::from_pixels(4, 2, px, "one").unwrap();
        for u in [
            [0.0, 0.0],
            [0.999_999, 0.999_999],
            [0.5, 0.0],
            [0.0, 1.0],
            [1.0, 1.0],
        ] {
            let s = one.sample(u).unwrap();
            assert_eq!(one.pixel_of(s.direction), (1, 1), "{u:?}");
        }
    }

    #[test]
    fn bad_maps_are_refused_with_the_pixel() {
        let mut px = vec![Spectrum::ONE; 8];
        px[6] = Spectrum::new(1.0, f64::NAN, 0.0);
        let e = EnvMap::from_pixels(4, 2, px, "m.exr")
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.exr") && e.contains("(2, 1)"), "{e}");
        px = vec![Spectrum::ONE; 8];
        px[0] = Spectrum::splat(-1.0);
        assert!(EnvMap::from_pixels(4, 2, px, "m").is_err());
        assert!(EnvMap::from_pixels(0, 2, vec![], "m").is_err());
        assert!(EnvMap::from_pixels(1 << 13, 1 << 13, vec![], "m").is_err());
        assert!(EnvMap::from_pixels(2, 2, vec![Spectrum::ONE; 3], "m").is_err());
    }
}
