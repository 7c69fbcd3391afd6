//! `bbm render-sphere` (BBM's renderSphere): a sphere seen along −z by an orthographic camera,
//! lit by a directional light.
//!
//! Geometry. Camera space: x right, y up, z toward the viewer. The sphere has radius
//! r = min(width, height)/2 and centre c = (⌊width/2⌋, ⌊height/2⌋) in pixel units. Pixel
//! (x, y) (integer indices, y = 0 the top row) sees the sphere point with normal
//! n = ((x − c.x)/r, (c.y − y)/r, √(1 − n.x² − n.y²)); pixels with n.x² + n.y² ≥ 1 are
//! background (0). Like BBM, the pixel is sampled at its integer index, without a half-pixel
//! offset, so renders agree pixel by pixel with BBM's.
//!
//! Shading. With the Duff et al. 2017 frame of n, `in` = local(light) and `out` = local(view)
//! with view = (0, 0, 1); the pixel is eval(in, out) · |in.z| (radiance, all components).
//!
//! `light` is the direction *toward* the light in camera space (BBM's documentation). BBM's
//! code negates it and mirrors x; see docs/deviations.md ("render-sphere: light direction").

use crate::bsdf::{Bsdf, Component, TransportMode};
use crate::error::Result;
use crate::image::{Image, ImageFormat};
use crate::math::frame::Frame;
use crate::math::DVec3;
use crate::stream::{MIN_IMAGE_UNITS, RENDER_UNIT_PIXELS};
use crate::tools::progress::Progress;
use crate::tools::scratch::with_scratch;
use crate::tools::watch::{Tally, Watched};
use crate::tools::Context;
use rayon::prelude::*;
use std::path::PathBuf;

/// What to render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    pub width: usize,
    pub height: usize,
    /// Unit direction toward the light, camera space.
    pub light: DVec3,
}

impl RenderOptions {
    /// Check the options before any work: the image size.
    pub fn validate(&self) -> crate::error::Result<()> {
        crate::image::check_size(self.width, self.height)
    }
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 512,
            height: 512,
            light: DVec3::Z,
        }
    }
}

/// A validated `render-sphere` run.
#[derive(Clone, Debug)]
pub struct RenderConfig {
    /// The BSDF argument (string, `@FILE` or `FILE.fit:MATERIAL`).
    pub bsdf: String,
    pub output: PathBuf,
    pub format: ImageFormat,
    /// How a PNG or PPM shows the values.
    pub display: crate::image::DisplayOptions,
    pub options: RenderOptions,
    /// Light by an environment map instead of `options.light`.
    pub env: Option<EnvConfig>,
    /// A negative or non-finite BSDF value is an error (else a warning), `--strict`.
    pub strict: bool,
}

/// The sphere's normal (camera space) at pixel (x, y), or `None` for the background.
#[inline]
pub fn sphere_normal(x: usize, y: usize, width: usize, height: usize) -> Option<DVec3> {
    let r = width.min(height) as f64 / 2.0;
    let (cx, cy) = ((width / 2) as f64, (height / 2) as f64);
    let nx = (x as f64 - cx) / r;
    let ny = (cy - y as f64) / r;
    let len2 = nx * nx + ny * ny;
    (len2 < 1.0).then(|| DVec3::new(nx, ny, (1.0 - len2).sqrt()))
}

/// The shading directions (in, out) of a surface point with camera-space normal `n`.
#[inline]
fn shading_directions(n: DVec3, light: DVec3) -> (DVec3, DVec3) {
    let frame = Frame::from_normal(n);
    (frame.to_local(light), frame.to_local(DVec3::Z))
}

/// The shaded value of a surface point with camera-space normal `n`.
#[inline]
pub fn shade(bsdf: &dyn Bsdf, n: DVec3, light: DVec3) -> [f64; 3] {
    let (wi, wo) = shading_directions(n, light);
    let v = bsdf.eval(wi, wo, Component::ALL, TransportMode::Radiance) * wi.z.abs();
    v.0
}

/// Render the sphere (units of rows in parallel, one `eval_batch` per unit; no randomness, so
/// any thread count gives the same image).
pub fn render_sphere(bsdf: &dyn Bsdf, opts: &RenderOptions, progress: &Progress) -> Image {
    let (w, h) = (opts.width, opts.height);
    let mut img = Image::new(w, h);
    if w == 0 || h == 0 {
        return img;
    }
    let rows = (RENDER_UNIT_PIXELS / w).min(h / MIN_IMAGE_UNITS).max(1);
    img.pixels_mut()
        .par_chunks_mut(w * rows)
        .enumerate()
        .for_each(|(u, block)| {
            shade_rows(bsdf, opts, u * rows, block);
            progress.inc((block.len() / w) as u64);
        });
    img
}

/// Shade the rows from `y0` on into `block` (whole rows), with the thread's scratch vectors.
/// The normals are [`sphere_normal`]'s, with its divisions by r done once per column and row,
/// and a row's sphere pixels, an interval (n.x² + n.y² grows with |x − c.x| also in floating
/// point), get their directions in one loop that LLVM vectorises (packed sqrt and division
/// round as the scalar ones do: the same bits).
fn shade_rows(bsdf: &dyn Bsdf, opts: &RenderOptions, y0: usize, block: &mut [[f64; 3]]) {
    let (w, h) = (opts.width, opts.height);
    let r = w.min(h) as f64 / 2.0;
    let (cx, cy) = ((w / 2) as f64, (h / 2) as f64);
    with_scratch(|s| {
        s.idx.clear();
        s.wi.clear();
        s.wo.clear();
        s.p.clear();
        s.p.extend((0..w).map(|x| (x as f64 - cx) / r));
        for row in 0..block.len() / w {
            let ny = (cy - (y0 + row) as f64) / r;
            let inside = |nx: &f64| nx * nx + ny * ny < 1.0;
            let (Some(x0), Some(x1)) = (s.p.iter().position(inside), s.p.iter().rposition(inside))
            else {
                continue;
            };
            let start = s.wi.len();
            s.idx.extend(row * w + x0..=row * w + x1);
            s.wi.resize(start + x1 + 1 - x0, DVec3::ZERO);
            s.wo.resize(start + x1 + 1 - x0, DVec3::ZERO);
            let (wi, wo) = (&mut s.wi[start..], &mut s.wo[start..]);
            row_directions(&s.p[x0..=x1], ny, opts.light, wi, wo);
        }
        s.f.clear();
        s.f.resize(s.wi.len(), crate::Spectrum::ZERO);
        bsdf.eval_batch(
            &s.wi,
            &s.wo,
            Component::ALL,
            TransportMode::Radiance,
            &mut s.f,
        );
        for ((&k, v), i) in s.idx.iter().zip(&s.f).zip(&s.wi) {
            block[k] = (*v * i.z.abs()).0;
        }
    });
}

/// The shading directions of the sphere points with normals (nx[k], ny, √(1 − nx[k]² − ny²)),
/// all inside the disk.
#[inline(never)]
fn row_directions(nx: &[f64], ny: f64, light: DVec3, wi: &mut [DVec3], wo: &mut [DVec3]) {
    for ((&x, i), o) in nx.iter().zip(wi.iter_mut()).zip(wo.iter_mut()) {
        let z = (1.0 - (x * x + ny * ny)).sqrt();
        (*i, *o) = shading_directions(DVec3::new(x, ny, z), light);
    }
}

/// Pixels per block of rows (whole rows, at least one) when rendering straight to a file: a
/// block is one work unit, small enough to stay in cache and for the threads to finish
/// together.
pub const STREAM_BLOCK_PIXELS: usize = 1 << 12;

/// Render the sphere straight into a PFM file, without the image in memory: blocks of rows
/// from the bottom up (the file's order) go to the threads in that order, each shaded as
/// [`render_sphere`] shades a unit into a buffer reused from written blocks, and one writer
/// thread writes them in order as they are done, while the threads shade the next ones.
/// Blocks finish about in order (each thread takes the next one), so few wait. No
/// randomness: the same bytes as writing [`render_sphere`]'s image, for any thread count.
pub fn render_sphere_pfm(
    bsdf: &dyn Bsdf,
    opts: &RenderOptions,
    progress: &Progress,
    out: &mut (impl std::io::Write + Send),
) -> std::io::Result<()> {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let (w, h) = (opts.width, opts.height);
    crate::image::pfm::write_header(w, h, out)?;
    if w == 0 || h == 0 {
        return Ok(());
    }
    let rows = (STREAM_BLOCK_PIXELS / w).max(1);
    let blocks = h.div_ceil(rows);
    // Block k (from the bottom) holds the rows from `top(k)` to the bottom of the one before.
    let top = |k: usize| h.saturating_sub((k + 1) * rows);
    let spare = std::sync::Mutex::new(Vec::<Vec<[f64; 3]>>::new());
    let (next, failed) = (AtomicUsize::new(0), AtomicBool::new(false));
    let (done, ready) = std::sync::mpsc::channel::<(usize, Vec<[f64; 3]>)>();
    std::thread::scope(|scope| {
        let writer = std::thread::Builder::new()
            .name("bbm-writer".into())
            .spawn_scoped(scope, || {
                let result = write_in_order(ready, w, out, &spare);
                failed.store(result.is_err(), Ordering::Relaxed);
                result
            })?;
        rayon::broadcast(|_| {
            let done = done.clone();
            loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                if k >= blocks || failed.load(Ordering::Relaxed) {
                    break;
                }
                let y0 = top(k);
                let n = h - k * rows - y0;
                let mut pixels = spare
                    .lock()
                    .map(|mut s| s.pop())
                    .ok()
                    .flatten()
                    .unwrap_or_default();
                pixels.clear();
                pixels.resize(n * w, [0.0; 3]);
                shade_rows(bsdf, opts, y0, &mut pixels);
                progress.inc(n as u64);
                if done.send((k, pixels)).is_err() {
                    break; // the writer failed
                }
            }
        });
        drop(done);
        writer
            .join()
            .unwrap_or_else(|p| std::panic::resume_unwind(p))
    })
}

/// The writer of [`render_sphere_pfm`]: blocks as they come, written in the order of their
/// index, their buffers handed back for reuse.
fn write_in_order(
    ready: std::sync::mpsc::Receiver<(usize, Vec<[f64; 3]>)>,
    w: usize,
    out: &mut impl std::io::Write,
    spare: &std::sync::Mutex<Vec<Vec<[f64; 3]>>>,
) -> std::io::Result<()> {
    let mut waiting = std::collections::BTreeMap::new();
    let mut bytes = Vec::new();
    let mut next = 0;
    for (k, pixels) in ready {
        waiting.insert(k, pixels);
        while let Some(pixels) = waiting.remove(&next) {
            crate::image::pfm::encode_rows(&pixels, w, &mut bytes);
            out.write_all(&bytes)?;
            if let Ok(mut s) = spare.lock() {
                s.push(pixels);
            }
            next += 1;
        }
    }
    Ok(())
}

/// The environment light of a `render-sphere` run (rendered by `tools/render_env.rs`, which
/// stands above this file).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvConfig {
    pub source: crate::envmap::load::EnvSource,
    pub spp: u32,
}

/// Run `render-sphere` under the directional light (`cfg.env` is `None`; an environment-lit
/// render is `tools::render_env::run`): load the BSDF, render, write the image (a PFM file straight from the
/// render, block by block).
pub fn run(cfg: &RenderConfig, ctx: &Context) -> Result<()> {
    let imported = ctx.load_bsdf(&cfg.bsdf)?;
    let progress = Progress::new(cfg.options.height as u64, "render", ctx.quiet);
    let watched = Watched::counting(imported.bsdf.as_ref());
    let bsdf: &dyn Bsdf = &watched;
    // Strict: refused before the image is in place (the temporary file is removed).
    let refuse = |t: &Tally| (cfg.strict && !t.clean()).then(|| t.strict_error("render-sphere"));
    let shown = if cfg.format == ImageFormat::Pfm {
        let mut refused = None;
        let written = crate::image::write_atomic(&cfg.output, |f| {
            render_sphere_pfm(bsdf, &cfg.options, &progress, f)?;
            refused = refuse(&watched.tally());
            match &refused {
                Some(e) => Err(std::io::Error::other(e.to_string())),
                None => Ok(()),
            }
        });
        progress.finish();
        if let Some(e) = refused {
            return Err(e);
        }
        written?;
        None
    } else {
        let img = render_sphere(bsdf, &cfg.options, &progress);
        progress.finish();
        if let Some(e) = refuse(&watched.tally()) {
            return Err(e);
        }
        crate::image::write_output(
            &cfg.output,
            cfg.format,
            &img,
            &cfg.display,
            crate::image::Layout::Picture,
        )?
    };
    warn_invalid(&watched.tally(), "render-sphere");
    if !ctx.quiet {
        let l = cfg.options.light;
        crate::console::note(format_args!(
            "rendered {} lit from [{}, {}, {}] to {} ({} x {}){}",
            imported.bsdf,
            l.x,
            l.y,
            l.z,
            cfg.output.display(),
            cfg.options.width,
            cfg.options.height,
            display_note(shown.as_deref())
        ));
    }
    Ok(())
}

/// The warning line (stderr, even with `--quiet`) of a run whose BSDF gave negative or
/// non-finite values.
pub fn warn_invalid(t: &Tally, what: &str) {
    if !t.clean() {
        crate::console::note(t.warning(what));
    }
}

/// The summary line's account of the display transform (nothing for raw outputs).
pub fn display_note(description: Option<&str>) -> String {
    description.map_or(String::new(), |d| format!("; display: {d}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_map_geometry() {
        // 8 x 8: centre (4, 4), radius 4.
        assert_eq!(sphere_normal(4, 4, 8, 8), Some(DVec3::Z));
        // right of the centre the normal points right (+x), above it up (+y)
        assert!(sphere_normal(6, 4, 8, 8).unwrap().x > 0.0);
        assert!(sphere_normal(4, 2, 8, 8).unwrap().y > 0.0);
        // x = 0 lies on the silhouette (|n| = 1): background, like BBM
        assert_eq!(sphere_normal(0, 4, 8, 8), None);
        assert_eq!(sphere_normal(7, 7, 8, 8), None);
        // non-square: radius from the smaller side
        let n = sphere_normal(10, 2, 20, 4).unwrap();
        assert_eq!((n.x, n.y), (0.0, 0.0));
        assert_eq!(sphere_normal(13, 2, 20, 4), None);
    }

    /// The batched render (normals from per-column and per-row terms) gives the bits of
    /// [`shade`] at [`sphere_normal`] pixel by pixel.
    #[test]
    fn a_render_streamed_to_pfm_is_the_file_of_the_rendered_image() {
        // Blocks of rows from the bottom up, a last (top) block shorter than the others, one
        // block, one row, one column, empty images.
        let b = crate::parse_bsdf("CookTorrance(roughness = 0.3)").unwrap();
        let light = DVec3::new(0.3, 0.5, 0.8).normalize();
        for (w, h) in [
            (64, 1100),
            (1024, 70),
            (301, 253),
            (7, 5),
            (1, 1),
            (1, 9),
            (9, 1),
            (0, 4),
        ] {
            let opts = RenderOptions {
                width: w,
                height: h,
                light,
            };
            let want = crate::image::pfm::encode(&render_sphere(&*b, &opts, &Progress::hidden()));
            let mut got = Vec::new();
            render_sphere_pfm(&*b, &opts, &Progress::hidden(), &mut got).unwrap();
            assert!(got == want, "{w} x {h}");
        }
    }

    #[test]
    fn a_failed_write_of_a_streamed_render_is_an_error() {
        struct Full(usize);
        impl std::io::Write for Full {
            fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
                if self.0 < b.len() {
                    return Err(std::io::Error::other("disk full"));
                }
                self.0 -= b.len();
                Ok(b.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let b = crate::parse_bsdf("Lambertian()").unwrap();
        let opts = RenderOptions {
            width: 200,
            height: 300,
            light: DVec3::Z,
        };
        for room in [0, 100, 200 * 12 * 50] {
            let e = render_sphere_pfm(&*b, &opts, &Progress::hidden(), &mut Full(room));
            assert_eq!(e.unwrap_err().to_string(), "disk full", "room {room}");
        }
    }

    #[test]
    fn render_equals_shading_pixel_by_pixel() {
        let b = crate::parse_bsdf("CookTorrance(roughness = 0.3)").unwrap();
        for (w, h, light) in [
            (37, 29, DVec3::Z),
            (24, 40, DVec3::new(0.3, 0.5, 0.8).normalize()),
        ] {
            let opts = RenderOptions {
                width: w,
                height: h,
                light,
            };
            let img = render_sphere(b.as_ref(), &opts, &Progress::hidden());
            for y in 0..h {
                for x in 0..w {
                    let want = sphere_normal(x, y, w, h).map_or([0.0; 3], |n| shade(&*b, n, light));
                    assert_eq!(img.get(x, y), want, "{x}, {y}");
                }
            }
        }
    }

    #[test]
    fn lambertian_head_on_is_albedo_over_pi_times_cos() {
        let b = crate::parse_bsdf("Lambertian(albedo = [0.8, 0.5, 0.2])").unwrap();
        let opts = RenderOptions {
            width: 16,
            height: 16,
            light: DVec3::Z,
        };
        let img = render_sphere(b.as_ref(), &opts, &Progress::hidden());
        for y in 0..16 {
            for x in 0..16 {
                let got = img.get(x, y);
                match sphere_normal(x, y, 16, 16) {
                    None => assert_eq!(got, [0.0; 3]),
                    Some(n) => {
                        for (c, a) in [0.8, 0.5, 0.2].iter().enumerate() {
                            let want = a / std::f64::consts::PI * n.z;
                            assert!((got[c] - want).abs() < 1e-12, "{x},{y}: {got:?}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn light_from_the_right_lights_the_right_half() {
        let b = crate::parse_bsdf("Lambertian()").unwrap();
        let opts = RenderOptions {
            width: 16,
            height: 16,
            light: DVec3::X,
        };
        let img = render_sphere(b.as_ref(), &opts, &Progress::hidden());
        // Lambertian is zero when the light is below the local horizon.
        assert!(img.get(13, 8)[0] > 0.05);
        assert_eq!(img.get(3, 8)[0], 0.0);
        let up = RenderOptions {
            light: DVec3::Y,
            ..opts
        };
        let img = render_sphere(b.as_ref(), &up, &Progress::hidden());
        assert!(img.get(8, 3)[0] > 0.05, "top lit");
        assert_eq!(img.get(8, 13)[0], 0.0, "bottom dark");
    }

    #[test]
    fn a_dielectric_lit_from_behind_shows_its_refracted_lobe() {
        // Light behind the sphere (z < 0): a BRDF is black, the rough dielectric transmits
        // towards the viewer where the light refracts through the surface (the centre, for
        // light straight from behind: refraction at normal incidence, (1 − F)/η² = 0.427 of
        // the radiance of a Dirac light, spread by the roughness).
        let opts = RenderOptions {
            width: 33,
            height: 33,
            light: -DVec3::Z,
        };
        let glossy = crate::parse_bsdf("GGX(roughness = 0.3)").unwrap();
        let img = render_sphere(glossy.as_ref(), &opts, &Progress::hidden());
        assert!(img.pixels().iter().all(|p| p[0] == 0.0));
        let glass = crate::parse_bsdf("WalterDielectric(roughness = 0.3, eta = 1.5)").unwrap();
        let img = render_sphere(glass.as_ref(), &opts, &Progress::hidden());
        let centre = img.get(16, 16)[0];
        assert!(centre > 0.1, "{centre}");
        // The lobe falls off away from the centre, and nothing is negative.
        assert!(img.get(16, 28)[0] < 0.5 * centre);
        assert!(img.pixels().iter().all(|p| p[0] >= 0.0));
        // The same value as eval at the centre: wi = −z, wo = +z, |wi.z| = 1.
        let f = glass.eval(-DVec3::Z, DVec3::Z, Component::ALL, TransportMode::Radiance)[0];
        assert!((centre - f).abs() < 1e-12, "{centre} vs {f}");
    }
}
