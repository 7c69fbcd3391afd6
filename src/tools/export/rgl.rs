//! A model tabulated in RGL's adaptive parameterisation (Dupuy & Jakob 2018), written as a
//! `.bsdf` tensor file that [`crate::models::rgl::Rgl`], Mitsuba 3's and pbrt-v4's
//! `measured` materials and RGL's reference loader read.
//!
//! The file's convention (see models/rgl.rs): `i` is bbm's `wo`, `o` bbm's `wi`, and the
//! value includes the cosine of `o`: value(i, o) = eval(wi = o, wo = i) · o.z.
//!
//! 1. The NDF by the paper's power iteration, from the model itself (so it works for any
//!    model): with f(ω, ω) the luminance of the retro-reflection, a microfacet model has
//!    f(ω, ω) = D(ω) G1(ω)/(4 cos²θ) with G1(ω) = cos θ / σ(ω), so D is the fixed point of
//!    D(ω) ∝ f(ω, ω) cos θ σ_D(ω), σ_D(ω) = ∫ max(0, ω·m) D(m) dm, normalised to
//!    ∫ D(m) cos θ_m dm = 1. Start from f(ω, ω) cos θ; [`POWER_ITERATIONS`] steps. D is
//!    floored at [`NDF_FLOOR`] of its maximum, so that the ratio below stays finite for a
//!    model with little retro-reflection (any positive D is a valid parameterisation; the
//!    closer to the model's, the smoother the ratio).
//! 2. `ndf` and `sigma` on an n × n grid of the unit square (θ = u_x²·π/2, φ = (2u_y − 1)π);
//!    σ by the trapezoid rule over the same grid.
//! 3. Per (φ_i, θ_i) node, `vndf`: D(m) max(0, i·m) times dω/du = 2π² u_x sin θ_m on an
//!    n × n grid of m (φ_m relative to φ_i for an isotropic export).
//! 4. Per node, on an n × n grid s of the vndf warp's input square: m = vndf(s), o the
//!    reflection of i about m, `rgb` = value(i, o) · 4σ(i)/D(m) (the file's `jacobian` flag
//!    is set) and `luminance` its Rec. 709 luminance (floored at 10⁻⁶ of the slice's
//!    maximum, so that sampling reaches every direction of non-zero value). D and σ are
//!    the interpolated tables, exactly what a reader multiplies back.
//! 5. `spectra` and `wavelengths` for the spectral readers (Mitsuba 3, pbrt-v4): the RGB
//!    values spread over 360-830 nm by three tents that sum to 1 (blue up to 450 nm, green
//!    at 540, red from 610): exact for grey values, an approximation for colours.
//!
//! Every work unit is one (φ_i, θ_i) node (no random numbers): the file is the same for any
//! thread count.

use crate::bsdf::{Bsdf, Component, TransportMode};
use crate::error::{Error, Result};
use crate::math::marginal2d::Marginal2D;
use crate::math::{spherical, DVec3};
use crate::models::rgl::{phi_to_u, theta_to_u, u_to_phi, u_to_theta};
use crate::tensor_file::{Field, TensorFile};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Steps of the power iteration (the paper reports convergence in a few).
pub const POWER_ITERATIONS: usize = 4;
/// Smallest D relative to its maximum.
pub const NDF_FLOOR: f64 = 1e-4;
/// Largest θ_i node (degrees): at grazing incidence many models are 0, which would leave a
/// slice without energy.
pub const MAX_THETA_I_DEG: f64 = 89.0;
/// The wavelengths (nm) of the spectral copy, and the RGB channel weights at each.
const WAVELENGTHS: [f32; 5] = [360.0, 450.0, 540.0, 610.0, 830.0];
const SPECTRAL_WEIGHTS: [[f32; 3]; 5] = [
    [0.0, 0.0, 1.0],
    [0.0, 0.0, 1.0],
    [0.0, 1.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
];

/// The resolutions of a `.bsdf` export.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RglResolution {
    /// θ_i nodes (uniform in [0°, 89°]).
    pub theta_i: usize,
    /// φ_i nodes: 1 for an isotropic export, else uniform over [−π, π].
    pub phi_i: usize,
    /// Side of the `ndf` and `sigma` grids.
    pub ndf: usize,
    /// Side of the `vndf` grid.
    pub vndf: usize,
    /// Side of the `luminance` and `rgb` grids.
    pub luminance: usize,
}

impl Default for RglResolution {
    fn default() -> Self {
        RglResolution {
            theta_i: 16,
            phi_i: 1,
            ndf: 64,
            vndf: 64,
            luminance: 32,
        }
    }
}

impl RglResolution {
    /// Bounds on every resolution (and so on the file's size and the work).
    pub fn validate(&self) -> Result<()> {
        let check = |v: usize, lo: usize, hi: usize, flag: &str| {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(Error::Usage(format!(
                    "{flag} must be in [{lo}, {hi}], got {v}"
                )))
            }
        };
        check(self.theta_i, 2, 256, "--theta-i")?;
        check(self.phi_i, 1, 256, "--phi-i")?;
        if self.phi_i == 2 {
            return Err(Error::Usage(
                "--phi-i 2 is read as isotropic by the renderers; give 1 (isotropic) or at least 3"
                    .into(),
            ));
        }
        check(self.ndf, 4, 512, "--ndf-resolution")?;
        check(self.vndf, 4, 512, "--vndf-resolution")?;
        check(self.luminance, 4, 256, "--luminance-resolution")?;
        let floats = self.nodes() * (self.vndf.pow(2) + self.luminance.pow(2) * (3 + 1 + 5));
        if floats > 1 << 28 {
            return Err(Error::Usage(format!(
                "these resolutions make a {} MB file; lower --theta-i, --phi-i or the grid sizes",
                (floats * 4) >> 20
            )));
        }
        Ok(())
    }
    /// The number of (φ_i, θ_i) nodes.
    pub fn nodes(&self) -> usize {
        self.theta_i * self.phi_i
    }
}

/// The point of the unit square at grid node k of an n × n grid (x fastest).
fn node(k: usize, n: usize) -> [f64; 2] {
    [
        (k % n) as f64 / (n - 1) as f64,
        (k / n) as f64 / (n - 1) as f64,
    ]
}

/// The direction of a point of the ndf square (absolute φ).
fn direction(u: [f64; 2]) -> DVec3 {
    spherical::from_angles(u_to_phi(u[1]), u_to_theta(u[0]))
}

/// Rec. 709 luminance.
fn luminance(v: [f64; 3]) -> f64 {
    0.2126 * v[0] + 0.7152 * v[1] + 0.0722 * v[2]
}

/// The file's value of the model: eval(wi = o, wo = i) · o.z (0 below the horizon).
fn value(model: &dyn Bsdf, i: DVec3, o: DVec3) -> [f64; 3] {
    if o.z <= 0.0 || i.z <= 0.0 {
        return [0.0; 3];
    }
    let f = model.eval(o, i, Component::ALL, TransportMode::Radiance);
    let v = [f[0] * o.z, f[1] * o.z, f[2] * o.z];
    v.map(|x| if x.is_finite() { x } else { 0.0 })
}

/// σ(ω) of the NDF `d` on the n × n grid, by the trapezoid rule in u.
fn projected_areas(d: &[f64], n: usize) -> Vec<f64> {
    let weights: Vec<(DVec3, f64)> = (0..n * n)
        .map(|k| {
            let u = node(k, n);
            let t = |x: usize| if x == 0 || x == n - 1 { 0.5 } else { 1.0 };
            let du = 1.0 / ((n - 1) * (n - 1)) as f64;
            let jac = 2.0 * PI * PI * u[0] * u_to_theta(u[0]).sin();
            (direction(u), t(k % n) * t(k / n) * du * jac * d[k])
        })
        .collect();
    (0..n * n)
        .into_par_iter()
        .map(|k| {
            let w = direction(node(k, n));
            weights.iter().map(|(m, wd)| w.dot(*m).max(0.0) * wd).sum()
        })
        .collect()
}

/// D normalised so that ∫ D cos θ dω = 1 (σ(ẑ) = 1).
fn normalise(d: &mut [f64], n: usize) {
    let up = projected_areas(d, n)[0];
    if up > 0.0 && up.is_finite() {
        d.iter_mut().for_each(|v| *v /= up);
    }
}

/// The NDF and projected areas of `model` on the n × n grid (the power iteration).
pub fn ndf_and_sigma(model: &dyn Bsdf, n: usize) -> (Vec<f64>, Vec<f64>) {
    let retro: Vec<f64> = (0..n * n)
        .map(|k| {
            let w = direction(node(k, n));
            let w = DVec3::new(w.x, w.y, w.z.max(1e-4)).normalize();
            let f = model.eval(w, w, Component::ALL, TransportMode::Radiance);
            let y = luminance([f[0], f[1], f[2]]) * w.z;
            if y.is_finite() {
                y.max(0.0)
            } else {
                0.0
            }
        })
        .collect();
    let mut d = retro.clone();
    normalise(&mut d, n);
    for _ in 0..POWER_ITERATIONS {
        let sigma = projected_areas(&d, n);
        d = retro.iter().zip(&sigma).map(|(r, s)| r * s).collect();
        let max = d.iter().cloned().fold(0.0, f64::max);
        let floor = if max > 0.0 { max * NDF_FLOOR } else { 1.0 };
        d.iter_mut().for_each(|v| *v = v.max(floor));
        normalise(&mut d, n);
    }
    let sigma = projected_areas(&d, n);
    (d, sigma)
}

/// The node's conditioning direction and its (φ_i, θ_i).
fn node_direction(res: &RglResolution, k: usize) -> (DVec3, [f64; 2]) {
    let (p, t) = (k / res.theta_i, k % res.theta_i);
    let theta = MAX_THETA_I_DEG.to_radians() * t as f64 / (res.theta_i - 1) as f64;
    let phi = if res.phi_i == 1 {
        0.0
    } else {
        -PI + 2.0 * PI * p as f64 / (res.phi_i - 1) as f64
    };
    // The table stores the θ and φ a reader computes back from this direction.
    (spherical::from_angles(phi, theta), [phi, theta])
}

/// The vndf slice of one node.
fn vndf_slice(res: &RglResolution, ndf: &Marginal2D, i: DVec3, phi_i: f64) -> Vec<f32> {
    let n = res.vndf;
    (0..n * n)
        .map(|k| {
            let u = node(k, n);
            let rel = if res.phi_i == 1 { phi_i } else { 0.0 };
            let m = spherical::from_angles(u_to_phi(u[1]) + rel, u_to_theta(u[0]));
            let dw = 2.0 * PI * PI * u[0] * u_to_theta(u[0]).sin();
            (ndf.eval(u, &[]) * i.dot(m).max(0.0) * dw) as f32
        })
        .collect()
}

/// The rgb (channel planar) and luminance slices of one node, from its vndf warp.
struct Tables<'a> {
    model: &'a dyn Bsdf,
    res: RglResolution,
    ndf: Marginal2D,
    sigma: Marginal2D,
}

impl Tables<'_> {
    fn value_slices(&self, vndf: &Marginal2D, i: DVec3, params: [f64; 2]) -> (Vec<f32>, Vec<f32>) {
        let n = self.res.luminance;
        let u_i = [theta_to_u(params[1]), phi_to_u(params[0])];
        let four_sigma = 4.0 * self.sigma.eval(u_i, &[]);
        let mut rgb = vec![0f32; 3 * n * n];
        let mut lum = vec![0f32; n * n];
        for k in 0..n * n {
            let (u_m, _) = vndf.sample(node(k, n), &[0.0, 0.0]);
            let rel = if self.res.phi_i == 1 { params[0] } else { 0.0 };
            let m = spherical::from_angles(u_to_phi(u_m[1]) + rel, u_to_theta(u_m[0]));
            let o = crate::math::reflect(i, m);
            let v = value(self.model, i, o);
            let d = self.ndf.eval(u_m, &[]);
            let r = v.map(|x| x * four_sigma / d);
            for (c, v) in r.iter().enumerate() {
                rgb[c * n * n + k] = *v as f32;
            }
            lum[k] = luminance(r).max(0.0) as f32;
        }
        let max = lum.iter().cloned().fold(0.0f32, f32::max);
        let floor = if max > 0.0 { max * 1e-6 } else { 1.0 };
        lum.iter_mut().for_each(|l| *l = l.max(floor));
        (rgb, lum)
    }

    /// vndf, rgb and luminance slices of node k.
    fn node(&self, k: usize) -> (Vec<f32>, Vec<f32>, Vec<f32>) {
        let (i, params) = node_direction(&self.res, k);
        let vndf = vndf_slice(&self.res, &self.ndf, i, params[0]);
        let n = self.res.vndf;
        // One slice on its own: the parameter grids are single nodes.
        let warp = Marginal2D::new((n, n), &vndf, vec![vec![0.0], vec![0.0]], true)
            .expect("a valid slice shape");
        let (rgb, lum) = self.value_slices(&warp, i, params);
        (vndf, rgb, lum)
    }
}

/// Tabulate `model` at the resolutions `res` into a tensor file; `tick` is called once per
/// finished node. `description` goes into the file.
pub fn tabulate(
    model: &dyn Bsdf,
    res: &RglResolution,
    description: &str,
    tick: impl Fn() + Sync,
) -> TensorFile {
    let n = res.ndf;
    let (d, sigma) = ndf_and_sigma(model, n);
    let to32 = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
    let (d32, s32) = (to32(&d), to32(&sigma));
    let tables = Tables {
        model,
        res: *res,
        ndf: Marginal2D::new((n, n), &d32, vec![], false).expect("a valid ndf shape"),
        sigma: Marginal2D::new((n, n), &s32, vec![], false).expect("a valid sigma shape"),
    };
    let slices: Vec<_> = (0..res.nodes())
        .into_par_iter()
        .map(|k| {
            let s = tables.node(k);
            tick();
            s
        })
        .collect();
    let (nv, nl, nodes) = (res.vndf, res.luminance, res.nodes());
    let (mut vndf, mut rgb, mut lum) = (vec![], vec![], vec![]);
    for (v, r, l) in &slices {
        vndf.extend_from_slice(v);
        rgb.extend_from_slice(r);
        lum.extend_from_slice(l);
    }
    let spectra: Vec<f32> = rgb
        .chunks_exact(3 * nl * nl)
        .flat_map(|slice| {
            SPECTRAL_WEIGHTS.iter().flat_map(move |w| {
                (0..nl * nl)
                    .map(move |k| (0..3).map(|c| w[c] * slice[c * nl * nl + k]).sum::<f32>())
            })
        })
        .collect();
    let (theta_i, phi_i): (Vec<f32>, Vec<f32>) = {
        let t = (0..res.theta_i)
            .map(|k| node_direction(res, k).1[1] as f32)
            .collect();
        let p = (0..res.phi_i)
            .map(|k| node_direction(res, k * res.theta_i).1[0] as f32)
            .collect();
        (t, p)
    };
    let (np, nt) = (res.phi_i, res.theta_i);
    debug_assert_eq!(nodes, np * nt);
    let mut t = TensorFile::default();
    let mut put = |name: &str, f: Field| {
        t.fields.insert(name.to_string(), f);
    };
    put("description", Field::u8(description.as_bytes()));
    put("jacobian", Field::u8(&[1]));
    put("theta_i", Field::f32(vec![nt], &theta_i));
    put("phi_i", Field::f32(vec![np], &phi_i));
    put("ndf", Field::f32(vec![n, n], &d32));
    put("sigma", Field::f32(vec![n, n], &s32));
    put("vndf", Field::f32(vec![np, nt, nv, nv], &vndf));
    put("luminance", Field::f32(vec![np, nt, nl, nl], &lum));
    put("rgb", Field::f32(vec![np, nt, 3, nl, nl], &rgb));
    put(
        "wavelengths",
        Field::f32(vec![WAVELENGTHS.len()], &WAVELENGTHS),
    );
    put(
        "spectra",
        Field::f32(vec![np, nt, WAVELENGTHS.len(), nl, nl], &spectra),
    );
    t
}
