//! Reading an environment map argument: a built-in map by name (see [`super::builtin`]) or an
//! OpenEXR (`.exr`, through the exr crate bbm writes its images with) or Radiance (`.hdr`)
//! latitude-longitude file.

use super::{builtin, hdr, EnvMap};
use crate::error::{Error, Result};
use crate::spectrum::Spectrum;
use std::path::Path;

/// Largest environment map file read, in bytes (a 8192 × 4096 float EXR takes 400 MB).
pub const MAX_ENVMAP_FILE: u64 = 1 << 30;

/// What an `--envmap` argument names.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum EnvSource {
    Builtin(&'static str),
    Exr(std::path::PathBuf),
    Hdr(std::path::PathBuf),
}

impl EnvSource {
    /// Resolve an argument: a file with extension `.exr` or `.hdr` (any case), else the name
    /// of a built-in map; anything else is an error that lists both.
    pub fn parse(arg: &str) -> Result<EnvSource> {
        let path = Path::new(arg);
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("exr") => return Ok(EnvSource::Exr(path.into())),
            Some("hdr") => return Ok(EnvSource::Hdr(path.into())),
            _ => {}
        }
        builtin::NAMES
            .iter()
            .find(|n| n.eq_ignore_ascii_case(arg))
            .map(|n| EnvSource::Builtin(n))
            .ok_or_else(|| {
                Error::Usage(format!(
                    "--envmap `{}` is neither a built-in map ({}) nor a .exr or .hdr file",
                    crate::text::quote(arg),
                    builtin::NAMES.join(", ")
                ))
            })
    }

    /// The file this source reads, if any.
    pub fn path(&self) -> Option<&Path> {
        match self {
            EnvSource::Builtin(_) => None,
            EnvSource::Exr(p) | EnvSource::Hdr(p) => Some(p),
        }
    }

    /// Load the map (reading the file, bounded by [`MAX_ENVMAP_FILE`]).
    pub fn load(&self) -> Result<EnvMap> {
        match self {
            EnvSource::Builtin(name) => builtin::make(name),
            EnvSource::Exr(p) => {
                let name = p.display().to_string();
                let (w, h, px) = decode_exr(&read_bounded(p)?, &name)?;
                EnvMap::from_pixels(w, h, px, &name)
            }
            EnvSource::Hdr(p) => {
                let name = p.display().to_string();
                let (w, h, px) = hdr::decode(&read_bounded(p)?, &name)?;
                EnvMap::from_pixels(w, h, px, &name)
            }
        }
    }
}

/// A file's bytes, refused beyond [`MAX_ENVMAP_FILE`] before they are read.
fn read_bounded(path: &Path) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        return Err(Error::Input(format!("{}: not a file", path.display())));
    }
    if meta.len() > MAX_ENVMAP_FILE {
        return Err(Error::Input(format!(
            "{}: {} is larger than an environment map bbm reads ({} at most)",
            path.display(),
            crate::limits::format_bytes(meta.len()),
            crate::limits::format_bytes(MAX_ENVMAP_FILE)
        )));
    }
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// Decode an OpenEXR file's first RGB layer (its largest resolution level), the size checked
/// from the header before the pixels are allocated.
pub fn decode_exr(bytes: &[u8], name: &str) -> Result<(usize, usize, Vec<Spectrum>)> {
    use exr::prelude::*;
    let bad = |e: exr::error::Error| {
        crate::error::Error::Input(format!("{name}: not a readable EXR file: {e}"))
    };
    let meta =
        exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false).map_err(bad)?;
    let header = meta.headers.first().ok_or_else(|| {
        crate::error::Error::Input(format!("{name}: an EXR file without a layer"))
    })?;
    let (w, h) = (header.layer_size.width(), header.layer_size.height());
    super::check_size(w, h, name)?;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgb_channels(
            |res, _| {
                (
                    res.width(),
                    vec![Spectrum::ZERO; res.width() * res.height()],
                )
            },
            |(w, px): &mut (usize, Vec<Spectrum>), pos, (r, g, b): (f32, f32, f32)| {
                if let Some(p) = px.get_mut(pos.y() * *w + pos.x()) {
                    *p = Spectrum::new(r as f64, g as f64, b as f64);
                }
            },
        )
        .first_valid_layer()
        .all_attributes()
        .non_parallel()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(bad)?;
    let layer = image.layer_data;
    let (w, h) = (layer.size.width(), layer.size.height());
    Ok((w, h, layer.channel_data.pixels.1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arguments_resolve_by_extension_or_name() {
        assert_eq!(
            EnvSource::parse("a/b.EXR").unwrap(),
            EnvSource::Exr("a/b.EXR".into())
        );
        assert_eq!(
            EnvSource::parse("x.hdr").unwrap(),
            EnvSource::Hdr("x.hdr".into())
        );
        assert_eq!(EnvSource::parse("Sky").unwrap(), EnvSource::Builtin("sky"));
        let e = EnvSource::parse("sky.png").unwrap_err().to_string();
        assert!(e.contains("sky.png") && e.contains("studio"), "{e}");
    }

    #[test]
    fn an_exr_written_by_bbm_reads_back() {
        let mut img = crate::image::Image::new(6, 3);
        for y in 0..3 {
            for x in 0..6 {
                img.set(x, y, [x as f64, y as f64 * 0.5, 0.25]);
            }
        }
        let bytes = crate::image::ImageFormat::Exr.encode(&img).unwrap();
        let (w, h, px) = decode_exr(&bytes, "m.exr").unwrap();
        assert_eq!((w, h), (6, 3));
        assert_eq!(px[2 * 6 + 5], Spectrum::new(5.0, 1.0, 0.25));
        for cut in [0, 10, bytes.len() / 2] {
            let e = decode_exr(&bytes[..cut], "m.exr").unwrap_err().to_string();
            assert!(e.starts_with("m.exr"), "{e}");
        }
    }

    #[test]
    fn files_load_and_missing_or_odd_ones_are_errors() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("m.hdr");
        let px = vec![Spectrum::ONE; 16 * 8];
        std::fs::write(&p, hdr::encode(16, 8, &px)).unwrap();
        let m = EnvSource::parse(p.to_str().unwrap())
            .unwrap()
            .load()
            .unwrap();
        assert_eq!((m.width(), m.height()), (16, 8));
        let missing = EnvSource::Exr(d.path().join("none.exr")).load();
        assert!(missing.unwrap_err().to_string().contains("none.exr"));
        let dir = EnvSource::Hdr(d.path().into())
            .load()
            .unwrap_err()
            .to_string();
        assert!(dir.contains("not a file"), "{dir}");
    }
}
