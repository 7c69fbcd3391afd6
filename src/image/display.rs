//! Display transforms: how an image of raw values becomes an 8-bit picture people can read.
//!
//! PFM and EXR keep the raw values; PNG and PPM are display formats and go through a
//! [`Transform`]: either true colour (RGB times the exposure, sRGB-encoded) or false colour (a
//! pixel's Rec. 709 luminance, which is its value for the grey pdf and sample plots, through a
//! colour map over a value range). The transform is resolved once per picture (or once for a
//! row of pictures that must share a scale, see [`Transform::shared`]) and describes itself
//! for the summary line, so a colour in the picture can be read back as a value.

use super::colormap::{ColorMap, Range, Scale};
use super::exposure::{Exposure, White};
use super::Image;
use crate::error::Result;

/// What the user asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisplayOptions {
    pub exposure: Exposure,
    pub colormap: ColorMap,
    /// Logarithmic scale.
    pub log: bool,
    /// No annotation (colour bar, axes): the picture has the image's size.
    pub bare: bool,
}

impl DisplayOptions {
    /// True colour with automatic exposure (render-sphere's default).
    pub const TRUE_COLOUR: DisplayOptions = DisplayOptions {
        exposure: Exposure::Auto,
        colormap: ColorMap::TrueColour,
        log: false,
        bare: false,
    };
    /// Viridis over an automatic range (plot's default).
    pub const FALSE_COLOUR: DisplayOptions = DisplayOptions {
        exposure: Exposure::Auto,
        colormap: ColorMap::Viridis,
        log: false,
        bare: false,
    };

    fn scale(&self) -> Scale {
        if self.log {
            Scale::Log
        } else {
            Scale::Linear
        }
    }
}

/// A resolved display transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Transform {
    /// RGB / white, sRGB-encoded (log: each channel's position on the range, as a grey code).
    TrueColour { white: White, range: Range },
    /// Luminance through a colour map.
    Mapped {
        map: ColorMap,
        range: Range,
        auto: bool,
    },
}

/// Rec. 709 luminance of linear RGB (the value itself for a grey pixel).
#[inline]
pub fn luminance(p: [f64; 3]) -> f64 {
    0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]
}

/// The level of a pixel that the exposure looks at: the largest channel in true colour, the
/// luminance's magnitude in false colour.
fn level(p: [f64; 3], map: ColorMap) -> f64 {
    match map {
        ColorMap::TrueColour => p[0].max(p[1]).max(p[2]),
        _ => luminance(p).abs(),
    }
}

impl Transform {
    /// The transform of one image.
    pub fn of(img: &Image, o: &DisplayOptions) -> Result<Transform> {
        Transform::shared(&[img], o)
    }

    /// One transform for several images (a row of a report): the automatic exposure looks at
    /// all of them, so equal colours mean equal values across the row.
    pub fn shared(imgs: &[&Image], o: &DisplayOptions) -> Result<Transform> {
        let levels: Vec<f64> = imgs
            .iter()
            .flat_map(|i| i.pixels().iter().map(|p| level(*p, o.colormap)))
            .collect();
        let white = o.exposure.white(&levels);
        let range = Range::new(white.value, o.scale(), o.colormap.is_diverging(), &levels)?;
        Ok(match o.colormap {
            ColorMap::TrueColour => Transform::TrueColour { white, range },
            map => Transform::Mapped {
                map,
                range,
                auto: white.auto,
            },
        })
    }

    /// The 8-bit colour of a pixel.
    #[inline]
    pub fn pixel(&self, p: [f64; 3]) -> [u8; 3] {
        match self {
            Transform::TrueColour { white, range } => match range.scale {
                Scale::Linear => p.map(|c| super::srgb8(c / white.value)),
                Scale::Log => p.map(|c| {
                    let t = range.t(c);
                    if t.is_nan() {
                        0
                    } else {
                        (t.clamp(0.0, 1.0) * 255.0).round() as u8
                    }
                }),
            },
            Transform::Mapped { map, range, .. } => map.rgb8(range.t(luminance(p))),
        }
    }

    /// The colour map and its range, for a colour bar (none in true colour).
    pub fn bar(&self) -> Option<(ColorMap, Range)> {
        match *self {
            Transform::Mapped { map, range, .. } => Some((map, range)),
            Transform::TrueColour { .. } => None,
        }
    }

    /// Every pixel's colour, row-major, 3 bytes each.
    pub fn apply(&self, img: &Image) -> Vec<u8> {
        img.pixels().iter().flat_map(|p| self.pixel(*p)).collect()
    }

    /// What the summary line says: `exposure +6.64 stops (auto: white = 0.01, the 99.5th
    /// percentile of non-zero pixels), sRGB` or `viridis of luminance, linear 0 … 3.2e-5
    /// (auto: …)`.
    pub fn describe(&self) -> String {
        let auto = |on: bool| {
            if on {
                format!(
                    " (auto: the {}th percentile of the non-zero pixels)",
                    super::exposure::AUTO_PERCENTILE
                )
            } else {
                String::new()
            }
        };
        match self {
            Transform::TrueColour { white, range } => {
                let stops = white.stops() + 0.0; // no "-0.00"
                let scale = match range.scale {
                    Scale::Linear => "sRGB".to_string(),
                    Scale::Log => format!("log per channel, {}", range.describe()),
                };
                format!(
                    "exposure {}{:.2} stops, white = {}{}, {scale}",
                    if stops >= 0.0 { "+" } else { "" },
                    stops,
                    super::colormap::short(white.value),
                    auto(white.auto)
                )
            }
            Transform::Mapped {
                map,
                range,
                auto: a,
            } => {
                format!(
                    "{} of luminance, {}{}",
                    map.name(),
                    range.describe(),
                    auto(*a)
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Image {
        // 0, 1, ..., 199 along a row
        let px = (0..200).map(|i| [i as f64; 3]).collect();
        Image::from_pixels(200, 1, px).unwrap()
    }

    #[test]
    fn true_colour_auto_maps_the_percentile_to_white() {
        let t = Transform::of(&ramp(), &DisplayOptions::TRUE_COLOUR).unwrap();
        let Transform::TrueColour { white, .. } = t else {
            panic!()
        };
        assert_eq!(white.value, 199.0); // 99.5th percentile of 1..=199, nearest rank
        assert_eq!(t.pixel([199.0; 3]), [255; 3]);
        assert_eq!(t.pixel([0.0; 3]), [0; 3]);
        assert_eq!(t.pixel([99.5, 0.0, 0.0]), [super::super::srgb8(0.5), 0, 0]);
        assert!(t.describe().contains("white = 199"), "{}", t.describe());
    }

    #[test]
    fn exposure_zero_shows_raw_values() {
        let o = DisplayOptions {
            exposure: Exposure::Stops(0.0),
            ..DisplayOptions::TRUE_COLOUR
        };
        let img = Image::from_pixels(2, 1, vec![[0.5, 0.25, 1.0], [2.0, 0.0, 0.0]]).unwrap();
        let t = Transform::of(&img, &o).unwrap();
        assert_eq!(t.apply(&img), [188, 137, 255, 255, 0, 0]);
        assert!(t
            .describe()
            .starts_with("exposure +0.00 stops, white = 1, sRGB"));
    }

    #[test]
    fn a_shared_transform_looks_at_every_image() {
        let dim = Image::from_pixels(1, 1, vec![[1.0; 3]]).unwrap();
        let bright = Image::from_pixels(1, 1, vec![[4.0; 3]]).unwrap();
        let t = Transform::shared(&[&dim, &bright], &DisplayOptions::FALSE_COLOUR).unwrap();
        let (map, range) = t.bar().unwrap();
        assert_eq!((map, range.hi), (ColorMap::Viridis, 4.0));
        assert_eq!(t.pixel([1.0; 3]), ColorMap::Viridis.rgb8(0.25));
    }

    #[test]
    fn diverging_maps_signed_values_symmetrically() {
        let img = Image::from_pixels(3, 1, vec![[-2.0; 3], [0.0; 3], [1.0; 3]]).unwrap();
        let o = DisplayOptions {
            colormap: ColorMap::RdBu,
            ..DisplayOptions::FALSE_COLOUR
        };
        let t = Transform::of(&img, &o).unwrap();
        let (_, r) = t.bar().unwrap();
        assert_eq!((r.lo, r.hi), (-2.0, 2.0));
        assert_eq!(t.pixel([0.0; 3]), ColorMap::RdBu.rgb8(0.5));
        let log = DisplayOptions { log: true, ..o };
        assert!(Transform::of(&img, &log).is_err());
    }
}
