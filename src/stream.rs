//! Random streams and work units: every random number of a tool comes from a xoshiro256++
//! stream seeded per fixed work unit (never per thread), so that one seed gives the same bits
//! for any thread count; and the sizes of those units, one constant per kind of work.
//!
//! The tools grew four derivations of a unit's stream from the run's seed. They stay four
//! (each named after the outputs whose bits rest on it): merging them would change every
//! figure, image and fit that a seed gives today. A new tool takes [`for_check`], whose
//! three inputs (seed, purpose, key) fit any unit.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Samples per work unit of the checks (`bbm check`). Each unit asks the model one batch per
/// kind of query, so a model with a fixed price per call (a Python BSDF) pays it per 16,384
/// samples, and a unit's buffers (a few megabytes, tools/scratch.rs) are reused per thread.
pub const CHECK_UNIT: usize = 1 << 14;

/// Draws per work unit of the sample plot (`bbm plot sample`): one `sample_batch` and one
/// stream per 65,536 draws, whose counts are integers summed exactly.
pub const PLOT_SAMPLE_UNIT: u64 = 1 << 16;

/// Queries per work unit of the eval and pdf plots (units of whole rows), and their largest
/// batch call: enough queries to amortise a unit, few enough to keep an image's rows spread
/// over the cores.
pub const PLOT_UNIT_QUERIES: usize = 1 << 16;

/// Pixels per work unit of `bbm render` at most: a unit of whole rows is shaded with one
/// `eval_batch`.
pub const RENDER_UNIT_PIXELS: usize = 1 << 16;

/// Work units an image (a render, an eval or pdf plot) is split into at least, when it has
/// the rows: the cost of a row varies across the sphere, and a few large units leave a core
/// idle at the end.
pub const MIN_IMAGE_UNITS: usize = 32;

/// Lines of `bbm eval` input read and evaluated together (parsed in parallel, printed in
/// input order): the memory held stays bounded however long the input.
pub const EVAL_UNIT_LINES: usize = 1 << 14;

/// Pairs per batch call of `bbm eval` (the batches of a unit of lines run in parallel).
pub const EVAL_UNIT_PAIRS: usize = 1 << 13;

/// Direction pairs per work unit of a fit's loss: the unit of parallel work and of the batch
/// calls into the models, small because a fit evaluates its pairs once per candidate.
pub const FIT_UNIT_PAIRS: usize = 4096;

/// Draws per work unit of the wasted-samples count (the report): one stream and one
/// `sample_batch` per 4,096 draws.
pub const WASTED_UNIT_DRAWS: usize = 4096;

/// Queries per work unit of the Python binding's batch calls, and per call into a
/// Python-defined model's method: large enough that the price of entering Python is paid
/// rarely (the same size as [`CHECK_UNIT`], the checks' batch).
pub const PYTHON_UNIT: usize = 1 << 14;

/// SplitMix64's output function (Steele, Lea, Flood 2014): a bijection of 64 bits that mixes
/// every input bit into every output bit.
#[inline]
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The stream of one work unit of a check: (run seed, what it is for, which unit), the key
/// mixed first: `splitmix(seed ^ splitmix(tag ^ splitmix(key)))`. Every figure of
/// `bbm check` rests on these bits.
pub fn for_check(seed: u64, tag: u64, key: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(splitmix64(seed ^ splitmix64(tag ^ splitmix64(key))))
}

/// The key of unit `unit` of trial (or direction) `trial`, for [`for_check`].
pub fn unit_key(trial: usize, unit: usize) -> u64 {
    ((trial as u64) << 32) | unit as u64
}

/// The stream of work unit `index` of a given `purpose`, the seed mixed first:
/// `splitmix(splitmix(splitmix(seed) ^ purpose) ^ index)`. The plots' images and the
/// report's wasted-samples figures rest on these bits.
pub fn for_plot(seed: u64, purpose: u64, index: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(splitmix64(splitmix64(splitmix64(seed) ^ purpose) ^ index))
}

/// The stream of a fit's random start `start` (start 0 is the given point and draws
/// nothing): `seed ^ start · 0x9E3779B97F4A7C15` (the golden-ratio increment of SplitMix64).
pub fn for_fit_start(seed: u64, start: usize) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed ^ (start as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// The stream of a fit's stratified direction pairs: `seed ^ 0x5EEDF17D1E570001`, apart
/// from every start's stream.
pub fn for_fit_directions(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5eed_f17d_1e57_0001)
}

/// Two uniform numbers in [0, 1), the first drawn first.
#[inline]
pub fn uniform_pair(rng: &mut Xoshiro256PlusPlus) -> [f64; 2] {
    [rng.gen::<f64>(), rng.gen::<f64>()]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first number of each derivation, as the tools drew them before the streams had
    /// one module: a change of any bit fails here before it fails a snapshot.
    #[test]
    fn every_derivation_keeps_its_bits() {
        let first = |mut r: Xoshiro256PlusPlus| r.gen::<u64>();
        let seed_only = |s: u64| first(Xoshiro256PlusPlus::seed_from_u64(s));
        let s = |z| splitmix64(z);
        assert_eq!(first(for_check(1, 2, 3)), seed_only(s(1 ^ s(2 ^ s(3)))));
        assert_eq!(first(for_plot(1, 2, 3)), seed_only(s(s(s(1) ^ 2) ^ 3)));
        assert_eq!(
            first(for_fit_start(5, 3)),
            seed_only(5 ^ 3u64.wrapping_mul(0x9E37_79B9_7F4A_7C15))
        );
        assert_eq!(
            first(for_fit_directions(5)),
            seed_only(5 ^ 0x5eed_f17d_1e57_0001)
        );
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn streams_differ_per_unit_and_purpose_and_repeat() {
        let a: u64 = for_plot(1, 1, 0).gen();
        assert_eq!(a, for_plot(1, 1, 0).gen::<u64>());
        assert_ne!(a, for_plot(1, 1, 1).gen::<u64>());
        assert_ne!(a, for_plot(1, 2, 0).gen::<u64>());
        assert_ne!(a, for_plot(2, 1, 0).gen::<u64>());
        let c = uniform_pair(&mut for_check(1, 2, 3));
        assert_eq!(c, uniform_pair(&mut for_check(1, 2, 3)));
        assert_ne!(c, uniform_pair(&mut for_check(1, 2, 4)));
        assert_eq!(unit_key(1, 2), (1 << 32) | 2);
    }
}
