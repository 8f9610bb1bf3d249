//! Text for people that several commands print.

use ffsr::planner::LimitViolation;
use std::fmt::Write as _;

/// The text summary's lines on the declared limits: that every one held, or each violation.
pub fn violations_text(out: &mut String, violations: &[LimitViolation]) {
    let texts: Vec<String> = violations.iter().map(ToString::to_string).collect();
    violation_lines(out, &texts);
}

/// The same lines from the violations' texts (`limit_violations[i].text` of a summary).
pub fn violation_lines(out: &mut String, texts: &[String]) {
    if texts.is_empty() {
        let _ = writeln!(out, "every declared limit held");
    } else {
        let _ = writeln!(out, "declared limits not kept: {}", texts.len());
        for v in texts {
            let _ = writeln!(out, "  {v}");
        }
    }
}
