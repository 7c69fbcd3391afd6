//! Bounds on the checks' options and the memory a run needs, checked before any work: an
//! absurd number is refused at once, with what it would need, instead of ending in an
//! allocation failure or running for days. Counts are multiplied with overflow checks.

pub use super::sample::CELLS_PER_PASS;
use super::sample::{default_pdf_samples, grid_for};
use crate::error::{Error, Result};
use crate::limits::format_bytes;
use crate::math::cubature::{CALL_POINTS, POINTS, REGION_BUDGET};
use crate::stream::CHECK_UNIT;

/// Samples a run may draw in all (samples times trials or directions): 2^40, about a day.
pub const MAX_TOTAL_SAMPLES: u64 = 1 << 40;
/// Trials of pdfInt and sample.
pub const MAX_TRIALS: usize = 10_000;
/// Out directions of the reflectance check.
pub const MAX_DIRECTIONS: usize = 10_000;
/// pdf evaluations per bin of the chi-square test (a 993 x 993 initial grid).
pub const MAX_PDF_SAMPLES: usize = 1 << 24;
/// pdf evaluations of the chi-square test's initial grids in all.
pub const MAX_TOTAL_PDF_EVALS: u64 = 1 << 40;
/// Failures the pdf check lists before it stops.
pub const MAX_ERRORS: usize = 10_000;
/// The memory a run may need at most (its estimate, before it starts), whatever the system
/// has; below that, what the system can give (`crate::limits::available_memory`).
pub const MEMORY_LIMIT: u64 = 16_000_000_000;

/// Bytes per chi-square cell held in a pass: observed and expected counts, their errors, the
/// bin's integral estimate and its integral description.
const CELL_BYTES: u64 = 8 * 4 + 48 + 48;
/// Bytes per sample of a work unit's buffers (directions, random numbers, samples, values).
const SAMPLE_BYTES: u64 = 24 * 3 + 16 + 48 + 24 + 8;
/// Bytes per cubature region and per point of an integrand call.
const REGION_BYTES: u64 = 96;
const POINT_BYTES: u64 = 24 + 48 + 8 + 24;

fn usage(msg: String) -> Error {
    Error::Usage(msg)
}

fn at_most(name: &str, v: Option<usize>, max: usize) -> Result<()> {
    match v {
        Some(v) if v > max => Err(usage(format!("{name} must be at most {max}, got {v}"))),
        _ => Ok(()),
    }
}

/// `a · b` or an error naming the product.
fn product(what: &str, a: u64, b: u64) -> Result<u64> {
    a.checked_mul(b)
        .ok_or_else(|| usage(format!("{what} overflows ({a} x {b})")))
}

fn total_at_most(what: &str, v: u64, max: u64, fewer: &str) -> Result<()> {
    if v > max {
        return Err(usage(format!(
            "{what} is {v}, more than the limit {max}: use fewer {fewer}"
        )));
    }
    Ok(())
}

/// The counts of one check's options that its bounds are about (None: the check's default;
/// each check's options fill in theirs, see `options.rs`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Counts {
    pub samples: Option<usize>,
    pub trials: Option<usize>,
    pub pdf_samples: Option<usize>,
    pub max_error: Option<usize>,
    /// The reflectance check's out directions.
    pub directions: Option<usize>,
    /// The chi-square test's (θ, φ) bins.
    pub bins: (Option<usize>, Option<usize>),
}

/// The bins of the chi-square test, after overflow and size checks.
fn bins(o: &Counts) -> Result<u64> {
    let (t, p) = (o.bins.0.unwrap_or(10) as u64, o.bins.1.unwrap_or(20) as u64);
    product("theta x phi (the number of bins)", t, p)
}

/// Check a run's options against the bounds and its memory estimate against
/// [`MEMORY_LIMIT`]. `check` is a single test's canonical name.
pub fn validate(check: &str, o: &Counts) -> Result<()> {
    at_most("samples", o.samples, MAX_TOTAL_SAMPLES as usize)?;
    at_most("trials", o.trials, MAX_TRIALS)?;
    at_most("pdfSamples", o.pdf_samples, MAX_PDF_SAMPLES)?;
    at_most("maxError", o.max_error, MAX_ERRORS)?;
    if check == "reflectance" {
        at_most("theta (out directions)", o.directions, MAX_DIRECTIONS)?;
    }
    let need = memory_needed(check, o)?;
    let hint = if check == "sample" {
        "memory grows with theta x phi and pdfSamples"
    } else {
        "use fewer samples or directions"
    };
    if need > MEMORY_LIMIT {
        return Err(usage(format!(
            "check {check} with these options needs about {} of memory, more than the {} a check may use; {hint}",
            format_bytes(need),
            format_bytes(MEMORY_LIMIT)
        )));
    }
    crate::limits::check_memory(&format!("check {check} with these options"), need, hint)?;
    let samples = o.samples.unwrap_or(100_000) as u64;
    let repeats = match check {
        "reflectance" => o.directions.unwrap_or(1) as u64,
        "pdfInt" | "sample" => o.trials.unwrap_or(10) as u64,
        _ => 1,
    };
    // A suspect trial is run twice: count the worst case.
    let total = product("samples x trials", samples, 2 * repeats)?;
    total_at_most(
        "the number of samples in all",
        total,
        MAX_TOTAL_SAMPLES,
        "samples, trials or directions",
    )?;
    if check == "sample" {
        let nb = bins(o)?;
        let per_bin = o
            .pdf_samples
            .unwrap_or_else(|| default_pdf_samples(nb.min(usize::MAX as u64) as usize));
        let evals = product("pdf evaluations", nb, per_bin as u64)
            .and_then(|e| product("pdf evaluations", e, repeats))?;
        total_at_most(
            "the number of pdf evaluations of the initial grids",
            evals,
            MAX_TOTAL_PDF_EVALS,
            "bins (theta x phi), pdfSamples or trials",
        )?;
    }
    Ok(())
}

/// The peak memory a run needs, estimated from its options (bytes).
pub fn memory_needed(check: &str, o: &Counts) -> Result<u64> {
    let threads = rayon::current_num_threads().max(1) as u64;
    // Units being computed, and the results of the units of a block waiting to be merged.
    let units = threads * CHECK_UNIT as u64 * SAMPLE_BYTES + 4 * threads * CHECK_UNIT as u64 * 4;
    let calls = threads * CALL_POINTS as u64 * POINT_BYTES;
    Ok(match check {
        "sample" => units + calls + sample_memory(o)?,
        "pdfInt" => {
            let integrals = 200 * o.trials.unwrap_or(10) as u64;
            units + calls + cubature_memory(integrals, 8, 100_000)
        }
        "reflectance" => {
            let integrals = 128 * o.directions.unwrap_or(1) as u64;
            units + calls + cubature_memory(integrals, 3, 60_000)
        }
        "pdf" => units + 4 * threads * o.max_error.unwrap_or(10) as u64 * 200,
        _ => units,
    })
}

/// The chi-square test's cells of one pass of trials and its cubature.
fn sample_memory(o: &Counts) -> Result<u64> {
    let nb = bins(o)?;
    let trials = o.trials.unwrap_or(10) as u64;
    let pass = (CELLS_PER_PASS as u64 / nb.max(1)).clamp(1, trials.max(1));
    let cells = product("the chi-square cells", nb, pass)?;
    let per_bin = o
        .pdf_samples
        .unwrap_or_else(|| default_pdf_samples(nb.min(usize::MAX as u64) as usize));
    let grid = grid_for(per_bin) as u64;
    let budget = (grid * grid * POINTS as u64 * 16).max(100_000 * 200 / nb.max(1));
    // Cells, the observed and expected counts of the plotted trial, the cubature.
    Ok(cells * CELL_BYTES + nb * 16 + cubature_memory(cells, grid, budget))
}

/// Worst-case regions of `integrals` integrals (each from a `grid` x `grid` start, with an
/// evaluation budget), at most [`REGION_BUDGET`] at a time, plus their results.
fn cubature_memory(integrals: u64, grid: u64, budget: u64) -> u64 {
    let worst = grid
        .saturating_mul(grid)
        .saturating_add(budget / (2 * POINTS as u64));
    let regions = integrals
        .saturating_mul(worst)
        .min(REGION_BUDGET as u64)
        .max(worst);
    regions.saturating_mul(REGION_BYTES) + integrals.saturating_mul(96)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(f: impl FnOnce(&mut Counts)) -> Counts {
        let mut o = Counts::default();
        f(&mut o);
        o
    }

    #[test]
    fn absurd_counts_are_refused_with_a_reason() {
        let huge = opts(|o| o.samples = Some(usize::MAX));
        for check in super::super::CHECKS {
            let e = validate(check, &huge).unwrap_err().to_string();
            assert!(e.contains("samples"), "{check}: {e}");
        }
        let wrap = opts(|o| {
            o.bins = (Some(1 << 32), Some(1 << 32));
        });
        let e = validate("sample", &wrap).unwrap_err().to_string();
        assert!(e.contains("overflows"), "{e}");
        let big = opts(|o| {
            o.bins = (Some(100_000), Some(100_000));
        });
        let e = validate("sample", &big).unwrap_err().to_string();
        assert!(e.contains("of memory"), "{e}");
        let e = validate("sample", &opts(|o| o.pdf_samples = Some(1_000_000_000)))
            .unwrap_err()
            .to_string();
        assert!(e.contains("pdfSamples must be at most"), "{e}");
        assert!(validate("pdfInt", &opts(|o| o.trials = Some(1 << 40))).is_err());
    }

    #[test]
    fn legitimate_runs_are_accepted() {
        for check in super::super::CHECKS {
            validate(check, &Counts::default()).unwrap();
        }
        let fine = opts(|o| {
            o.bins = (Some(1000), Some(1000));
            o.samples = Some(10_000_000);
            o.trials = Some(1);
        });
        validate("sample", &fine).unwrap();
        assert!(memory_needed("sample", &fine).unwrap() < 1 << 30);
    }
}
