//! `bbm plot` (BBM's plotBsdf): eval, pdf or samples of a BSDF for one view direction, as a
//! latitude-longitude image.
//!
//! Pixel (x, y) covers φ ∈ 2π[x, x + 1)/width and θ ∈ π[y, y + 1)/height; the top row is
//! θ = 0 (the normal). Jittered directions are φ = 2π(x + ξ₁)/width, θ = π(y + ξ₂)/height.
//!
//! - `eval`: the mean over `samples` jittered ω of eval(ω, view) · cos θ_ω (|cos θ_ω| for a
//!   model with transmission, whose lower half is its refracted lobe).
//! - `pdf`: the mean over `samples` jittered ω of pdf(ω, view) · 2π² sin θ_ω/(width · height),
//!   a Monte Carlo estimate of the pdf's integral over the pixel (its probability).
//! - `sample`: samples · width · height draws of sample(view, ξ), each adding
//!   1/(width · height · samples) to the pixel of its direction.
//! - `mask_zero` masks what lies below the horizon to zero (BBM's documentation): directions
//!   with z ≤ 0 add nothing, in every mode; in `sample` mode draws whose pdf is ≤ ε (BBM's
//!   epsilon, as BBM's code does) are left out as well. For a model whose sampling and pdf
//!   agree, the `pdf` and `sample` images agree up to noise.
//!
//! Every value is multiplied by `scale`. Randomness: one xoshiro256++ stream per image row
//! (eval, pdf) or per chunk of [`PLOT_SAMPLE_UNIT`] draws (sample), seeded from the run's seed
//! and the unit's index ([`crate::stream::for_plot`]); sample counts are integers summed
//! exactly, so the image is bit-identical for any number of threads. The model is asked in
//! batches: `eval_batch` / `pdf_batch` of up to [`PLOT_UNIT_QUERIES`] queries (units of whole
//! rows), `sample_batch` per chunk of draws.

use crate::bsdf::{Bsdf, Component, TransportMode};
use crate::error::{Error, Result};
use crate::image::{Image, ImageFormat};
use crate::limits::MAX_PLOT_QUERIES;
use crate::math::small_angle::{AngleBase, SMALL_ANGLE};
use crate::math::{spherical, DVec3, EPS};
use crate::stream::{MIN_IMAGE_UNITS, PLOT_SAMPLE_UNIT, PLOT_UNIT_QUERIES};
use crate::tools::progress::Progress;
use crate::tools::scratch::{with_scratch, Scratch};
use crate::tools::watch::counted;
use crate::tools::Context;
use rayon::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};
use std::path::PathBuf;

/// What to plot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotKind {
    /// eval(ω, view) · cos θ_ω
    Eval,
    /// pdf(ω, view) times the pixel's solid angle
    Pdf,
    /// a histogram of sample(view, ξ)
    Sample,
}

impl PlotKind {
    pub fn name(self) -> &'static str {
        match self {
            PlotKind::Eval => "eval",
            PlotKind::Pdf => "pdf",
            PlotKind::Sample => "sample",
        }
    }
}

/// Options of a plot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlotOptions {
    pub kind: PlotKind,
    pub width: usize,
    pub height: usize,
    /// Unit view direction (`out`), local frame.
    pub view: DVec3,
    /// Samples per pixel (≥ 1).
    pub samples: u64,
    pub scale: f64,
    pub mask_zero: bool,
    pub seed: u64,
}

impl PlotOptions {
    /// BBM's defaults for a given kind.
    pub fn new(kind: PlotKind) -> PlotOptions {
        PlotOptions {
            kind,
            width: 512,
            height: 256,
            view: DVec3::Z,
            samples: 1,
            scale: 1.0,
            mask_zero: false,
            seed: DEFAULT_SEED,
        }
    }

    /// Check the options before any work: the size, at least one sample, a finite scale and
    /// at most [`MAX_PLOT_QUERIES`] BSDF queries.
    pub fn validate(&self) -> Result<()> {
        crate::image::check_size(self.width, self.height)?;
        if self.samples == 0 {
            return Err(Error::Usage("--samples must be at least 1".into()));
        }
        if !self.scale.is_finite() {
            return Err(Error::Usage(format!(
                "--scale must be finite, got {}",
                self.scale
            )));
        }
        check_plot_work(self.samples, self.width, self.height)
    }
}

/// Refuse a plot of more than [`MAX_PLOT_QUERIES`] BSDF queries.
fn check_plot_work(samples: u64, width: usize, height: usize) -> Result<()> {
    let queries = samples
        .checked_mul(width as u64)
        .and_then(|n| n.checked_mul(height as u64));
    match queries {
        Some(q) if q <= MAX_PLOT_QUERIES => Ok(()),
        _ => Err(Error::Usage(format!(
            "--samples {samples} for a {width} x {height} plot makes {} BSDF queries, more \
             than the {MAX_PLOT_QUERIES} bbm runs in one plot; use fewer samples or a \
             smaller image",
            queries.map_or("over 1.8e19".to_string(), |q| format!("{q}"))
        ))),
    }
}

/// A validated `plot` run.
#[derive(Clone, Debug)]
pub struct PlotConfig {
    pub bsdf: String,
    pub output: PathBuf,
    pub format: ImageFormat,
    /// How a PNG or PPM shows the values.
    pub display: crate::image::DisplayOptions,
    pub options: PlotOptions,
    /// A negative or non-finite BSDF value is an error (else a warning), `--strict`.
    pub strict: bool,
}

/// The seed used when `--seed` is not given.
pub const DEFAULT_SEED: u64 = 1;

/// Stream purposes (kept apart so that different uses of one seed never share numbers).
pub const STREAM_PLOT_ROWS: u64 = 1;
pub const STREAM_PLOT_SAMPLES: u64 = 2;

/// Plot a BSDF.
pub fn plot(bsdf: &dyn Bsdf, o: &PlotOptions, progress: &Progress) -> Image {
    let mut img = Image::new(o.width, o.height);
    if o.width == 0 || o.height == 0 || o.samples == 0 {
        return img;
    }
    match o.kind {
        PlotKind::Eval | PlotKind::Pdf => plot_pixels(bsdf, o, &mut img, progress),
        PlotKind::Sample => plot_samples(bsdf, o, &mut img, progress),
    }
    img.scale(o.scale);
    img
}

/// The number of units a progress bar for this plot counts.
pub fn progress_units(o: &PlotOptions) -> u64 {
    match o.kind {
        PlotKind::Eval | PlotKind::Pdf => o.height as u64,
        PlotKind::Sample => total_draws(o).div_ceil(PLOT_SAMPLE_UNIT),
    }
}

fn total_draws(o: &PlotOptions) -> u64 {
    o.samples
        .saturating_mul(o.width as u64)
        .saturating_mul(o.height as u64)
}

fn plot_pixels(bsdf: &dyn Bsdf, o: &PlotOptions, img: &mut Image, progress: &Progress) {
    let w = o.width;
    let per_row = (w as u64).saturating_mul(o.samples);
    // A unit of rows asks in batches of [`Bsdf::preferred_batch`].
    let rows = ((PLOT_UNIT_QUERIES as u64 / per_row.max(1)) as usize)
        .min(o.height / MIN_IMAGE_UNITS)
        .max(1);
    img.pixels_mut()
        .par_chunks_mut(w * rows)
        .enumerate()
        .for_each(|(u, block)| {
            plot_rows(bsdf, o, u * rows, block);
            progress.inc((block.len() / w) as u64);
        });
}

/// The jittered queries of one unit of rows, asked in batches of [`PLOT_UNIT_QUERIES`] and summed
/// per pixel in sample order (the same sums as one query at a time). The queries live in the
/// thread's scratch vectors: pixel in `idx`, direction in `wi`, sin θ in `p2`.
struct Batch<'a> {
    bsdf: &'a dyn Bsdf,
    o: &'a PlotOptions,
    s: &'a mut Scratch,
    /// The unit's pixels, summed into (zero at the start).
    sums: &'a mut [[f64; 3]],
    /// Queries per batch call: what the model prefers, at most [`PLOT_UNIT_QUERIES`].
    size: usize,
}

impl Batch<'_> {
    fn push(&mut self, pixel: usize, dir: DVec3, sin_theta: f64) {
        self.s.idx.push(pixel);
        self.s.wi.push(dir);
        self.s.p2.push(sin_theta);
        if self.s.idx.len() >= self.size {
            self.flush();
        }
    }
    fn flush(&mut self) {
        let n = self.s.idx.len();
        if n == 0 {
            return;
        }
        let s = &mut *self.s;
        s.same_wo(self.o.view, n);
        match self.o.kind {
            PlotKind::Eval => {
                s.f.clear();
                s.f.resize(n, crate::Spectrum::ZERO);
                self.bsdf.eval_batch(
                    &s.wi,
                    &s.wo,
                    Component::ALL,
                    TransportMode::Radiance,
                    &mut s.f,
                );
                // A BTDF's lower half is transmission: its cosine is |cos θ|.
                let transmission = crate::registry::declared_transmission(self.bsdf);
                for ((&k, dir), v) in s.idx.iter().zip(&s.wi).zip(&s.f) {
                    let cos = if transmission { dir.z.abs() } else { dir.z };
                    for (sum, c) in self.sums[k].iter_mut().zip((*v * cos).0) {
                        *sum += c;
                    }
                }
            }
            _ => {
                let solid = 2.0 * PI * PI / (self.o.width as f64 * self.o.height as f64);
                s.p.clear();
                s.p.resize(n, 0.0);
                self.bsdf.pdf_batch(
                    &s.wi,
                    &s.wo,
                    Component::ALL,
                    TransportMode::Radiance,
                    &mut s.p,
                );
                for ((&k, &sin_theta), p) in s.idx.iter().zip(&s.p2).zip(&s.p) {
                    let v = p * solid * sin_theta.abs();
                    for sum in &mut self.sums[k] {
                        *sum += v;
                    }
                }
            }
        }
        s.idx.clear();
        s.wi.clear();
        s.p2.clear();
    }
}

/// The jittered directions of the pixels of a plot: φ = 2π(x + ξ₁)/width and
/// θ = π(y + ξ₂)/height, from the sine and cosine of each pixel's corner and the small angles
/// 2πξ₁/width, πξ₂/height ([`crate::math::small_angle`]: no sin_cos per query) when the
/// pixels are at most [`SMALL_ANGLE`] wide, else by sin_cos.
struct PixelAngles {
    phi: Vec<AngleBase>,
    dphi: f64,
    dtheta: f64,
    small: bool,
}

impl PixelAngles {
    fn new(w: usize, h: usize) -> PixelAngles {
        let dphi = 2.0 * PI / w as f64;
        let dtheta = PI / h as f64;
        let small = dphi <= SMALL_ANGLE && dtheta <= SMALL_ANGLE;
        let phi = if small {
            (0..w).map(|x| AngleBase::new(dphi * x as f64)).collect()
        } else {
            vec![]
        };
        PixelAngles {
            phi,
            dphi,
            dtheta,
            small,
        }
    }

    /// (direction, sin θ) of pixel (x, y) at the jitter (ξ₁, ξ₂), with `row` = the base of y.
    #[inline]
    fn direction(&self, x: usize, y: usize, row: &AngleBase, xi: [f64; 2]) -> (DVec3, f64) {
        let ((sp, cp), (st, ct)) = if self.small {
            (
                self.phi[x].sin_cos_plus(self.dphi * xi[0]),
                row.sin_cos_plus(self.dtheta * xi[1]),
            )
        } else {
            (
                (self.dphi * (x as f64 + xi[0])).sin_cos(),
                (self.dtheta * (y as f64 + xi[1])).sin_cos(),
            )
        };
        (DVec3::new(cp * st, sp * st, ct), st)
    }
}

/// Plot the rows from `y0` on into `block` (whole rows), each row with its own stream.
fn plot_rows(bsdf: &dyn Bsdf, o: &PlotOptions, y0: usize, block: &mut [[f64; 3]]) {
    // The image is fresh zeroed memory: writing it before the sums read it faults its pages
    // in once, as writable; a first read would map the shared zero page and the first write
    // then replace it, flushing every other core's TLB (a fifth of a short plot's time).
    block.fill([0.0; 3]);
    let angles = PixelAngles::new(o.width, o.height);
    with_scratch(|s| {
        // The scratch holds whatever its last user left.
        s.idx.clear();
        s.wi.clear();
        s.p2.clear();
        let mut batch = Batch {
            bsdf,
            o,
            s,
            sums: block,
            size: bsdf.preferred_batch().clamp(64, PLOT_UNIT_QUERIES),
        };
        for row in 0..batch.sums.len() / o.width {
            let y = y0 + row;
            let base = AngleBase::new(angles.dtheta * y as f64);
            let mut rng = crate::stream::for_plot(o.seed, STREAM_PLOT_ROWS, y as u64);
            for x in 0..o.width {
                for _ in 0..o.samples {
                    let xi = crate::stream::uniform_pair(&mut rng);
                    let (dir, sin_theta) = angles.direction(x, y, &base, xi);
                    if o.mask_zero && dir.z <= 0.0 {
                        continue;
                    }
                    batch.push(row * o.width + x, dir, sin_theta);
                }
            }
        }
        batch.flush();
    });
    for px in block.iter_mut() {
        *px = px.map(|s| s / o.samples as f64);
    }
}

/// n zeros written to fresh memory. `vec![0; n]` maps the zero page lazily, so the
/// histogram's first increment of each page faults twice and flushes every other core's TLB
/// (a fifth of the sample plot's time); written zeros fault once, as writable pages.
fn written_zeros(n: usize) -> Vec<u64> {
    let mut v = vec![1; n]; // not calloc'd
    v.fill(0);
    v
}

fn plot_samples(bsdf: &dyn Bsdf, o: &PlotOptions, img: &mut Image, progress: &Progress) {
    let (w, h) = (o.width, o.height);
    let total = total_draws(o);
    let chunks = total.div_ceil(PLOT_SAMPLE_UNIT);
    // One histogram per worker: rayon splits the chunks into at most `threads` runs (each at
    // least chunks / threads long), and the runs' histograms are added into one another, so
    // the plot holds at most `threads` histograms, as the memory estimate says
    // ([`sample_histograms`]). Left to split freely, rayon made one per stolen piece.
    // (A usize range: rayon splits only those by length; a plot has at most 2^36 / unit.)
    let runs = rayon::current_num_threads().max(1);
    let chunks = chunks as usize;
    let counts = (0..chunks)
        .into_par_iter()
        .with_min_len(chunks.div_ceil(runs).max(1))
        .fold(
            || written_zeros(w * h),
            |mut hist, chunk| {
                let chunk = chunk as u64;
                let mut rng = crate::stream::for_plot(o.seed, STREAM_PLOT_SAMPLES, chunk);
                let start = chunk * PLOT_SAMPLE_UNIT;
                let n = ((start + PLOT_SAMPLE_UNIT).min(total) - start) as usize;
                with_scratch(|sc| {
                    sc.uniforms(&mut rng, n);
                    sc.same_wo(o.view, n);
                    sc.s.clear();
                    sc.s.resize(n, None);
                    bsdf.sample_batch(
                        &sc.wo,
                        &sc.u,
                        Component::ALL,
                        TransportMode::Radiance,
                        &mut sc.s,
                    );
                    // The bins first, then the counts in a loop of their own: the counter
                    // array is larger than L2, and its misses overlap there.
                    sc.idx.clear();
                    for s in sc.s.iter().flatten() {
                        let masked = o.mask_zero
                            && (s.pdf.partial_cmp(&EPS) != Some(std::cmp::Ordering::Greater)
                                || s.direction.z <= 0.0);
                        if masked || !s.direction.is_finite() {
                            continue;
                        }
                        let (x, y) = pixel_of_fast(s.direction, w, h);
                        sc.idx.push(y * w + x);
                    }
                    for &k in &sc.idx {
                        hist[k] += 1;
                    }
                });
                progress.inc(1);
                hist
            },
        )
        .reduce_with(|mut a, b| {
            for (x, y) in a.iter_mut().zip(b) {
                *x += y;
            }
            a
        })
        .unwrap_or_else(|| written_zeros(w * h));
    let unit = 1.0 / total as f64;
    for (px, c) in img.pixels_mut().iter_mut().zip(counts) {
        *px = [c as f64 * unit; 3];
    }
}

/// The most sample-count histograms (of `width × height` u64) a sample plot on `threads`
/// workers holds at once: one per worker (see `plot_samples`).
pub fn sample_histograms(threads: usize) -> u64 {
    threads.max(1) as u64
}

/// The pixel of a direction (θ and φ clamped into the image).
#[inline]
pub fn pixel_of(d: DVec3, w: usize, h: usize) -> (usize, usize) {
    let phi = spherical::phi(d);
    let theta = spherical::theta(d);
    let x = ((phi / (2.0 * PI) * w as f64) as usize).min(w - 1);
    let y = ((theta / PI * h as f64) as usize).min(h - 1);
    (x, y)
}

/// atan(t) for t ∈ [0, 1] to 1.6e-9 absolute: t·P(t²) with P the degree-9 Chebyshev fit of
/// atan(√s)/√s on [0, 1] (error 2.8e-9 relative).
#[inline]
fn atan_approx(t: f64) -> f64 {
    const C: [f64; 10] = [
        -1.701_170_064_068_597_2e-3,
        1.048_764_925_494_930_6e-2,
        -3.035_186_478_578_117_1e-2,
        5.708_955_593_030_619e-2,
        -8.349_724_968_301_601e-2,
        1.093_234_150_130_309_3e-1,
        -1.426_001_608_282_090_5e-1,
        1.999_807_528_114_871_4e-1,
        -3.333_327_629_198_255e-1,
        9.999_999_971_605_454e-1,
    ];
    let s = t * t;
    t * C.iter().fold(0.0, |p, &c| p * s + c)
}

/// The angle of (x, y) in [0, 2π) to ~2e-9 (NaN for the origin).
#[inline]
fn atan2_approx(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let a = if ay <= ax {
        atan_approx(ay / ax)
    } else {
        FRAC_PI_2 - atan_approx(ax / ay)
    };
    let a = if x < 0.0 { PI - a } else { a };
    if y < 0.0 {
        2.0 * PI - a
    } else {
        a
    }
}

/// How far (radians) a guessed angle must be from a bin edge for its bin to be
/// [`pixel_of`]'s: 50 times the guess's error, and far above pixel_of's rounding.
const BIN_GUARD: f64 = 1e-7;

/// The bin of an angle guess `a` among `n` bins of `per_radian` bins a radian, or `None`
/// within [`BIN_GUARD`] of an edge (or NaN).
#[inline]
fn bin_away_from_edges(a: f64, per_radian: f64, n: usize) -> Option<usize> {
    let p = a * per_radian;
    // A saturating cast, not floor (a libm call without SSE4.1): a negative p (or NaN) gets
    // i = 0 and a fraction outside the guard.
    let i = p as usize;
    let (f, g) = (p - i as f64, BIN_GUARD * per_radian);
    (f > g && f < 1.0 - g && i < n).then_some(i)
}

/// [`pixel_of`] without atan2 and asin: the bins of polynomial guesses of φ and θ, which are
/// pixel_of's wherever the guesses lie farther from a bin edge than their error; near an edge
/// (a fraction 2e-7/(bin width) of the directions), and for a vector that is not of unit
/// length, pixel_of itself.
#[inline]
pub fn pixel_of_fast(d: DVec3, w: usize, h: usize) -> (usize, usize) {
    let rho2 = d.x * d.x + d.y * d.y;
    if (rho2 + d.z * d.z - 1.0).abs() <= 1e-12 {
        let x = bin_away_from_edges(atan2_approx(d.y, d.x), w as f64 / (2.0 * PI), w);
        let y = bin_away_from_edges(atan2_approx(rho2.sqrt(), d.z), h as f64 / PI, h);
        if let (Some(x), Some(y)) = (x, y) {
            return (x, y);
        }
    }
    pixel_of(d, w, h)
}

/// Run `plot`: load the BSDF, plot, write the image.
pub fn run(cfg: &PlotConfig, ctx: &Context) -> Result<()> {
    let imported = ctx.load_bsdf(&cfg.bsdf)?;
    let mut o = cfg.options;
    o.seed = ctx.seed;
    let progress = Progress::new(progress_units(&o), o.kind.name(), ctx.quiet);
    let (img, tally) = counted(imported.bsdf.as_ref(), |b| plot(b, &o, &progress));
    progress.finish();
    if cfg.strict && !tally.clean() {
        return Err(tally.strict_error("plot"));
    }
    let shown = crate::image::write_output(
        &cfg.output,
        cfg.format,
        &img,
        &cfg.display,
        crate::image::Layout::LatLong,
    )?;
    crate::tools::render::warn_invalid(&tally, "plot");
    if !ctx.quiet {
        let v = o.view;
        crate::console::note(format_args!(
            "plotted {} of {} from [{}, {}, {}] to {} ({} x {}, {} samples per pixel{}){}",
            o.kind.name(),
            imported.bsdf,
            v.x,
            v.y,
            v.z,
            cfg.output.display(),
            o.width,
            o.height,
            o.samples,
            if o.mask_zero {
                ", lower hemisphere masked"
            } else {
                ""
            },
            crate::tools::render::display_note(shown.as_deref())
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// pixel_of_fast bins every direction as pixel_of does: random ones, ones at and next to
    /// the bin edges (in φ and θ, a few ulps and a guard band away), the poles, the lower
    /// hemisphere, non-unit vectors; and the guess is as accurate as its guard assumes.
    #[test]
    fn fast_pixel_of_equals_pixel_of() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut dirs = vec![
            DVec3::Z,
            -DVec3::Z,
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
        ];
        dirs.extend([DVec3::new(1.0, 1e-300, 1e-300), DVec3::new(0.3, 0.2, 2.0)]);
        let (w, h) = (512, 256);
        for _ in 0..200_000 {
            let u: [f64; 2] = [rng.gen(), rng.gen()];
            dirs.push(crate::math::warp::uniform_sphere(u));
        }
        for k in 0..=w {
            for t in [0.5f64, 7.25, 90.0, 179.5] {
                let phi = 2.0 * PI * k as f64 / w as f64;
                for e in [0.0, 1e-15, -1e-15, 1e-12, -1e-12, 3e-8, -3e-8, 1e-7, -1e-7] {
                    dirs.push(spherical::from_angles(phi + e, t.to_radians()));
                }
            }
        }
        for k in 0..=h {
            let theta = PI * k as f64 / h as f64;
            for e in [0.0, 2e-16, -2e-16, 1e-12, -1e-12, 3e-8, -3e-8, 1e-7, -1e-7] {
                dirs.push(spherical::from_angles(1.0 + k as f64, theta + e));
            }
        }
        for d in dirs {
            assert_eq!(pixel_of_fast(d, w, h), pixel_of(d, w, h), "{d}");
            assert_eq!(pixel_of_fast(d, 7, 3), pixel_of(d, 7, 3), "{d}");
        }
        let mut worst = 0.0f64;
        for k in 0..=100_000 {
            let t = k as f64 / 100_000.0;
            worst = worst.max((atan_approx(t) - t.atan()).abs());
            let a = 7.0 * t;
            let want = a.sin().atan2(a.cos()).rem_euclid(2.0 * PI);
            let d = (atan2_approx(a.sin(), a.cos()) - want).abs();
            worst = worst.max(d.min(2.0 * PI - d));
        }
        assert!(worst < BIN_GUARD / 20.0, "{worst:e}");
    }

    /// A plot does not depend on what the thread's scratch vectors held before (here a
    /// render's leftovers): the same bits as on a fresh thread.
    #[test]
    fn plots_ignore_leftover_scratch() {
        let b = crate::parse_bsdf("GGX(roughness = 0.3)").unwrap();
        let mut o = PlotOptions::new(PlotKind::Eval);
        (o.width, o.height, o.samples) = (64, 32, 3);
        let fresh = std::thread::scope(|t| {
            t.spawn(|| plot(b.as_ref(), &o, &Progress::hidden()))
                .join()
                .unwrap()
        });
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let after = pool.install(|| {
            let r = crate::tools::render::RenderOptions::default();
            crate::tools::render::render_sphere(b.as_ref(), &r, &Progress::hidden());
            plot(b.as_ref(), &o, &Progress::hidden())
        });
        assert!(fresh.pixels() == after.pixels());
    }

    #[test]
    fn pixel_of_is_the_inverse_of_the_jitter() {
        let (w, h) = (16, 8);
        for y in 0..h {
            for x in 0..w {
                let phi = 2.0 * PI * (x as f64 + 0.5) / w as f64;
                let theta = PI * (y as f64 + 0.5) / h as f64;
                assert_eq!(pixel_of(spherical::from_angles(phi, theta), w, h), (x, y));
            }
        }
        // the poles clamp into the image
        assert_eq!(pixel_of(-DVec3::Z, w, h).1, h - 1);
        assert_eq!(pixel_of(DVec3::Z, w, h).1, 0);
    }

    #[test]
    fn lambertian_pdf_plot_integrates_to_one_and_matches_samples() {
        let b = crate::parse_bsdf("Lambertian()").unwrap();
        let mut o = PlotOptions::new(PlotKind::Pdf);
        o.width = 8;
        o.height = 8;
        o.samples = 1024;
        let pdf = plot(b.as_ref(), &o, &Progress::hidden());
        let total: f64 = pdf.pixels().iter().map(|p| p[0]).sum();
        assert!((total - 1.0).abs() < 0.01, "{total}");
        // lower hemisphere rows (θ > π/2) are zero
        for x in 0..8 {
            assert_eq!(pdf.get(x, 6), [0.0; 3]);
        }
        o.kind = PlotKind::Sample;
        o.samples = 4096;
        let smp = plot(b.as_ref(), &o, &Progress::hidden());
        let total: f64 = smp.pixels().iter().map(|p| p[0]).sum();
        assert!((total - 1.0).abs() < 1e-12, "{total}");
        // exact per-row probability of cosine sampling: sin²θ₁ − sin²θ₀ spread over 8 pixels
        for y in 0..4 {
            let (t0, t1) = (PI * y as f64 / 8.0, PI * (y + 1) as f64 / 8.0);
            let want = (t1.sin().powi(2) - t0.sin().powi(2)) / 8.0;
            for x in 0..8 {
                let (p, s) = (pdf.get(x, y)[0], smp.get(x, y)[0]);
                assert!(
                    (p - want).abs() < 0.03 * want + 1e-4,
                    "pdf {x},{y} {p} {want}"
                );
                assert!(
                    (s - want).abs() < 0.1 * want + 1e-3,
                    "sample {x},{y} {s} {want}"
                );
            }
        }
    }

    /// A model that is 1 everywhere and samples the uniform sphere (so half its samples lie
    /// below the horizon).
    #[derive(Debug)]
    struct Everywhere;
    impl Bsdf for Everywhere {
        fn name(&self) -> &'static str {
            "Everywhere"
        }
        fn param_values(&self) -> Vec<crate::params::ParamValue> {
            vec![]
        }
        fn eval(&self, _: DVec3, _: DVec3, _: Component, _: TransportMode) -> crate::Spectrum {
            crate::Spectrum::ONE
        }
        fn sample(
            &self,
            _: DVec3,
            u: [f64; 2],
            _: Component,
            _: TransportMode,
        ) -> Option<crate::BsdfSample> {
            Some(crate::BsdfSample {
                direction: crate::math::warp::uniform_sphere(u),
                pdf: crate::math::warp::UNIFORM_SPHERE_PDF,
                component: Component::DIFFUSE,
            })
        }
        fn pdf(&self, _: DVec3, _: DVec3, _: Component, _: TransportMode) -> f64 {
            crate::math::warp::UNIFORM_SPHERE_PDF
        }
        fn reflectance(&self, _: DVec3, _: Component, _: TransportMode) -> crate::Spectrum {
            crate::Spectrum::ONE
        }
    }

    #[test]
    fn a_dielectric_plots_its_refracted_lobe_in_the_lower_half() {
        // View at θ = 32°, φ = 0: refraction into η = 1.5 leaves at θ = 180° − 20.7° behind
        // (φ = 180°); the eval plot there is positive (|cos θ|), and it matches the pdf plot's
        // mass below the horizon with sampling.
        let b = crate::parse_bsdf("WalterDielectric(roughness = 0.1, eta = 1.5)").unwrap();
        let mut o = PlotOptions::new(PlotKind::Eval);
        (o.width, o.height, o.samples) = (64, 32, 4);
        o.view = DVec3::new(0.53, 0.0, 0.848).normalize();
        let img = plot(b.as_ref(), &o, &Progress::hidden());
        assert!(img.pixels().iter().all(|p| p[0] >= 0.0));
        let (mut best, mut at) = (0.0, (0, 0));
        for y in 16..32 {
            for x in 0..64 {
                if img.get(x, y)[0] > best {
                    (best, at) = (img.get(x, y)[0], (x, y));
                }
            }
        }
        // Pixel row of θ = 159.3° (32 rows over 180°) and column of φ = 180°.
        assert!(
            best > 0.0 && at.1 == 28 && (at.0 as i64 - 32).abs() <= 1,
            "{at:?}"
        );
        o.kind = PlotKind::Sample;
        let s = plot(b.as_ref(), &o, &Progress::hidden());
        let lower: f64 = (16..32)
            .flat_map(|y| (0..64).map(move |x| (x, y)))
            .map(|(x, y)| s.get(x, y)[0])
            .sum();
        assert!(lower > 0.8, "sampled mass below the horizon {lower}");
    }

    #[test]
    fn mask_zero_masks_the_lower_hemisphere_in_every_mode() {
        for kind in [PlotKind::Eval, PlotKind::Pdf, PlotKind::Sample] {
            let mut o = PlotOptions::new(kind);
            o.width = 8;
            o.height = 8;
            o.samples = 64;
            let open = plot(&Everywhere, &o, &Progress::hidden());
            o.mask_zero = true;
            let masked = plot(&Everywhere, &o, &Progress::hidden());
            for y in 4..8 {
                for x in 0..8 {
                    assert_ne!(open.get(x, y)[0], 0.0, "{kind:?} unmasked ({x}, {y})");
                    assert_eq!(masked.get(x, y), [0.0; 3], "{kind:?} masked ({x}, {y})");
                }
            }
            for x in 0..8 {
                assert!(masked.get(x, 1)[0] > 0.0, "{kind:?}: upper half kept");
            }
        }
    }

    #[test]
    fn eval_plot_of_lambertian_is_albedo_cos_over_pi() {
        let b = crate::parse_bsdf("Lambertian(albedo = 0.6)").unwrap();
        let mut o = PlotOptions::new(PlotKind::Eval);
        o.width = 4;
        o.height = 4;
        o.samples = 20000;
        o.scale = 2.0;
        let img = plot(b.as_ref(), &o, &Progress::hidden());
        // mean of cos θ over θ ∈ [0, π/4) uniformly is sin(π/4)/(π/4)
        let want = 2.0 * 0.6 / PI * (PI / 4.0).sin() / (PI / 4.0);
        assert!(
            (img.get(1, 0)[1] - want).abs() < 0.01 * want,
            "{:?}",
            img.get(1, 0)
        );
        assert_eq!(img.get(2, 3), [0.0; 3]);
    }
}
