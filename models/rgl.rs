//! Rgl: a BRDF tabulated in the adaptive parameterisation of the RGL material database
//! (`.bsdf` files, RGB ones).
//!
//! J. Dupuy, W. Jakob, 2018, "An Adaptive Parameterization for Efficient Material Acquisition
//! and Rendering", ACM TOG 37(6) (SIGGRAPH Asia). The file format is RGL's tensor file
//! ([`crate::tensor_file`]); the lookup follows the paper and the public reference loader
//! (rgl-epfl/brdf-loader, `powitacq_rgb`), which Mitsuba 3's and pbrt-v4's `measured`
//! materials share.
//!
//! The file is written in the renderer's convention: `i` is the direction the tables are
//! conditioned on (the view in radiance transport, bbm's `wo`), `o` the other one (bbm's
//! `wi`), and its value includes the cosine of `o`. With θ, φ mapped to the unit square by
//! u = (√(θ/(π/2)), (φ + π)/2π) and the half vector m of i and o:
//!
//! * `ndf`, `sigma`: the NDF D(m) and the projected area σ(i) on that square (interpolated);
//! * `vndf`: per (φ_i, θ_i) node, the visible-normal density of m as a 2D warp (φ_m relative
//!   to φ_i when the file is isotropic, `phi_i` of at most 2 nodes);
//! * `luminance`: per node, a warp over the vndf warp's input square, so that sampling draws
//!   that square by luminance first, then m by the vndf warp, then o by reflection;
//! * `rgb`: per node and channel, values on the same square as `luminance`; the value of
//!   (i, o) is rgb(s) · D(m)/(4σ(i)) when the file's `jacobian` flag is set (rgb(s) alone
//!   otherwise), where s is the inverse of the vndf warp at m.
//!
//! bbm: eval(wi, wo) = value(i = wo, o = wi) / wi.z (eval excludes the cosine), for component
//! All only; sample(wo, ξ) follows the file's own warps (luminance, then vndf) from wo; pdf is
//! their density. reflectance(wo) is the file's albedo: per (φ_i, θ_i) node the mean of
//! value/vndf density over a 16 × 16 grid of the vndf square, interpolated between nodes.
//!
//! Checked on load (an error names the file and what is wrong): the tensor container
//! ([`crate::tensor_file`]), every field's presence, type and shape (as the reference loader
//! checks them, plus tables of at least 2 × 2), finite values everywhere, non-negative
//! densities, ascending θ_i and φ_i grids, and the full φ range of an anisotropic file
//! (files that store a half or a quarter of it are refused: the mirroring is not
//! implemented). Spectral files (`spectra`, no `rgb`) are refused: bbm is RGB.
//!
//! Parameter: `filename` (text, required), e.g. `Rgl("data/vch_ultra_pink_rgb.bsdf")`.

use crate::math::marginal2d::{find_interval, Marginal2D};
use crate::prelude::*;
use crate::tensor_file::{DType, Field, TensorFile};
use std::fmt;
use std::path::Path;

const PARAMS: &[ParamSpec] = &[ParamSpec::text("filename").describe("RGL .bsdf file (RGB)")];

/// Side of the grid over the vndf square on which the albedo of a node is averaged.
const ALBEDO_GRID: usize = 16;

/// Largest `.bsdf` file read (RGL's are at most a few hundred MB).
pub const MAX_FILE_BYTES: u64 = 1 << 32;

/// θ → u: √(θ/(π/2)).
#[inline]
pub fn theta_to_u(theta: f64) -> f64 {
    (theta * (2.0 / PI)).max(0.0).sqrt()
}
/// φ → u: (φ + π)/2π.
#[inline]
pub fn phi_to_u(phi: f64) -> f64 {
    (phi + PI) / (2.0 * PI)
}
/// u → θ: u²·π/2.
#[inline]
pub fn u_to_theta(u: f64) -> f64 {
    u * u * (PI / 2.0)
}
/// u → φ: (2u − 1)π.
#[inline]
pub fn u_to_phi(u: f64) -> f64 {
    (2.0 * u - 1.0) * PI
}

/// The polar angle as the reference computes it (2·asin(|d − ẑ|/2)).
#[inline]
fn elevation(d: DVec3) -> f64 {
    2.0 * (0.5 * (d - DVec3::Z).length()).min(1.0).asin()
}

/// dω/du of the unit-square map at the half vector, times 4(i·m): the factor between the
/// vndf warp's density over u and the solid-angle density of o. Floored as the reference does.
#[inline]
pub fn jacobian(u_x: f64, m: DVec3, i: DVec3) -> f64 {
    let sin_theta = (m.x * m.x + m.y * m.y).sqrt();
    (2.0 * PI * PI * u_x * sin_theta).max(1e-6) * 4.0 * i.dot(m)
}

/// The tables of a `.bsdf` file, ready to interpolate and sample.
#[derive(Clone, Debug)]
pub struct RglTables {
    pub ndf: Marginal2D,
    pub sigma: Marginal2D,
    pub vndf: Marginal2D,
    pub luminance: Marginal2D,
    pub rgb: Marginal2D,
    pub isotropic: bool,
    pub jacobian: bool,
    pub theta_i: Vec<f64>,
    pub phi_i: Vec<f64>,
    pub description: String,
}

/// Where a conditioning direction `i` sits in the tables.
struct Query {
    params: [f64; 2],
    u_i: [f64; 2],
    phi_i: f64,
}

impl RglTables {
    fn query(&self, i: DVec3) -> Query {
        let (theta_i, phi_i) = (elevation(i), i.y.atan2(i.x));
        Query {
            params: [phi_i, theta_i],
            u_i: [theta_to_u(theta_i), phi_to_u(phi_i)],
            phi_i,
        }
    }

    /// The half vector's point on the unit square, for conditioning direction `q`.
    fn u_m(&self, m: DVec3, q: &Query) -> [f64; 2] {
        let phi_m = m.y.atan2(m.x);
        let rel = if self.isotropic {
            phi_m - q.phi_i
        } else {
            phi_m
        };
        let y = phi_to_u(rel);
        [theta_to_u(elevation(m)), y - y.floor()]
    }

    /// The RGB value at the vndf square's point `s` (the table's, times D/(4σ) if flagged).
    fn value_at(&self, s: [f64; 2], u_m: [f64; 2], q: &Query) -> [f64; 3] {
        let scale = if self.jacobian {
            self.ndf.eval(u_m, &q.params) / (4.0 * self.sigma.eval(q.u_i, &q.params))
        } else {
            1.0
        };
        let c = |k: usize| self.rgb.eval(s, &[q.params[0], q.params[1], k as f64]) * scale;
        [c(0), c(1), c(2)]
    }

    /// The file's value for (i, o), cosine of o included; 0 unless both are above the horizon.
    pub fn value(&self, i: DVec3, o: DVec3) -> [f64; 3] {
        if i.z <= 0.0 || o.z <= 0.0 {
            return [0.0; 3];
        }
        let Some(m) = (i + o).try_normalize() else {
            return [0.0; 3];
        };
        let q = self.query(i);
        let u_m = self.u_m(m, &q);
        let (s, _) = self.vndf.invert(u_m, &q.params);
        finite_or_zero(self.value_at(s, u_m, &q))
    }

    /// The solid-angle density with which [`RglTables::sample`] draws o given i.
    pub fn pdf(&self, i: DVec3, o: DVec3) -> f64 {
        if i.z <= 0.0 || o.z <= 0.0 {
            return 0.0;
        }
        let Some(m) = (i + o).try_normalize() else {
            return 0.0;
        };
        let q = self.query(i);
        let u_m = self.u_m(m, &q);
        let (s, vndf_pdf) = self.vndf.invert(u_m, &q.params);
        let p = vndf_pdf * self.luminance.eval(s, &q.params) / jacobian(u_m[0], m, i);
        if p.is_finite() && p > 0.0 {
            p
        } else {
            0.0
        }
    }

    /// The half vector drawn from the vndf square's point `s` given i, with its u point.
    fn half_vector(&self, s: [f64; 2], q: &Query) -> Option<(DVec3, [f64; 2], f64)> {
        let (u_m, pdf) = self.vndf.sample(s, &q.params);
        if !(u_m[0].is_finite() && u_m[1].is_finite()) {
            return None;
        }
        let mut phi_m = u_to_phi(u_m[1]);
        if self.isotropic {
            phi_m += q.phi_i;
        }
        Some((spherical::from_angles(phi_m, u_to_theta(u_m[0])), u_m, pdf))
    }

    /// Draw o given i from two uniform numbers: luminance warp, vndf warp, reflection.
    /// `None` when i is below the horizon or the tables give no direction; the direction
    /// may lie below the horizon (its density is then 0).
    pub fn sample(&self, i: DVec3, u: [f64; 2]) -> Option<DVec3> {
        if i.z <= 0.0 {
            return None;
        }
        let q = self.query(i);
        // The reference swaps the two numbers.
        let (s, _) = self.luminance.sample([u[1], u[0]], &q.params);
        if !(s[0].is_finite() && s[1].is_finite()) {
            return None;
        }
        let (m, _, _) = self.half_vector(s, &q)?;
        let o = reflect(i, m);
        o.is_finite().then(|| o.normalize())
    }

    /// The albedo of direction i on the grid node (φ_i, θ_i): the mean of value / vndf
    /// density (the estimator of the vndf warp with uniform input) over a grid of its square.
    fn node_albedo(&self, phi_i: f64, theta_i: f64) -> [f64; 3] {
        let i = spherical::from_angles(phi_i, theta_i.min(PI / 2.0 - 1e-6));
        let q = self.query(i);
        let n = ALBEDO_GRID;
        let mut sum = [0.0; 3];
        for k in 0..n * n {
            let s = [
                ((k % n) as f64 + 0.5) / n as f64,
                ((k / n) as f64 + 0.5) / n as f64,
            ];
            let Some((m, u_m, pdf_u)) = self.half_vector(s, &q) else {
                continue;
            };
            let o = reflect(i, m);
            if o.z <= 0.0 || pdf_u.is_nan() || pdf_u <= 0.0 {
                continue;
            }
            let v = self.value_at(s, u_m, &q);
            let p = pdf_u / jacobian(u_m[0], m, i);
            for (acc, x) in sum.iter_mut().zip(v) {
                let x = x / p;
                if x.is_finite() {
                    *acc += x / (n * n) as f64;
                }
            }
        }
        sum
    }

    /// The albedo of every (φ_i, θ_i) node, φ_i slowest.
    pub fn node_albedos(&self) -> Vec<[f64; 3]> {
        let mut out = Vec::with_capacity(self.phi_i.len() * self.theta_i.len());
        for &p in &self.phi_i {
            for &t in &self.theta_i {
                out.push(self.node_albedo(p, t));
            }
        }
        out
    }
}

fn finite_or_zero(v: [f64; 3]) -> [f64; 3] {
    v.map(|x| if x.is_finite() { x } else { 0.0 })
}

/// The f32 values of a required field, checked: its type, rank, and finite values.
fn floats(t: &TensorFile, name: &str, rank: usize) -> Result<(Vec<usize>, Vec<f32>), String> {
    let f = field(t, name)?;
    if f.dtype != DType::F32 || f.shape.len() != rank {
        return Err(format!(
            "field `{name}` is {:?} of rank {}, expected F32 of rank {rank}",
            f.dtype,
            f.shape.len()
        ));
    }
    let v = f.as_f32().unwrap_or_default();
    if let Some(k) = v.iter().position(|x| !x.is_finite()) {
        return Err(format!("field `{name}` holds {} at element {k}", v[k]));
    }
    Ok((f.shape.clone(), v))
}

fn field<'a>(t: &'a TensorFile, name: &str) -> Result<&'a Field, String> {
    t.fields.get(name).ok_or_else(|| {
        if name == "rgb" && t.fields.contains_key("spectra") {
            "a spectral file (it has `spectra`, no `rgb`): bbm reads RGL's RGB files \
             (`*_rgb.bsdf`)"
                .to_string()
        } else {
            format!("the field `{name}` is missing")
        }
    })
}

fn non_negative(name: &str, v: &[f32]) -> Result<(), String> {
    match v.iter().position(|&x| x < 0.0) {
        Some(k) => Err(format!(
            "field `{name}` has the negative density {} at element {k}",
            v[k]
        )),
        None => Ok(()),
    }
}

impl RglTables {
    /// The tables of a parsed tensor file, every field checked.
    pub fn from_tensor(t: &TensorFile) -> Result<RglTables, String> {
        let (_, theta_i) = floats(t, "theta_i", 1)?;
        let (_, phi_i) = floats(t, "phi_i", 1)?;
        let (ndf_s, ndf) = floats(t, "ndf", 2)?;
        let (sigma_s, sigma) = floats(t, "sigma", 2)?;
        let (vndf_s, vndf) = floats(t, "vndf", 4)?;
        let (lum_s, lum) = floats(t, "luminance", 4)?;
        let (rgb_s, rgb) = floats(t, "rgb", 5)?;
        let (nt, np) = (theta_i.len(), phi_i.len());
        let per_node = |s: &[usize]| s[0] == np && s[1] == nt;
        if !(per_node(&vndf_s) && per_node(&lum_s) && per_node(&rgb_s)) {
            return Err(format!(
                "`vndf` {vndf_s:?}, `luminance` {lum_s:?} and `rgb` {rgb_s:?} must start with \
                 the φ_i and θ_i counts [{np}, {nt}]"
            ));
        }
        if lum_s[2] != lum_s[3] || rgb_s[2] != 3 || rgb_s[3..] != lum_s[2..] {
            return Err(format!(
                "`luminance` {lum_s:?} must be square and `rgb` {rgb_s:?} its size with 3 channels"
            ));
        }
        non_negative("vndf", &vndf)?;
        non_negative("luminance", &lum)?;
        let jac = field(t, "jacobian")?;
        if jac.dtype != DType::U8 || jac.shape != [1] {
            return Err("field `jacobian` must be one u8".into());
        }
        let desc = field(t, "description")?;
        if desc.dtype != DType::U8 || desc.shape.len() != 1 {
            return Err("field `description` must be a u8 string".into());
        }
        let grid = |v: &[f32]| v.iter().map(|&x| x as f64).collect::<Vec<f64>>();
        let (theta_g, phi_g) = (grid(&theta_i), grid(&phi_i));
        let isotropic = np <= 2;
        if !isotropic {
            let span = phi_g[np - 1] - phi_g[0];
            if ((2.0 * PI) / span).round() != 1.0 {
                return Err(format!(
                    "an anisotropic file whose φ_i grid spans {span:.4} rad: only files \
                     covering the full 2π are read"
                ));
            }
        }
        let node = vec![phi_g.clone(), theta_g.clone()];
        let sh = |s: &[usize]| (s[s.len() - 1], s[s.len() - 2]);
        let named = |what: &'static str| move |e: String| format!("`{what}`: {e}");
        let tables = RglTables {
            ndf: Marginal2D::new(sh(&ndf_s), &ndf, vec![], false).map_err(named("ndf"))?,
            sigma: Marginal2D::new(sh(&sigma_s), &sigma, vec![], false).map_err(named("sigma"))?,
            vndf: Marginal2D::new(sh(&vndf_s), &vndf, node.clone(), true).map_err(named("vndf"))?,
            luminance: Marginal2D::new(sh(&lum_s), &lum, node, true).map_err(named("luminance"))?,
            rgb: Marginal2D::new(
                sh(&rgb_s),
                &rgb,
                vec![phi_g.clone(), theta_g.clone(), vec![0.0, 1.0, 2.0]],
                false,
            )
            .map_err(named("rgb"))?,
            isotropic,
            jacobian: jac.bytes[0] != 0,
            theta_i: theta_g,
            phi_i: phi_g,
            description: String::from_utf8_lossy(&desc.bytes).into_owned(),
        };
        Ok(tables)
    }
}

/// A measured (or exported) BRDF in RGL's `.bsdf` format.
pub struct Rgl {
    filename: String,
    tables: RglTables,
    /// Albedo per (φ_i, θ_i) node, φ_i slowest.
    albedo: Vec<[f64; 3]>,
}

impl fmt::Debug for Rgl {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Rgl")
            .field("filename", &self.filename)
            .finish_non_exhaustive()
    }
}

impl Rgl {
    /// Decode a `.bsdf` file's bytes; `name` names the file in errors.
    pub fn from_bytes(name: &str, bytes: &[u8]) -> Result<Rgl, ModelError> {
        let err = |e: String| ModelError(format!("{name}: not a readable RGL .bsdf file: {e}"));
        let tensor = TensorFile::parse(bytes).map_err(err)?;
        let tables = RglTables::from_tensor(&tensor).map_err(err)?;
        let albedo = tables.node_albedos();
        Ok(Rgl {
            filename: name.to_string(),
            tables,
            albedo,
        })
    }

    /// Load the `.bsdf` file `filename`.
    pub fn open(filename: &str) -> Result<Rgl, ModelError> {
        let path = Path::new(filename);
        let read = || -> std::io::Result<Vec<u8>> {
            let len = std::fs::metadata(path)?.len();
            if len > MAX_FILE_BYTES {
                return Err(std::io::Error::other(format!(
                    "{len} bytes, more than the {MAX_FILE_BYTES} bbm reads"
                )));
            }
            std::fs::read(path)
        };
        let bytes = read()
            .map_err(|e| ModelError(format!("{filename}: cannot read RGL .bsdf file: {e}")))?;
        Self::from_bytes(filename, &bytes)
    }

    /// The decoded tables.
    pub fn tables(&self) -> &RglTables {
        &self.tables
    }

    fn build(p: &Params, _: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
        Ok(Box::new(Rgl::open(p.text("filename"))?))
    }

    /// The albedo for the conditioning direction i, interpolated between the nodes.
    fn albedo_at(&self, i: DVec3) -> Spectrum {
        let t = &self.tables;
        let (theta, phi) = (elevation(i), i.y.atan2(i.x));
        let weights = |g: &[f64], x: f64| -> [(usize, f64); 2] {
            if g.len() == 1 {
                return [(0, 1.0), (0, 0.0)];
            }
            let k = find_interval(g.len(), |j| g[j] <= x);
            let w = ((x - g[k]) / (g[k + 1] - g[k])).clamp(0.0, 1.0);
            let w = if w.is_nan() { 0.0 } else { w };
            [(k, 1.0 - w), (k + 1, w)]
        };
        let mut out = [0.0; 3];
        for (p, wp) in weights(&t.phi_i, phi) {
            for (q, wq) in weights(&t.theta_i, theta) {
                let a = self.albedo[p * t.theta_i.len() + q];
                for (o, a) in out.iter_mut().zip(a) {
                    *o += wp * wq * a;
                }
            }
        }
        Spectrum(out)
    }
}

impl Bsdf for Rgl {
    fn name(&self) -> &'static str {
        "Rgl"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        vec![ParamValue::Text(self.filename.clone().into())]
    }
    /// Like Merl: `Rgl("<filename>")`, the file name positional and quoted.
    fn write_string(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Rgl({})", ParamValue::Text(self.filename.clone().into()))
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if !c.contains(Component::ALL) || wi.z <= 0.0 {
            return Spectrum::ZERO;
        }
        Spectrum(self.tables.value(wo, wi)) / wi.z
    }
    fn sample(&self, wo: DVec3, u: [f64; 2], c: Component, _: TransportMode) -> Option<BsdfSample> {
        if !c.contains(Component::ALL) || !valid_u(u) {
            return None;
        }
        let wi = self.tables.sample(wo, u)?;
        Some(BsdfSample {
            direction: wi,
            pdf: self.tables.pdf(wo, wi),
            component: Component::SPECULAR,
        })
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, _: TransportMode) -> f64 {
        if !c.contains(Component::ALL) {
            return 0.0;
        }
        self.tables.pdf(wo, wi)
    }
    fn reflectance(&self, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if !c.contains(Component::ALL) || wo.z <= 0.0 {
            return Spectrum::ZERO;
        }
        self.albedo_at(wo)
    }
}

inventory::submit! {
    ModelRegistration {
        name: "Rgl",
        description: "BRDF tabulated in RGL's adaptive parameterisation (.bsdf file, RGB)",
        citation: "Dupuy, Jakob 2018, An Adaptive Parameterization for Efficient Material Acquisition and Rendering, ACM TOG 37(6) (SIGGRAPH Asia)",
        params: PARAMS,
        build: Rgl::build,
        // The tables are conditioned on one direction and interpolated in it: swapping the
        // directions changes the value by the interpolation error.
        reciprocal: false,
        importance_samples_eval: true,
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A small valid file: `n` θ_i nodes, uniform vndf and luminance warps, and rgb values
    /// `c` without the D/(4σ) factor (jacobian 0), so that the value is `c` everywhere.
    pub(crate) fn synthetic(c: [f32; 3]) -> TensorFile {
        let (nt, nv) = (3, 4);
        let mut t = TensorFile::default();
        let mut put = |n: &str, f: Field| {
            t.fields.insert(n.to_string(), f);
        };
        put("theta_i", Field::f32(vec![nt], &[0.0, 0.7, 1.5]));
        put("phi_i", Field::f32(vec![1], &[0.0]));
        put("ndf", Field::f32(vec![2, 2], &[1.0; 4]));
        put("sigma", Field::f32(vec![2, 2], &[1.0; 4]));
        put(
            "vndf",
            Field::f32(vec![1, nt, nv, nv], &vec![1.0; nt * nv * nv]),
        );
        put(
            "luminance",
            Field::f32(vec![1, nt, nv, nv], &vec![1.0; nt * nv * nv]),
        );
        let rgb: Vec<f32> = (0..nt * 3 * nv * nv)
            .map(|k| c[(k / (nv * nv)) % 3])
            .collect();
        put("rgb", Field::f32(vec![1, nt, 3, nv, nv], &rgb));
        put("jacobian", Field::u8(&[0]));
        put("description", Field::u8(b"synthetic"));
        t
    }

    fn open(t: &TensorFile) -> Result<Rgl, ModelError> {
        Rgl::from_bytes("t.bsdf", &t.encode())
    }

    #[test]
    fn a_constant_file_evaluates_to_its_value_over_the_cosine() {
        let m = open(&synthetic([0.2, 0.4, 0.6])).unwrap();
        let wi = DVec3::new(0.3, -0.2, 0.9).normalize();
        let wo = DVec3::new(-0.5, 0.1, 0.8).normalize();
        let v = m.eval(wi, wo, Component::ALL, TransportMode::Radiance);
        for (c, want) in [0.2, 0.4, 0.6].into_iter().enumerate() {
            assert!((v[c] - want / wi.z).abs() < 1e-6, "{v:?}");
        }
        assert_eq!(
            m.eval(-wi, wo, Component::ALL, TransportMode::Radiance),
            Spectrum::ZERO
        );
        assert_eq!(
            m.eval(wi, wo, Component::DIFFUSE, TransportMode::Radiance),
            Spectrum::ZERO
        );
    }

    #[test]
    fn samples_carry_the_pdf_and_the_pdf_integrates_to_the_sampled_mass() {
        let m = open(&synthetic([0.5; 3])).unwrap();
        let wo = DVec3::new(0.4, 0.1, 0.9).normalize();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
        let (n, mut above) = (20_000, 0);
        for _ in 0..n {
            let u = [rng.gen::<f64>(), rng.gen::<f64>()];
            let s = m
                .sample(wo, u, Component::ALL, TransportMode::Radiance)
                .unwrap();
            let p = m.pdf(s.direction, wo, Component::ALL, TransportMode::Radiance);
            assert!((s.pdf - p).abs() <= 1e-12 * p);
            above += usize::from(s.direction.z > 0.0);
        }
        // ∫ pdf over the hemisphere (uniform directions) against the share of samples above.
        let mut integral = 0.0;
        for _ in 0..n {
            let wi = spherical::from_angles(2.0 * PI * rng.gen::<f64>(), rng.gen::<f64>().acos());
            integral +=
                m.pdf(wi, wo, Component::ALL, TransportMode::Radiance) * 2.0 * PI / n as f64;
        }
        let share = above as f64 / n as f64;
        assert!((integral - share).abs() < 0.03, "{integral} vs {share}");
    }

    #[test]
    fn reflectance_is_the_mean_of_value_over_vndf_density() {
        // Value c (cosine included) over the vndf density: the albedo is c ∫ 1 dω over the
        // reflected directions above the horizon, weighted by the warp: check it against a
        // Monte Carlo estimate through sample().
        // At a θ_i node (0.7): between nodes the albedo is interpolated linearly in θ_i.
        let m = open(&synthetic([0.3; 3])).unwrap();
        let wo = spherical::from_angles(1.0, 0.7);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let n = 40_000;
        let mut mc = 0.0;
        for _ in 0..n {
            let u = [rng.gen::<f64>(), rng.gen::<f64>()];
            let s = m
                .sample(wo, u, Component::ALL, TransportMode::Radiance)
                .unwrap();
            if s.pdf > 0.0 {
                let f = m.eval(s.direction, wo, Component::ALL, TransportMode::Radiance)[0];
                mc += f * s.direction.z / s.pdf / n as f64;
            }
        }
        let r = m.reflectance(wo, Component::ALL, TransportMode::Radiance)[0];
        assert!((r - mc).abs() < 0.03 * mc, "{r} vs {mc}");
    }

    #[test]
    fn bad_files_are_clear_errors() {
        let err = |t: &TensorFile| open(t).unwrap_err().0;
        let mut t = synthetic([0.5; 3]);
        t.fields.remove("vndf");
        assert!(err(&t).contains("`vndf` is missing"), "{}", err(&t));
        let mut t = synthetic([0.5; 3]);
        let rgb = t.fields.remove("rgb").unwrap();
        t.fields.insert("spectra".into(), rgb);
        assert!(err(&t).contains("spectral file"), "{}", err(&t));
        let mut t = synthetic([0.5; 3]);
        t.fields.insert(
            "ndf".into(),
            Field::f32(vec![2, 2], &[1.0, f32::NAN, 1.0, 1.0]),
        );
        assert!(err(&t).contains("`ndf` holds NaN"), "{}", err(&t));
        let mut t = synthetic([0.5; 3]);
        t.fields
            .insert("ndf".into(), Field::f32(vec![1, 4], &[1.0; 4]));
        assert!(
            err(&t).contains("`ndf`") && err(&t).contains("2 × 2"),
            "{}",
            err(&t)
        );
        let mut t = synthetic([0.5; 3]);
        t.fields.insert(
            "luminance".into(),
            Field::f32(vec![1, 3, 4, 4], &[-1.0; 48]),
        );
        assert!(err(&t).contains("negative density"), "{}", err(&t));
        let mut t = synthetic([0.5; 3]);
        t.fields
            .insert("theta_i".into(), Field::f32(vec![2], &[0.0, 1.0]));
        assert!(err(&t).contains("θ_i counts"), "{}", err(&t));
        let mut t = synthetic([0.5; 3]);
        t.fields
            .insert("phi_i".into(), Field::f32(vec![3], &[0.0, 0.5, 1.0]));
        assert!(
            err(&t).contains("θ_i counts") || err(&t).contains("2π"),
            "{}",
            err(&t)
        );
        let mut bytes = synthetic([0.5; 3]).encode();
        bytes[12] = 2;
        let e = Rgl::from_bytes("t.bsdf", &bytes).unwrap_err().0;
        assert!(e.starts_with("t.bsdf:") && e.contains("version 2.0"), "{e}");
        let e = Rgl::open("/nonexistent/x.bsdf").unwrap_err().0;
        assert!(e.contains("/nonexistent/x.bsdf"), "{e}");
    }

    #[test]
    fn mutated_files_never_panic() {
        // Fuzzing: random byte flips, truncations and length fields set to extremes; every
        // outcome is a model or an error, and a model answers every query without panicking.
        let good = synthetic([0.4, 0.5, 0.6]).encode();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(11);
        let (mut ok, mut refused) = (0, 0);
        for round in 0..3000 {
            let mut b = good.clone();
            for _ in 0..1 + round % 4 {
                let k = rng.gen_range(0..b.len());
                b[k] = match rng.gen_range(0..4) {
                    0 => rng.gen(),
                    1 => 0xff,
                    2 => 0,
                    _ => b[k] ^ (1 << rng.gen_range(0..8)),
                };
            }
            if round % 7 == 0 {
                b.truncate(rng.gen_range(0..b.len()));
            }
            match Rgl::from_bytes("f.bsdf", &b) {
                Ok(m) => {
                    ok += 1;
                    let wo = DVec3::new(0.2, 0.3, 0.93).normalize();
                    let s = m.sample(wo, [0.3, 0.7], Component::ALL, TransportMode::Radiance);
                    let wi = s.map_or(DVec3::Z, |s| s.direction);
                    let _ = m.eval(wi, wo, Component::ALL, TransportMode::Radiance);
                    let _ = m.pdf(wi, wo, Component::ALL, TransportMode::Radiance);
                    let _ = m.reflectance(wo, Component::ALL, TransportMode::Radiance);
                }
                Err(e) => {
                    refused += 1;
                    assert!(e.0.starts_with("f.bsdf: "), "{}", e.0);
                }
            }
        }
        assert!(ok > 100 && refused > 100, "{ok} read, {refused} refused");
    }
}
