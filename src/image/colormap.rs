//! False colour: a scalar per pixel through a colour map over a value range.
//!
//! The maps are the `colorous` crate's ports of d3-scale-chromatic: the perceptually uniform
//! sequential maps of matplotlib (viridis, magma, inferno, plasma, cividis) and ColorBrewer's
//! diverging red-blue for signed differences (blue below zero, white at zero, red above).
//! The value range is linear or logarithmic; a diverging map's range is symmetric about zero.
//! Values beyond the range take the end colours; NaN is mid grey.

use crate::error::{Error, Result};

/// A colour map, or none (true colour through the exposure).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorMap {
    Viridis,
    Magma,
    Inferno,
    Plasma,
    Cividis,
    /// Diverging red-blue for signed values (differences)
    RdBu,
    /// True colour (RGB through the exposure, no colour bar)
    TrueColour,
}

impl ColorMap {
    pub fn name(self) -> &'static str {
        match self {
            ColorMap::Viridis => "viridis",
            ColorMap::Magma => "magma",
            ColorMap::Inferno => "inferno",
            ColorMap::Plasma => "plasma",
            ColorMap::Cividis => "cividis",
            ColorMap::RdBu => "rdbu",
            ColorMap::TrueColour => "none",
        }
    }

    /// Whether the map shows signed values about zero.
    pub fn is_diverging(self) -> bool {
        self == ColorMap::RdBu
    }

    /// The colour at t ∈ [0, 1] (sRGB bytes); t is clamped, NaN is grey.
    pub fn rgb8(self, t: f64) -> [u8; 3] {
        if t.is_nan() {
            return NAN_COLOUR;
        }
        let t = t.clamp(0.0, 1.0);
        let c = match self {
            ColorMap::Viridis => colorous::VIRIDIS.eval_continuous(t),
            ColorMap::Magma => colorous::MAGMA.eval_continuous(t),
            ColorMap::Inferno => colorous::INFERNO.eval_continuous(t),
            ColorMap::Plasma => colorous::PLASMA.eval_continuous(t),
            ColorMap::Cividis => colorous::CIVIDIS.eval_continuous(t),
            // d3's RdBu runs from red to blue; negative values are blue here.
            ColorMap::RdBu => colorous::RED_BLUE.eval_continuous(1.0 - t),
            ColorMap::TrueColour => {
                let g = crate::image::srgb8(t);
                return [g; 3];
            }
        };
        [c.r, c.g, c.b]
    }
}

/// The colour of a NaN value.
pub const NAN_COLOUR: [u8; 3] = [128, 128, 128];

/// How values are spread over the map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    Linear,
    Log,
}

/// The values that the two ends of a colour map stand for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    pub lo: f64,
    pub hi: f64,
    pub scale: Scale,
}

/// Decades a logarithmic range spans at most.
pub const MAX_LOG_DECADES: f64 = 6.0;

/// The percentile of the non-zero values a logarithmic range starts at (unless that spans
/// more than [`MAX_LOG_DECADES`]).
pub const LOG_LOW_PERCENTILE: f64 = 1.0;

impl Range {
    /// A range from zero (or −hi for a diverging map) to `hi`; a logarithmic one starts at
    /// the [`LOG_LOW_PERCENTILE`]th percentile of the positive `values`, within
    /// [hi·10^−6, hi/10].
    pub fn new(hi: f64, scale: Scale, diverging: bool, values: &[f64]) -> Result<Range> {
        let hi = if hi.is_finite() && hi > 0.0 { hi } else { 1.0 };
        match (scale, diverging) {
            (Scale::Log, true) => Err(Error::Usage(
                "--log does not apply to a diverging colour map (it shows signed values)".into(),
            )),
            (Scale::Linear, true) => Ok(Range { lo: -hi, hi, scale }),
            (Scale::Linear, false) => Ok(Range { lo: 0.0, hi, scale }),
            (Scale::Log, false) => {
                let floor = hi * 10f64.powf(-MAX_LOG_DECADES);
                let below: Vec<f64> = values.iter().copied().filter(|v| *v < hi).collect();
                let lo = crate::image::exposure::percentile_of_nonzero(&below, LOG_LOW_PERCENTILE)
                    .unwrap_or(floor)
                    .clamp(floor, hi / 10.0);
                Ok(Range { lo, hi, scale })
            }
        }
    }

    /// The position of a value on the map, 0 at `lo` and 1 at `hi` (not clamped).
    pub fn t(&self, v: f64) -> f64 {
        match self.scale {
            Scale::Linear => (v - self.lo) / (self.hi - self.lo),
            Scale::Log if v <= 0.0 => f64::NEG_INFINITY,
            Scale::Log => (v / self.lo).ln() / (self.hi / self.lo).ln(),
        }
    }

    /// The value at position t (the inverse of [`Range::t`]).
    pub fn value(&self, t: f64) -> f64 {
        match self.scale {
            Scale::Linear => self.lo + t * (self.hi - self.lo),
            Scale::Log => self.lo * (self.hi / self.lo).powf(t),
        }
    }

    /// `linear 0 … 3.2e-05` or `log 1e-07 … 1e-03`.
    pub fn describe(&self) -> String {
        format!(
            "{} {} … {}",
            match self.scale {
                Scale::Linear => "linear",
                Scale::Log => "log",
            },
            short(self.lo),
            short(self.hi)
        )
    }
}

/// A number in at most 4 significant digits, as the colour bar labels it.
pub fn short(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.3e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        format!("{m}e{e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_have_their_published_ends() {
        // matplotlib's viridis runs from #440154 to #fde725.
        assert_eq!(ColorMap::Viridis.rgb8(0.0), [0x44, 0x01, 0x54]);
        assert_eq!(ColorMap::Viridis.rgb8(1.0), [0xfd, 0xe7, 0x25]);
        assert_eq!(ColorMap::Viridis.rgb8(7.0), ColorMap::Viridis.rgb8(1.0));
        assert_eq!(ColorMap::Magma.rgb8(f64::NAN), NAN_COLOUR);
        // the diverging map: blue below, near white in the middle, red above
        let (b, w, r) = (
            ColorMap::RdBu.rgb8(0.0),
            ColorMap::RdBu.rgb8(0.5),
            ColorMap::RdBu.rgb8(1.0),
        );
        assert!(b[2] > b[0] && r[0] > r[2], "{b:?} {r:?}");
        assert!(w.iter().all(|&c| c > 230), "{w:?}");
    }

    #[test]
    fn sequential_maps_get_brighter() {
        for m in [ColorMap::Viridis, ColorMap::Magma, ColorMap::Inferno] {
            let lum = |t: f64| {
                let c = m.rgb8(t);
                0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64
            };
            for i in 0..20 {
                let (a, b) = (i as f64 / 20.0, (i + 1) as f64 / 20.0);
                assert!(lum(b) > lum(a), "{m:?} at {a}");
            }
        }
    }

    #[test]
    fn ranges_map_and_invert() {
        let lin = Range::new(4.0, Scale::Linear, false, &[]).unwrap();
        assert_eq!((lin.lo, lin.t(1.0), lin.value(0.5)), (0.0, 0.25, 2.0));
        let div = Range::new(2.0, Scale::Linear, true, &[]).unwrap();
        assert_eq!((div.t(-2.0), div.t(0.0), div.t(2.0)), (0.0, 0.5, 1.0));
        // log: from the 1st percentile of the positive values below hi
        let v: Vec<f64> = (1..=100).map(|i| i as f64 * 1e-3).collect();
        let log = Range::new(0.1, Scale::Log, false, &v).unwrap();
        assert_eq!(log.lo, 1e-3);
        assert!((log.t(1e-2) - 0.5).abs() < 1e-12);
        assert!((log.value(0.5) - 1e-2).abs() < 1e-15);
        assert_eq!(log.t(0.0), f64::NEG_INFINITY);
        // bounded to 6 decades, and at least one
        let wide = Range::new(1.0, Scale::Log, false, &[1e-12, 0.5]).unwrap();
        assert_eq!(wide.lo, 1e-6);
        let narrow = Range::new(1.0, Scale::Log, false, &[0.9]).unwrap();
        assert_eq!(narrow.lo, 0.1);
        assert!(Range::new(1.0, Scale::Log, true, &[]).is_err());
        assert_eq!(log.describe(), "log 0.001 … 0.1");
    }

    #[test]
    fn short_numbers() {
        assert_eq!(short(0.0), "0");
        assert_eq!(short(3.2e-5), "3.2e-5");
        assert_eq!(short(0.25), "0.25");
        assert_eq!(short(1234.6), "1235");
        assert_eq!(short(-0.00123456), "-0.001235");
        assert_eq!(short(12346.0), "1.235e4");
        assert_eq!(short(1.0), "1");
    }
}
