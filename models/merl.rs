//! Merl: a measured isotropic BRDF from the MIT-MERL database.
//!
//! W. Matusik, H. Pfister, M. Brand, L. McMillan, 2003, "A Data-Driven Reflectance Model",
//! ACM TOG 22(3) (SIGGRAPH 2003). The BRDF is tabulated in Rusinkiewicz's half/difference
//! angles (θ_h, θ_d, φ_d) with 90 × 90 × 180 bins (θ_h warped as √θ_h).
//!
//! File format (little-endian): three u32 (90, 90, 180), then 3 × 1,458,000 f64, channel
//! planar (all red, all green, all blue). Values are scaled by (1, 1.15, 1.66)/1500 per channel
//! at load; negative values (missing data) become 0.
//!
//! Lookup (as BBM, bbm-models.md section 4): h = normalize(i + o); d = R_y(−θ_h) R_z(−φ_h) i;
//! φ_d = 0 if i·o > 1 − eps; φ_d folded into [0, π); iφd = ⌊(φ_d/π + eps)·180⌋,
//! iθd = ⌊(θ_d/(π/2) + eps)·90⌋, iθh = ⌊√(θ_h/(π/2) + eps)·90⌋, each clamped;
//! index = (iθh·90 + iθd)·180 + iφd.
//!
//! eval(i, o) = data[index] for component All only (as BBM) and i.z, o.z ≥ 0. Sampling: the
//! tabulated half-vector sampler ([`crate::models::tabulated`]) on the θ_d = 0 slice,
//! Σ_rgb data(h, h). reflectance = (1, 1, 1) for component All (BBM's placeholder; see
//! docs/deviations.md).
//!
//! Parameter: `filename` (text, required), e.g. `Merl("data/gold-metallic-paint.binary")`.

use crate::models::tabulated::TabulatedSampler;
use crate::prelude::*;
use std::fmt;
use std::path::Path;

/// Bins in θ_h, θ_d and φ_d.
pub const DIMS: [usize; 3] = [90, 90, 180];
/// Number of entries per channel.
pub const ENTRIES: usize = 90 * 90 * 180;
/// Size in bytes of a MERL file.
pub const FILE_SIZE: usize = 12 + 3 * ENTRIES * 8;
/// Per-channel scale applied at load.
pub const SCALE: [f64; 3] = [1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0];

const PARAMS: &[ParamSpec] = &[ParamSpec::text("filename").describe("MERL .binary file")];

/// Rotation about z by angle a (counter-clockwise).
#[inline]
fn rot_z(v: DVec3, a: f64) -> DVec3 {
    let (s, c) = a.sin_cos();
    DVec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

/// Rotation about y by angle a: [[c, 0, s], [0, 1, 0], [−s, 0, c]].
#[inline]
fn rot_y(v: DVec3, a: f64) -> DVec3 {
    let (s, c) = a.sin_cos();
    DVec3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z)
}

#[inline]
fn bin(x: f64, n: usize) -> usize {
    // `as` saturates (negative → 0, NaN → 0); then clamp to n − 1.
    (x.floor() as usize).min(n - 1)
}

/// The table index of the direction pair (i, o), `None` below the horizon (section 4).
pub fn index(i: DVec3, o: DVec3) -> Option<usize> {
    if i.z < 0.0 || o.z < 0.0 {
        return None;
    }
    let h = (i + o).try_normalize()?;
    let (phi_h, theta_h) = (spherical::phi(h), spherical::theta(h));
    let d = rot_y(rot_z(i, -phi_h), -theta_h);
    let theta_d = spherical::theta(d);
    let mut phi_d = spherical::phi(d);
    if i.dot(o) > 1.0 - EPS {
        phi_d = 0.0;
    }
    if phi_d >= PI {
        phi_d -= PI;
    }
    let ipd = bin((phi_d / PI + EPS) * DIMS[2] as f64, DIMS[2]);
    let itd = bin((theta_d / (PI / 2.0) + EPS) * DIMS[1] as f64, DIMS[1]);
    let ith = bin(
        (theta_h / (PI / 2.0) + EPS).sqrt() * DIMS[0] as f64,
        DIMS[0],
    );
    Some((ith * DIMS[1] + itd) * DIMS[2] + ipd)
}

/// A direction pair (in, out) at the corner of table cell `index` (MERL's inverse map, φ_h = 0):
/// θ_h = (iθh/90)²·π/2, θ_d = (iθd/90)·π/2, φ_d = (iφd/180)·π.
pub fn directions(index: usize) -> (DVec3, DVec3) {
    let ipd = index % DIMS[2];
    let itd = (index / DIMS[2]) % DIMS[1];
    let ith = index / (DIMS[2] * DIMS[1]);
    let th = (ith as f64 / DIMS[0] as f64).powi(2) * PI / 2.0;
    let td = itd as f64 / DIMS[1] as f64 * PI / 2.0;
    let pd = ipd as f64 / DIMS[2] as f64 * PI;
    let d = spherical::from_angles(pd, td);
    let i = rot_y(d, th);
    let o = rot_y(DVec3::new(-d.x, -d.y, d.z), th);
    (i, o)
}

/// Encode raw (unscaled) values, one RGB triple per index, as a MERL file.
pub fn encode(raw: &[[f64; 3]]) -> Vec<u8> {
    let mut out = Vec::with_capacity(12 + raw.len() * 24);
    for d in DIMS {
        out.extend_from_slice(&(d as u32).to_le_bytes());
    }
    for c in 0..3 {
        for v in raw {
            out.extend_from_slice(&v[c].to_le_bytes());
        }
    }
    out
}

/// A model tabulated at MERL's resolution: its value at every cell's corner ([`directions`]),
/// divided by the per-channel [`SCALE`], so that [`decode`] gives the model's values back
/// (negative values, which MERL reads as missing, are written as they are). One batch call per
/// work unit of 8,100 cells.
pub fn tabulate(model: &dyn Bsdf) -> Vec<[f64; 3]> {
    use rayon::prelude::*;
    let unit = DIMS[1] * DIMS[2];
    let parts: Vec<Vec<[f64; 3]>> = (0..ENTRIES / unit)
        .into_par_iter()
        .map(|u| {
            let (wi, wo): (Vec<DVec3>, Vec<DVec3>) =
                (u * unit..(u + 1) * unit).map(directions).unzip();
            let mut v = vec![Spectrum::ZERO; unit];
            model.eval_batch(&wi, &wo, Component::ALL, TransportMode::Radiance, &mut v);
            v.iter()
                .map(|v| [v[0] / SCALE[0], v[1] / SCALE[1], v[2] / SCALE[2]])
                .collect()
        })
        .collect();
    parts.concat()
}

/// Write `model` tabulated at MERL's resolution ([`tabulate`]) as a MERL `.binary` file.
pub fn write(path: &Path, model: &dyn Bsdf) -> std::io::Result<()> {
    std::fs::write(path, encode(&tabulate(model)))
}

/// Decode a MERL file's bytes into scaled RGB values (negative → 0). `name` names the file in
/// errors.
pub fn decode(bytes: &[u8], name: &str) -> Result<Vec<[f64; 3]>, ModelError> {
    if bytes.len() < 12 {
        return Err(ModelError(format!(
            "{name}: not a MERL BRDF file: {} bytes, too short for the 12-byte header",
            bytes.len()
        )));
    }
    let dim = |k: usize| u32::from_le_bytes(bytes[4 * k..4 * k + 4].try_into().unwrap());
    let dims = [dim(0), dim(1), dim(2)];
    if dims.iter().zip(DIMS).any(|(&a, b)| a as usize != b) {
        return Err(ModelError(format!(
            "{name}: not a recognized MERL BRDF: header says {}×{}×{} bins, expected 90×90×180",
            dims[0], dims[1], dims[2]
        )));
    }
    if bytes.len() != FILE_SIZE {
        let what = if bytes.len() < FILE_SIZE {
            "truncated"
        } else {
            "too long"
        };
        return Err(ModelError(format!(
            "{name}: MERL BRDF file {what}: {} bytes, expected {FILE_SIZE} (12-byte header + 3 × {ENTRIES} doubles)",
            bytes.len()
        )));
    }
    let body = &bytes[12..];
    let mut data = vec![[0.0f64; 3]; ENTRIES];
    for (c, plane) in body.chunks_exact(ENTRIES * 8).enumerate() {
        for (d, b) in data.iter_mut().zip(plane.chunks_exact(8)) {
            let v = f64::from_le_bytes(b.try_into().unwrap()) * SCALE[c];
            // Negative means missing; NaN is treated the same way.
            d[c] = if v > 0.0 { v } else { 0.0 };
        }
    }
    Ok(data)
}

/// Read and decode a MERL file (the whole file at once).
pub fn load(path: &Path) -> Result<Vec<[f64; 3]>, ModelError> {
    use std::io::Read;
    let name = path.display().to_string();
    let cannot = |e: std::io::Error| ModelError(format!("{name}: cannot read MERL BRDF file: {e}"));
    let too_long = |len: u64| {
        ModelError(format!(
            "{name}: MERL BRDF file too long: {len} bytes, expected {FILE_SIZE} (12-byte header + 3 × {ENTRIES} doubles)"
        ))
    };
    let file = std::fs::File::open(path).map_err(cannot)?;
    // A larger file is refused before it is read, and a device without end after one byte
    // more than a MERL file: never read into memory whole.
    let regular = file
        .metadata()
        .ok()
        .filter(|m| m.is_file())
        .map(|m| m.len());
    if let Some(len) = regular.filter(|&l| l > FILE_SIZE as u64) {
        return Err(too_long(len));
    }
    let mut bytes = Vec::with_capacity(regular.map_or(1 << 16, |l| l as usize));
    file.take(FILE_SIZE as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() > FILE_SIZE {
        return Err(too_long(bytes.len() as u64));
    }
    decode(&bytes, &name)
}

/// A measured MERL BRDF.
pub struct Merl {
    filename: String,
    data: Vec<[f64; 3]>,
    sampler: TabulatedSampler,
}

impl fmt::Debug for Merl {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Merl")
            .field("filename", &self.filename)
            .finish_non_exhaustive()
    }
}

impl Merl {
    /// Load the MERL file `filename`.
    pub fn open(filename: &str) -> Result<Self, ModelError> {
        Ok(Self::from_data(filename, load(Path::new(filename))?))
    }

    /// A Merl model from already decoded (scaled) data, one entry per index.
    pub fn from_data(filename: &str, data: Vec<[f64; 3]>) -> Self {
        assert_eq!(data.len(), ENTRIES, "MERL data size");
        Merl {
            filename: filename.to_string(),
            data,
            sampler: TabulatedSampler::new(),
        }
    }

    /// The stored (scaled) value at (i, o), 0 below the horizon.
    pub fn lookup(&self, i: DVec3, o: DVec3) -> Spectrum {
        index(i, o).map_or(Spectrum::ZERO, |k| Spectrum(self.data[k]))
    }

    fn build(p: &Params, _: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
        Ok(Box::new(Merl::open(p.text("filename"))?))
    }

    fn backscatter(&self, h: DVec3, c: Component) -> f64 {
        if c.contains(Component::ALL) {
            self.lookup(h, h).sum()
        } else {
            0.0
        }
    }
}

impl Bsdf for Merl {
    fn name(&self) -> &'static str {
        "Merl"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        vec![ParamValue::Text(self.filename.clone().into())]
    }
    /// BBM's form: `Merl("<filename>")`, the file name positional and quoted.
    fn write_string(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "Merl({})",
            ParamValue::Text(self.filename.clone().into())
        )
    }
    fn eval(&self, wi: DVec3, wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if c.contains(Component::ALL) {
            self.lookup(wi, wo)
        } else {
            Spectrum::ZERO
        }
    }
    fn sample(&self, wo: DVec3, u: [f64; 2], c: Component, _: TransportMode) -> Option<BsdfSample> {
        self.sampler.sample(wo, u, c, |h| self.backscatter(h, c))
    }
    fn pdf(&self, wi: DVec3, wo: DVec3, c: Component, _: TransportMode) -> f64 {
        self.sampler.pdf(wi, wo, c, |h| self.backscatter(h, c))
    }
    fn reflectance(&self, _wo: DVec3, c: Component, _: TransportMode) -> Spectrum {
        if c.contains(Component::ALL) {
            Spectrum::splat(1.0)
        } else {
            Spectrum::ZERO
        }
    }
}

inventory::submit! {
    ModelRegistration {
        name: "Merl",
        description: "measured isotropic BRDF from a MIT-MERL .binary file",
        citation: "Matusik, Pfister, Brand, McMillan 2003, A Data-Driven Reflectance Model, ACM TOG 22(3) (SIGGRAPH)",
        params: PARAMS,
        build: Merl::build,
        reciprocal: true,
        importance_samples_eval: true,
        ..ModelRegistration::DEFAULT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_five_index_checks_of_the_spec() {
        let n = |x: f64, y: f64, z: f64| DVec3::new(x, y, z).normalize();
        assert_eq!(index(DVec3::Z, DVec3::Z), Some(0));
        let (a, b) = (DVec3::new(0.5, 0.0, 0.866), DVec3::new(-0.5, 0.0, 0.866));
        assert_eq!(index(a, b), Some(5400));
        assert_eq!(index(b, a), Some(5400));
        let (a, b) = (DVec3::new(0.0, 0.5, 0.866), DVec3::new(0.0, -0.5, 0.866));
        assert_eq!(index(a, b), Some(5490));
        assert_eq!(index(n(0.3, -0.05, 0.9), n(-0.4, 0.1, 0.8)), Some(311772));
        assert_eq!(index(n(0.6, 0.2, 0.7), n(0.1, 0.3, 0.9)), Some(813017));
        assert_eq!(index(n(0.6, 0.2, -0.7), DVec3::Z), None);
        // i = −o on the horizon: no half vector.
        assert_eq!(index(DVec3::X, -DVec3::X), None);
    }

    #[test]
    fn inverse_map_lands_in_its_own_cell() {
        let (mut bad, mut checked) = (0, 0);
        let mut k = 7usize;
        for _ in 0..20_000 {
            k = (k * 7919 + 104_729) % ENTRIES;
            let itd = (k / 180) % 90;
            if itd == 0 {
                continue; // θ_d = 0: φ_d is undefined there
            }
            let (i, o) = directions(k);
            if i.z < 0.0 || o.z < 0.0 {
                continue; // the cell corner lies below the horizon
            }
            checked += 1;
            if index(i, o) != Some(k) {
                bad += 1;
            }
        }
        assert_eq!(bad, 0);
        assert!(checked > 3000, "{checked}");
    }

    #[test]
    fn decode_scales_channels_and_zeroes_missing_values() {
        let mut raw = vec![[0.0; 3]; ENTRIES];
        raw[0] = [1500.0, 1500.0, 1500.0];
        raw[1] = [-1.0, -3.0, 3000.0];
        raw[ENTRIES - 1] = [3.0, 4.0, 5.0];
        let d = decode(&encode(&raw), "x").unwrap();
        assert_eq!(d[0], [1.0, 1.15, 1.66]);
        assert_eq!(d[1], [0.0, 0.0, 3000.0 * 1.66 / 1500.0]);
        assert_eq!(
            d[ENTRIES - 1],
            [3.0 / 1500.0, 4.0 * 1.15 / 1500.0, 5.0 * 1.66 / 1500.0]
        );
    }

    #[test]
    fn bad_files_are_clear_errors() {
        let good = encode(&vec![[1.0; 3]; ENTRIES]);
        let e = decode(&good[..1000], "f.binary").unwrap_err().0;
        assert!(e.contains("f.binary") && e.contains("truncated"), "{e}");
        let e = decode(&good[..5], "f.binary").unwrap_err().0;
        assert!(e.contains("f.binary") && e.contains("too short"), "{e}");
        let mut wrong = good.clone();
        wrong[8..12].copy_from_slice(&360u32.to_le_bytes());
        let e = decode(&wrong, "f.binary").unwrap_err().0;
        assert!(
            e.contains("not a recognized MERL") && e.contains("90×90×360"),
            "{e}"
        );
        let mut long = good;
        long.push(0);
        let e = decode(&long, "f.binary").unwrap_err().0;
        assert!(e.contains("too long"), "{e}");
        let e = load(Path::new("/nonexistent/dir/x.binary")).unwrap_err().0;
        assert!(e.contains("/nonexistent/dir/x.binary"), "{e}");
    }
}
