//! What a check returns: criteria with a status, the figures in BBM's wording, and the
//! verdict (PASS, FAIL or INCONCLUSIVE) with its exit code.

use serde::Serialize;

/// Outcome of one criterion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Pass,
    Fail,
    /// Reported, not judged.
    Info,
    /// Too few samples (or degrees of freedom) to judge.
    Inconclusive,
}

impl Status {
    /// The verdict this status gives a check: FAIL, INCONCLUSIVE, or PASS (pass and info).
    pub fn outcome(self) -> Outcome {
        match self {
            Status::Fail => Outcome::Fail,
            Status::Inconclusive => Outcome::Inconclusive,
            Status::Pass | Status::Info => Outcome::Pass,
        }
    }
    pub fn label(self) -> &'static str {
        match self {
            Status::Pass => "PASS",
            Status::Fail => "FAIL",
            Status::Info => "INFO",
            Status::Inconclusive => "INCONCLUSIVE",
        }
    }
}

/// The verdict of a check (or of several): FAIL when a criterion fails, else INCONCLUSIVE
/// when one could not be judged, else PASS.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    Pass,
    Inconclusive,
    Fail,
}

/// Exit code of `bbm check` when no criterion fails but one could not be judged.
pub const EXIT_INCONCLUSIVE: i32 = 3;

impl Outcome {
    pub fn label(self) -> &'static str {
        match self {
            Outcome::Pass => "PASS",
            Outcome::Fail => "FAIL",
            Outcome::Inconclusive => "INCONCLUSIVE",
        }
    }
    /// 0 pass, 1 fail, 3 inconclusive (2 is a usage or input error).
    pub fn exit_code(self) -> i32 {
        match self {
            Outcome::Pass => 0,
            Outcome::Fail => 1,
            Outcome::Inconclusive => EXIT_INCONCLUSIVE,
        }
    }
    /// The combined verdict (the worst of all; PASS for none).
    pub fn of(outcomes: impl IntoIterator<Item = Outcome>) -> Outcome {
        outcomes.into_iter().max().unwrap_or(Outcome::Pass)
    }
}

/// One judged (or reported) criterion of a check.
#[derive(Clone, Debug, Serialize)]
pub struct Criterion {
    /// Short name, e.g. `energy`.
    pub name: String,
    pub status: Status,
    /// The rule, e.g. `albedo <= 1 + 3.1 standard errors`.
    pub rule: String,
    /// The measured value in words.
    pub measured: String,
    /// The key measured number, when there is one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
}

impl Criterion {
    pub fn new(
        name: &str,
        pass: bool,
        rule: impl Into<String>,
        measured: impl Into<String>,
        value: Option<f64>,
    ) -> Self {
        let status = if pass { Status::Pass } else { Status::Fail };
        Criterion::with_status(name, status, rule, measured, value)
    }
    pub fn with_status(
        name: &str,
        status: Status,
        rule: impl Into<String>,
        measured: impl Into<String>,
        value: Option<f64>,
    ) -> Self {
        Criterion {
            name: name.into(),
            status,
            rule: rule.into(),
            measured: measured.into(),
            value,
        }
    }
    pub fn info(name: &str, rule: impl Into<String>, measured: impl Into<String>) -> Self {
        Criterion::with_status(name, Status::Info, rule, measured, None)
    }
    pub fn inconclusive(name: &str, rule: impl Into<String>, measured: impl Into<String>) -> Self {
        Criterion::with_status(name, Status::Inconclusive, rule, measured, None)
    }
    /// Passed or only reported (an inconclusive criterion has not passed, as its check has
    /// not).
    pub fn passed(&self) -> bool {
        self.status.outcome() == Outcome::Pass
    }
    pub fn line(&self) -> String {
        format!(
            "{} {}: {}; measured {}",
            self.status.label(),
            self.name,
            self.rule,
            self.measured
        )
    }
}

/// The result of one check on one model.
#[derive(Clone, Debug, Serialize)]
pub struct CheckResult {
    pub check: &'static str,
    pub bsdf: String,
    /// The figures, in BBM's wording.
    pub lines: Vec<String>,
    pub criteria: Vec<Criterion>,
    /// A short figure for tables.
    pub summary: String,
    /// Machine-readable figures.
    pub figures: serde_json::Value,
}

impl CheckResult {
    pub fn outcome(&self) -> Outcome {
        Outcome::of(self.criteria.iter().map(|c| c.status.outcome()))
    }
    /// Every criterion passed (or is only reported).
    pub fn passed(&self) -> bool {
        self.outcome() == Outcome::Pass
    }
    /// A criterion failed.
    pub fn failed(&self) -> bool {
        self.outcome() == Outcome::Fail
    }
    /// The criteria that failed.
    pub fn failures(&self) -> impl Iterator<Item = &Criterion> {
        self.criteria.iter().filter(|c| c.status == Status::Fail)
    }
    /// The full text: figures, verdict lines, and the verdict.
    pub fn text(&self) -> String {
        let mut s = String::new();
        for l in &self.lines {
            s.push_str(l);
            s.push('\n');
        }
        for c in &self.criteria {
            s.push_str(&c.line());
            s.push('\n');
        }
        s.push_str(&format!("{} {}\n", self.outcome().label(), self.check));
        s
    }
    /// The report as JSON, with `outcome` ("pass", "fail", "inconclusive") and `passed`.
    pub fn json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).expect("serialisable");
        v["passed"] = self.passed().into();
        v["outcome"] = serde_json::to_value(self.outcome()).expect("serialisable");
        v
    }
}

/// A plain-text table: one row per check with its verdict and key figure.
pub fn summary_table(reports: &[CheckResult]) -> String {
    let mut s = format!("{:<12} {:<12} {}\n", "test", "result", "figure");
    for r in reports {
        s.push_str(&format!(
            "{:<12} {:<12} {}\n",
            r.check,
            r.outcome().label(),
            r.summary
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(statuses: &[Status]) -> CheckResult {
        CheckResult {
            check: "x",
            bsdf: String::new(),
            lines: vec![],
            criteria: statuses
                .iter()
                .map(|&s| Criterion::with_status("c", s, "", "", None))
                .collect(),
            summary: String::new(),
            figures: serde_json::Value::Null,
        }
    }

    #[test]
    fn the_worst_criterion_decides() {
        use Status::*;
        assert_eq!(report(&[Pass, Info]).outcome(), Outcome::Pass);
        assert_eq!(
            report(&[Pass, Inconclusive]).outcome(),
            Outcome::Inconclusive
        );
        assert_eq!(report(&[Inconclusive, Fail]).outcome(), Outcome::Fail);
        let r = report(&[Inconclusive]);
        assert!(!r.passed() && !r.failed());
        assert_eq!(r.json()["outcome"], "inconclusive");
        assert!(r.text().ends_with("INCONCLUSIVE x\n"));
        assert_eq!(Outcome::Inconclusive.exit_code(), 3);
    }
}
