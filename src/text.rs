//! Text for people that several commands print.

use ffsr::planner::LimitViolation;
use std::fmt::Write as _;

/// The text summary's lines on the declared limits: that every one held, or each violation.
pub fn violations_text(out: &mut String, violations: &[LimitViolation]) {
    if violations.is_empty() {
        let _ = writeln!(out, "every declared limit held");
    } else {
        let _ = writeln!(out, "declared limits not kept: {}", violations.len());
        for v in violations {
            let _ = writeln!(out, "  {v}");
        }
    }
}
