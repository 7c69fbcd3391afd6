//! The built-in environment maps, made procedurally (no data files):
//!
//! - `white`: radiance 1 from every direction (the "furnace": a pixel shows the directional
//!   albedo of the BSDF for its view direction);
//! - `sky`: a blue sky brightening toward the horizon, a sun (a disc of 0.5° radius at 35°
//!   elevation, behind the viewer and to the right) and a grey ground below the horizon;
//! - `studio`: a dark room with a large key softbox to the upper left, a smaller fill to the
//!   right, a strip light behind the sphere and a dim floor.

use super::EnvMap;
use crate::error::Result;
use crate::math::DVec3;
use crate::spectrum::Spectrum;

/// The names `--envmap` accepts for the built-in maps.
pub const NAMES: [&str; 3] = ["white", "sky", "studio"];

/// Make a built-in map by its name (one of [`NAMES`]).
pub fn make(name: &str) -> Result<EnvMap> {
    match name {
        "white" => EnvMap::from_pixels(8, 4, vec![Spectrum::ONE; 32], "white"),
        "sky" => raster(1024, 512, "sky", sky),
        "studio" => raster(512, 256, "studio", studio),
        _ => Err(crate::error::Error::Usage(format!(
            "no built-in environment map `{name}` (there are {})",
            NAMES.join(", ")
        ))),
    }
}

/// A map whose pixels are `f` at their centre directions.
fn raster(w: usize, h: usize, name: &str, f: fn(DVec3) -> Spectrum) -> Result<EnvMap> {
    let pixels = (0..w * h)
        .map(|k| f(super::centre_direction(k % w, k / w, w, h)))
        .collect();
    EnvMap::from_pixels(w, h, pixels, name)
}

/// The direction at elevation `elev` above the horizon and azimuth `az` from straight ahead
/// of the camera (−z) toward its right (+x), in degrees.
fn toward(elev: f64, az: f64) -> DVec3 {
    let (e, a) = (elev.to_radians(), az.to_radians());
    DVec3::new(e.cos() * a.sin(), e.sin(), -e.cos() * a.cos())
}

fn sky(d: DVec3) -> Spectrum {
    // The sun: 0.5° radius, radiance such that it gives an irradiance of about 3 (a bright
    // directional light) beside the sky's ~1.
    let sun = toward(35.0, 150.0);
    if d.dot(sun) > 0.5f64.to_radians().cos() {
        return Spectrum::new(16000.0, 14500.0, 12500.0);
    }
    if d.y < 0.0 {
        return Spectrum::new(0.22, 0.2, 0.17);
    }
    let t = (1.0 - d.y).powi(4);
    let zenith = Spectrum::new(0.15, 0.3, 0.8);
    let horizon = Spectrum::new(0.85, 0.9, 1.0);
    zenith * (1.0 - t) + horizon * t
}

fn studio(d: DVec3) -> Spectrum {
    let boxes = [
        (toward(40.0, -135.0), 0.94, Spectrum::splat(12.0)), // key, upper left front
        (toward(15.0, 110.0), 0.985, Spectrum::new(3.0, 3.2, 3.6)), // fill, right
        (toward(55.0, 10.0), 0.995, Spectrum::splat(20.0)),  // rim, behind
    ];
    for (c, cos_r, l) in boxes {
        if d.dot(c) > cos_r {
            return l;
        }
    }
    if d.y < -0.1 {
        return Spectrum::splat(0.12);
    }
    Spectrum::splat(0.02)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_map_is_made_and_named() {
        for n in NAMES {
            let m = make(n).unwrap();
            assert_eq!(m.name(), n);
            assert!(m.sample([0.5, 0.5]).is_some());
        }
        assert!(make("moon").is_err());
    }

    #[test]
    fn the_sky_has_its_sun_where_the_doc_says() {
        let m = make("sky").unwrap();
        // behind the viewer (azimuth 150° from −z toward +x: z > 0) and up
        let sun = toward(35.0, 150.0);
        assert!(sun.z > 0.0 && sun.x > 0.0 && sun.y > 0.0);
        assert!(m.radiance(sun).mean() > 1000.0);
        assert!(m.radiance(DVec3::Y).mean() < 1.0);
        assert!(m.radiance(-DVec3::Y) == Spectrum::new(0.22, 0.2, 0.17));
    }
}
