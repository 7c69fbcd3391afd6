//! Exposure: how raw values become display values in [0, 1] for 8-bit outputs.
//!
//! `auto` finds the white level from the image itself: the [`AUTO_PERCENTILE`]th percentile of
//! its non-zero pixels (a pixel's level is its largest channel, or its colour-mapped value).
//! A number of stops `s` multiplies raw values by 2^s, so `0` shows raw values (1.0 is white)
//! and the white level is 2^−s. The white level is what the summary line reports, so a grey
//! level in the picture can be read back as a value.

use crate::error::{Error, Result};

/// The percentile of the non-zero levels that `auto` maps to white.
pub const AUTO_PERCENTILE: f64 = 99.5;

/// Largest number of stops accepted (2^±1000 still fits an f64).
pub const MAX_STOPS: f64 = 1000.0;

/// An exposure choice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exposure {
    /// White at the [`AUTO_PERCENTILE`]th percentile of the non-zero levels.
    Auto,
    /// Raw values times 2^stops.
    Stops(f64),
}

impl Exposure {
    /// Parse `auto` or a number of stops (the command line's `--exposure`).
    pub fn parse(s: &str) -> std::result::Result<Exposure, String> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("auto") {
            return Ok(Exposure::Auto);
        }
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() && v.abs() <= MAX_STOPS => Ok(Exposure::Stops(v)),
            Ok(_) => Err(format!(
                "`{}` stops is out of range: give `auto` or a number of stops within ±{MAX_STOPS}",
                crate::text::quote(t)
            )),
            Err(_) => Err(format!(
                "`{}` is not an exposure: give `auto` or a number of stops (0 shows raw values)",
                crate::text::quote(t)
            )),
        }
    }

    /// The white level of `levels`: the raw value shown as white.
    pub fn white(self, levels: &[f64]) -> White {
        match self {
            Exposure::Stops(s) => White {
                value: (-s).exp2(),
                auto: false,
            },
            Exposure::Auto => White {
                value: percentile_of_nonzero(levels, AUTO_PERCENTILE).unwrap_or(1.0),
                auto: true,
            },
        }
    }
}

impl std::fmt::Display for Exposure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Exposure::Auto => f.write_str("auto"),
            Exposure::Stops(s) => write!(f, "{s}"),
        }
    }
}

/// A resolved white level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct White {
    /// The raw value shown as white (positive).
    pub value: f64,
    /// Found from the image (`auto`).
    pub auto: bool,
}

impl White {
    /// The exposure in stops that maps `value` to 1.
    pub fn stops(self) -> f64 {
        -self.value.log2()
    }
}

/// The `p`th percentile (0 to 100, nearest rank) of the finite values above zero; `None` when
/// there is none.
pub fn percentile_of_nonzero(values: &[f64], p: f64) -> Option<f64> {
    let mut v: Vec<f64> = values
        .iter()
        .copied()
        .filter(|x| x.is_finite() && *x > 0.0)
        .collect();
    if v.is_empty() {
        return None;
    }
    let rank = ((p / 100.0 * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    let (_, x, _) = v.select_nth_unstable_by(rank, f64::total_cmp);
    Some(*x)
}

/// The exposure option must not be given where it does nothing.
pub fn refuse_for_float_output(given: bool, what: &str, path: &std::path::Path) -> Result<()> {
    if given {
        return Err(Error::Usage(format!(
            "{what} applies to 8-bit outputs (.png, .ppm); `{}` keeps the raw values",
            crate::text::quote(&path.display().to_string())
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_auto_and_stops() {
        assert_eq!(Exposure::parse("auto"), Ok(Exposure::Auto));
        assert_eq!(Exposure::parse(" AUTO "), Ok(Exposure::Auto));
        assert_eq!(Exposure::parse("0"), Ok(Exposure::Stops(0.0)));
        assert_eq!(Exposure::parse("-2.5"), Ok(Exposure::Stops(-2.5)));
        assert!(Exposure::parse("bright").unwrap_err().contains("stops"));
        assert!(Exposure::parse("nan").is_err());
        assert!(Exposure::parse("1e6").unwrap_err().contains("range"));
    }

    #[test]
    fn stops_set_the_white_level() {
        assert_eq!(Exposure::Stops(0.0).white(&[]).value, 1.0);
        assert_eq!(Exposure::Stops(3.0).white(&[]).value, 0.125);
        assert_eq!(Exposure::Stops(-1.0).white(&[]).stops(), -1.0);
    }

    #[test]
    fn auto_ignores_zeros_and_takes_a_high_percentile() {
        // 1000 zeros (background) and the values 1..=1000: the 99.5th percentile is 995.
        let mut v = vec![0.0; 1000];
        v.extend((1..=1000).map(f64::from));
        v.push(f64::NAN);
        v.push(f64::INFINITY);
        let w = Exposure::Auto.white(&v);
        assert_eq!(w.value, 995.0);
        assert!(w.auto);
        // an all-black image keeps raw values
        assert_eq!(Exposure::Auto.white(&[0.0; 10]).value, 1.0);
        assert_eq!(percentile_of_nonzero(&[2.0], 99.5), Some(2.0));
        assert_eq!(percentile_of_nonzero(&[3.0, 1.0, 2.0], 0.0), Some(1.0));
    }
}
