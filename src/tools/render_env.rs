//! The environment-lit sphere (`bbm render-sphere --envmap`, and `bbm explore`'s progressive
//! view): render-sphere's camera and sphere (see [`super::render`]), each pixel the radiance
//! L_o(o) = ∫ f(i, o) L(i) i.z di over the upper hemisphere of its normal, estimated with
//! multiple importance sampling (Veach and Guibas 1995) of the BSDF and the map, one sample
//! of each per pixel sample, combined with the power heuristic (β = 2).
//!
//! Only reflection is rendered: light arriving from below a point's horizon would have
//! crossed the sphere, which this renderer does not trace; a model's transmitted lobe adds
//! nothing (its samples below the horizon count 0, which keeps the estimate unbiased for the
//! reflected part).
//!
//! Randomness: every unit of rows of every pass draws from its own stream
//! `for_check(seed, TAG, unit_key(pass, unit))`, so an image depends on the seed and the pass
//! (the explorer's progressive refinement averages passes 0, 1, 2, ...), never on the threads.

use crate::bsdf::{Bsdf, BsdfSample, Component, TransportMode};
use crate::envmap::EnvMap;
use crate::error::{Error, Result};
use crate::image::Image;
use crate::math::frame::Frame;
use crate::math::DVec3;
use crate::spectrum::Spectrum;
use crate::stream::{for_check, unit_key, MIN_IMAGE_UNITS};
use crate::tools::progress::Progress;
use crate::tools::render::EnvConfig;
use crate::tools::scratch::{with_scratch, Scratch};
use rayon::prelude::*;

/// The stream purpose of the environment-lit render.
const TAG: u64 = 0x454e_565f_4c49_5400; // "ENV_LIT"

/// Pixels per work unit at most (whole rows): each unit asks the model for one batch per
/// strategy and sample of all its pixels.
pub const ENV_UNIT_PIXELS: usize = 1 << 12;

/// Most samples per pixel of one render.
pub const MAX_SPP: u32 = 1 << 16;

/// Samples per pixel when `--spp` is not given.
pub const DEFAULT_SPP: u32 = 64;

/// What to render: the image size and the samples per pixel (each one BSDF and one map
/// sample).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EnvRenderOptions {
    pub width: usize,
    pub height: usize,
    pub spp: u32,
}

impl EnvRenderOptions {
    /// Check the options before any work: the image size, 1 ≤ spp ≤ [`MAX_SPP`], and the
    /// model queries (4 per sample) within the plots' bound.
    pub fn validate(&self) -> Result<()> {
        crate::image::check_size(self.width, self.height)?;
        if self.spp == 0 || self.spp > MAX_SPP {
            return Err(Error::Usage(format!(
                "--spp {} is out of range (1 to {MAX_SPP})",
                self.spp
            )));
        }
        let queries = (self.width as u64 * self.height as u64).saturating_mul(4 * self.spp as u64);
        if queries > crate::limits::MAX_PLOT_QUERIES {
            return Err(Error::Usage(format!(
                "{} x {} pixels with --spp {} ask the model {queries} times, more than the \
                 {} bbm allows; use fewer samples or a smaller image",
                self.width,
                self.height,
                self.spp,
                crate::limits::MAX_PLOT_QUERIES
            )));
        }
        Ok(())
    }
}

impl EnvConfig {
    /// The render options of a run of this size.
    pub fn options(&self, o: &super::render::RenderOptions) -> EnvRenderOptions {
        EnvRenderOptions {
            width: o.width,
            height: o.height,
            spp: self.spp,
        }
    }
}

/// Run `render-sphere --envmap`: load the BSDF and the map, render pass 0, write the image.
pub fn run(cfg: &super::render::RenderConfig, env: &EnvConfig, ctx: &super::Context) -> Result<()> {
    let imported = ctx.load_bsdf(&cfg.bsdf)?;
    let map = env.source.load()?;
    let opts = env.options(&cfg.options);
    let progress = Progress::new(opts.height as u64, "render", ctx.quiet);
    let img = render_env(imported.bsdf.as_ref(), &map, &opts, ctx.seed, 0, &progress);
    progress.finish();
    let shown = crate::image::write_output(
        &cfg.output,
        cfg.format,
        &img,
        &cfg.display,
        crate::image::Layout::Picture,
    )?;
    if !ctx.quiet {
        crate::console::note(format_args!(
            "rendered {} lit by {} ({} samples per pixel) to {} ({} x {}){}",
            imported.bsdf,
            map.name(),
            opts.spp,
            cfg.output.display(),
            opts.width,
            opts.height,
            super::render::display_note(shown.as_deref())
        ));
    }
    Ok(())
}

/// Render pass `pass` of the sphere under `env`: each pixel the mean of `spp` MIS samples.
pub fn render_env(
    bsdf: &dyn Bsdf,
    env: &EnvMap,
    opts: &EnvRenderOptions,
    seed: u64,
    pass: u64,
    progress: &Progress,
) -> Image {
    let (w, h) = (opts.width, opts.height);
    let mut img = Image::new(w, h);
    if w == 0 || h == 0 {
        return img;
    }
    let rows = (ENV_UNIT_PIXELS / w).min(h / MIN_IMAGE_UNITS).max(1);
    img.pixels_mut()
        .par_chunks_mut(w * rows)
        .enumerate()
        .for_each(|(u, block)| {
            let key = unit_key(pass as usize, u);
            let unit = Unit {
                y0: u * rows,
                seed,
                key,
            };
            shade_unit(bsdf, env, opts, &unit, block);
            progress.inc((block.len() / w) as u64);
        });
    img
}

/// Where a unit of rows starts and which stream it draws from.
struct Unit {
    y0: usize,
    seed: u64,
    key: u64,
}

/// The sphere pixels of a unit: their index in the block, frame and local view direction.
fn sphere_pixels(opts: &EnvRenderOptions, unit: &Unit, rows: usize, s: &mut Scratch) -> Vec<Frame> {
    s.idx.clear();
    s.wo.clear();
    let mut frames = Vec::new();
    for row in 0..rows {
        for x in 0..opts.width {
            let Some(n) = super::render::sphere_normal(x, unit.y0 + row, opts.width, opts.height)
            else {
                continue;
            };
            let frame = Frame::from_normal(n);
            s.idx.push(row * opts.width + x);
            s.wo.push(frame.to_local(DVec3::Z));
            frames.push(frame);
        }
    }
    frames
}

/// Shade one unit of rows into `block`.
fn shade_unit(
    bsdf: &dyn Bsdf,
    env: &EnvMap,
    opts: &EnvRenderOptions,
    unit: &Unit,
    block: &mut [[f64; 3]],
) {
    with_scratch(|s| {
        let frames = sphere_pixels(opts, unit, block.len() / opts.width, s);
        let n = frames.len();
        let mut rng = for_check(unit.seed, TAG, unit.key);
        let mut acc = vec![Spectrum::ZERO; n];
        let mut weight = vec![Spectrum::ZERO; n];
        for _ in 0..opts.spp {
            s.uniforms(&mut rng, n);
            bsdf_strategy(bsdf, env, &frames, s, &mut weight, &mut acc);
            s.uniforms(&mut rng, n);
            map_strategy(bsdf, env, &frames, s, &mut weight, &mut acc);
        }
        let inv = 1.0 / opts.spp as f64;
        for (&k, a) in s.idx.iter().zip(&acc) {
            block[k] = (*a * inv).0;
        }
    });
}

/// The power heuristic's weight of a strategy of density `p` against one of density `q`,
/// written as a ratio so that no square overflows.
#[inline]
fn power_weight(p: f64, q: f64) -> f64 {
    let r = q / p;
    1.0 / (1.0 + r * r)
}

/// One BSDF sample per pixel (the uniforms in `s.u`), its MIS-weighted contribution added
/// to `acc`.
fn bsdf_strategy(
    bsdf: &dyn Bsdf,
    env: &EnvMap,
    frames: &[Frame],
    s: &mut Scratch,
    weight: &mut [Spectrum],
    acc: &mut [Spectrum],
) {
    let n = frames.len();
    s.s.clear();
    s.s.resize(n, None);
    bsdf.sample_batch(
        &s.wo,
        &s.u,
        Component::ALL,
        TransportMode::Radiance,
        &mut s.s,
    );
    s.wi.clear();
    for ((smp, frame), w) in s.s.iter().zip(frames).zip(weight.iter_mut()) {
        *w = Spectrum::ZERO;
        let usable = |b: &&BsdfSample| b.pdf > 0.0 && b.pdf.is_finite() && b.direction.z > 0.0;
        let Some(b) = smp.as_ref().filter(usable) else {
            s.wi.push(DVec3::Z);
            continue;
        };
        let d = frame.to_world(b.direction);
        let mis = power_weight(b.pdf, env.pdf(d));
        *w = env.radiance(d) * (b.direction.z * mis / b.pdf);
        s.wi.push(b.direction);
    }
    eval_weighted(bsdf, s, weight, acc);
}

/// One map sample per pixel (the uniforms in `s.u`), its MIS-weighted contribution added to
/// `acc`.
fn map_strategy(
    bsdf: &dyn Bsdf,
    env: &EnvMap,
    frames: &[Frame],
    s: &mut Scratch,
    weight: &mut [Spectrum],
    acc: &mut [Spectrum],
) {
    let n = frames.len();
    s.wi.clear();
    s.p2.clear();
    for ((u, frame), w) in s.u.iter().zip(frames).zip(weight.iter_mut()) {
        *w = Spectrum::ZERO;
        s.p2.push(0.0);
        let sample = env.sample(*u).map(|e| (e, frame.to_local(e.direction)));
        match sample.filter(|(e, wi)| wi.z > 0.0 && e.pdf > 0.0) {
            Some((e, wi)) => {
                *w = e.radiance * (wi.z / e.pdf);
                *s.p2.last_mut().expect("pushed") = e.pdf;
                s.wi.push(wi);
            }
            None => s.wi.push(DVec3::Z),
        }
    }
    s.p.clear();
    s.p.resize(n, 0.0);
    bsdf.pdf_batch(
        &s.wi,
        &s.wo,
        Component::ALL,
        TransportMode::Radiance,
        &mut s.p,
    );
    for ((w, &pb), &pm) in weight.iter_mut().zip(&s.p).zip(&s.p2) {
        if pm > 0.0 {
            *w *= power_weight(pm, pb);
        }
    }
    eval_weighted(bsdf, s, weight, acc);
}

/// acc[k] += eval(wi[k], wo[k]) · weight[k] for every pixel with a weight.
fn eval_weighted(bsdf: &dyn Bsdf, s: &mut Scratch, weight: &[Spectrum], acc: &mut [Spectrum]) {
    s.f.clear();
    s.f.resize(s.wi.len(), Spectrum::ZERO);
    bsdf.eval_batch(
        &s.wi,
        &s.wo,
        Component::ALL,
        TransportMode::Radiance,
        &mut s.f,
    );
    for ((a, f), w) in acc.iter_mut().zip(&s.f).zip(weight) {
        if !w.is_zero() {
            *a += *f * *w;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envmap::builtin;

    fn opts(width: usize, height: usize, spp: u32) -> EnvRenderOptions {
        EnvRenderOptions { width, height, spp }
    }

    /// Mean and standard error per pixel and channel over `passes` independent passes.
    fn mean_and_error(
        b: &dyn Bsdf,
        env: &EnvMap,
        o: &EnvRenderOptions,
        passes: u64,
    ) -> Vec<[(f64, f64); 3]> {
        let imgs: Vec<Image> = (0..passes)
            .map(|p| render_env(b, env, o, 7, p, &Progress::hidden()))
            .collect();
        let n = passes as f64;
        (0..o.width * o.height)
            .map(|k| {
                std::array::from_fn(|c| {
                    let v: Vec<f64> = imgs.iter().map(|i| i.pixels()[k][c]).collect();
                    let m = v.iter().sum::<f64>() / n;
                    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
                    (m, (var / n).sqrt())
                })
            })
            .collect()
    }

    /// Under the white furnace every sphere pixel shows the directional albedo for its view
    /// direction: a Lambertian's albedo, and a GGX lobe's albedo as the half-vector cubature
    /// (`testing::max_albedo`, grey model) gives it, within 5 standard errors.
    #[test]
    fn a_white_environment_shows_the_directional_albedo() {
        let env = builtin::make("white").unwrap();
        let o = opts(12, 12, 16);
        let lambert = crate::parse_bsdf("Lambertian(albedo = [0.8, 0.5, 0.2])").unwrap();
        let ggx = crate::parse_bsdf("GGX(roughness = 0.3)").unwrap();
        for b in [&lambert, &ggx] {
            let est = mean_and_error(&**b, &env, &o, 24);
            for (k, px) in est.iter().enumerate() {
                let (x, y) = (k % o.width, k / o.width);
                let Some(n) = super::super::render::sphere_normal(x, y, o.width, o.height) else {
                    assert!(px.iter().all(|c| c.0 == 0.0));
                    continue;
                };
                let wo = Frame::from_normal(n).to_local(DVec3::Z);
                let want: [f64; 3] = if b.name() == "Lambertian" {
                    [0.8, 0.5, 0.2]
                } else {
                    [crate::testing::max_albedo(
                        |i, o| b.eval(i, o, Component::ALL, TransportMode::Radiance),
                        wo,
                    )
                    .0; 3]
                };
                for c in 0..3 {
                    let (m, se) = px[c];
                    assert!(
                        (m - want[c]).abs() <= 5.0 * se + 1e-9,
                        "{} ({x}, {y}) channel {c}: {m} ± {se}, want {}",
                        b.name(),
                        want[c]
                    );
                }
            }
        }
    }

    /// A map dark but for one small pixel of radiance 1/Ω lights the sphere as a directional
    /// light from that pixel's centre would (render-sphere's): the map's orientation and the
    /// camera's agree, and the map strategy carries a small source.
    #[test]
    fn one_bright_pixel_is_a_directional_light_from_its_direction() {
        let (mw, mh) = (2048, 1024);
        for (px, py) in [(1500, 300), (300, 200), (200, 600)] {
            let mut pixels = vec![Spectrum::ZERO; mw * mh];
            let omega = 2.0 * std::f64::consts::PI / mw as f64
                * ((std::f64::consts::PI * py as f64 / mh as f64).cos()
                    - (std::f64::consts::PI * (py + 1) as f64 / mh as f64).cos());
            pixels[py * mw + px] = Spectrum::splat(1.0 / omega);
            let env = EnvMap::from_pixels(mw, mh, pixels, "dot").unwrap();
            let light = env.pixel_centre(px, py);
            for s in [
                "Lambertian(albedo = [0.8, 0.5, 0.2])",
                "GGX(roughness = 0.5)",
            ] {
                let b = crate::parse_bsdf(s).unwrap();
                let o = opts(24, 24, 4);
                let got = render_env(&*b, &env, &o, 1, 0, &Progress::hidden());
                let ro = crate::tools::render::RenderOptions {
                    width: 24,
                    height: 24,
                    light,
                };
                let want = crate::tools::render::render_sphere(&*b, &ro, &Progress::hidden());
                let peak = want.pixels().iter().map(|p| p[0]).fold(0.0, f64::max);
                assert!(peak > 1e-3, "{s} lit from {light}");
                for (g, w) in got.pixels().iter().zip(want.pixels()) {
                    for c in 0..3 {
                        assert!(
                            (g[c] - w[c]).abs() <= 0.01 * peak,
                            "{s} at {light}: {g:?} vs {w:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_image_depends_on_seed_and_pass_not_on_threads() {
        let env = builtin::make("studio").unwrap();
        let b = crate::parse_bsdf("GGX(roughness = 0.2)").unwrap();
        let o = opts(40, 33, 3);
        let on = |threads: usize, seed: u64, pass: u64| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| render_env(&*b, &env, &o, seed, pass, &Progress::hidden()))
        };
        let a = on(1, 1, 0);
        assert_eq!(a.pixels(), on(3, 1, 0).pixels());
        assert_ne!(a.pixels(), on(1, 1, 1).pixels());
        assert_ne!(a.pixels(), on(1, 2, 0).pixels());
        assert!(a
            .pixels()
            .iter()
            .all(|p| p.iter().all(|v| v.is_finite() && *v >= 0.0)));
    }

    #[test]
    fn absurd_options_are_refused() {
        assert!(opts(16, 16, 0).validate().is_err());
        assert!(opts(16, 16, MAX_SPP + 1).validate().is_err());
        assert!(opts(0, 16, 1).validate().is_err());
        let e = opts(1 << 14, 1 << 14, MAX_SPP)
            .validate()
            .unwrap_err()
            .to_string();
        assert!(e.contains("--spp"), "{e}");
        assert!(opts(512, 512, 64).validate().is_ok());
    }
}
