//! The `values` criterion every check ends with: the model's values are finite and not
//! negative wherever the check looks (eval, pdf, the direction and pdf of every sample,
//! reflectance), for any model, native or defined in Python. Each check runs on the model
//! under a stopping watch ([`crate::tools::watch`]): at the first batch with an invalid value
//! the check stops asking the model, fails this criterion with the offending queries, and its
//! other criteria, judged on the answers of a stopped model, are reported but not judged
//! (INFO).

use super::{CheckResult, Criterion, Status};
use crate::bsdf::Bsdf;
use crate::error::Result;
use crate::tools::watch::{Tally, Watched};

/// The criterion's name.
pub const NAME: &str = "values";

/// The criterion of a watch's counts.
pub fn criterion(t: &Tally) -> Criterion {
    Criterion::new(
        NAME,
        t.clean(),
        "eval, pdf, samples and reflectance finite and not negative wherever the check asks",
        t.text(),
        Some((t.negative + t.non_finite) as f64),
    )
}

/// Run `check` on `b` under a stopping watch and add the `values` criterion.
pub fn watched(
    b: &dyn Bsdf,
    check: impl FnOnce(&dyn Bsdf) -> Result<CheckResult>,
) -> Result<CheckResult> {
    let w = Watched::stopping(b);
    let mut r = check(&w)?;
    let t = w.tally();
    if t.stopped {
        // Judged in part on the zeros of a stopped model: not judged (a stopped model's
        // asymmetry or missing mass is the stop's, not the model's).
        for c in &mut r.criteria {
            c.status = Status::Info;
            c.measured = format!(
                "the check stopped at the first invalid values; {}",
                c.measured
            );
        }
        r.lines.push(
            " Stopped at the first batch with a negative or non-finite value: the criteria \
             above saw no answers from then on and are not judged."
                .into(),
        );
    }
    r.criteria.push(criterion(&t));
    r.figures["values"] = t.json();
    Ok(r)
}
