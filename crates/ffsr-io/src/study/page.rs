//! `DIR/index.html` of a study: the methods' outcomes, the figures, and every case in a
//! sortable table with its replay command. Self-contained (inline SVG, an embedded font and a
//! small inline script; nothing is fetched).
//!
//! Sorting: a click on a column header sorts the cases by it (again: reversed). Numeric
//! columns sort by the number the cell holds in `data-v` (the full-precision value, not the
//! rounded text). The order is kept in the address (`index.html#sort=qsm-added`, a leading `-`
//! for descending), so a sorted view can be linked, and opening such an address sorts on load.

use super::{
    CaseResult, Shard, StudySpec, case_file_name, cell_num, none_below, summaries, versus_qsm,
};
use crate::render::Rendered;
use crate::report::esc;
use ffsr::planner::StopClass;
use ffsr::study::{Quantiles, THRESHOLD};
use std::fmt::Write as _;

/// Most cases listed in the page's table: a larger study lists its first `CASE_ROWS` cases and
/// says so (every case is in `cases.csv`), so the page of a million-case study stays a page.
pub const CASE_ROWS: usize = 5000;

/// The sorting script (see the module doc).
const SORTER: &str = r##"
(function () {
  const table = document.getElementById("case-table");
  if (!table) return;
  const body = table.tBodies[0];
  const heads = Array.from(table.tHead.rows[0].cells);
  function value(row, i, numeric) {
    const c = row.cells[i];
    if (!numeric) return c.textContent;
    const v = parseFloat(c.getAttribute("data-v"));
    return isNaN(v) ? Infinity : v;
  }
  function sortBy(key) {
    const desc = key.startsWith("-");
    const name = desc ? key.slice(1) : key;
    const i = heads.findIndex(h => h.dataset.key === name);
    if (i < 0) return false;
    const numeric = heads[i].dataset.type === "num";
    const rows = Array.from(body.rows);
    rows.sort((a, b) => {
      const x = value(a, i, numeric), y = value(b, i, numeric);
      const c = numeric ? (x < y ? -1 : x > y ? 1 : 0) : x.localeCompare(y);
      // Ties keep the case order.
      return (desc ? -c : c) || (value(a, 0, true) - value(b, 0, true));
    });
    rows.forEach(r => body.appendChild(r));
    heads.forEach(h => h.removeAttribute("aria-sort"));
    heads[i].setAttribute("aria-sort", desc ? "descending" : "ascending");
    table.dataset.sorted = key;
    return true;
  }
  heads.forEach(h => {
    h.tabIndex = 0;
    h.title = "sort by this column (again: reverse)";
    const go = () => {
      const key = table.dataset.sorted === h.dataset.key ? "-" + h.dataset.key : h.dataset.key;
      if (sortBy(key)) history.replaceState(null, "", "#sort=" + key);
    };
    h.addEventListener("click", go);
    h.addEventListener("keydown", e => { if (e.key === "Enter") go(); });
  });
  const m = /^#sort=(.+)$/.exec(location.hash);
  if (m) sortBy(decodeURIComponent(m[1]));
})();
"##;

/// Extra style of the study page.
const STYLE: &str = r##"
#case-table th { cursor: pointer; user-select: none; }
#case-table th[aria-sort=ascending]::after { content: " ▲"; }
#case-table th[aria-sort=descending]::after { content: " ▼"; }
#case-table code { font-size: 12px; color: var(--muted); }
"##;

/// Captions of the figures, by stem ([`super::figures::STEMS`]).
fn caption(stem: &str) -> &'static str {
    match stem {
        "outcomes" => {
            "<b>Outcomes per method.</b> Completed cases and the stopped ones by stop class, \
             with the completion rate above each bar."
        }
        "pauses" => {
            "<b>Pauses per case.</b> Fraction of the cases of each method with 0, 1, 2, … pauses \
             (reconfigurations during tracking); the last bin holds the cases with more."
        }
        _ => {
            "<b>Distributions.</b> Empirical distribution functions of the added time and of \
             the largest tracking error over the completed cases, and of the smallest tracking \
             κ over all cases (vertical line: κ0)."
        }
    }
}

/// The page of a study (the whole one, or the cases of `shard`).
pub fn index_html(
    spec: &StudySpec,
    shard: Option<Shard>,
    results: &[CaseResult],
    figures: &[Rendered],
) -> String {
    let (seed, methods) = (spec.seed, &spec.methods[..]);
    let sums = summaries(results, methods);
    let mut h = String::new();
    let font = crate::report::base64(dejavu::sans::regular());
    let title = match shard {
        Some(s) => format!(
            "ffsr study — seed {seed}, shard {}/{}: {} of {} cases",
            s.index,
            s.count,
            results.len(),
            spec.cases
        ),
        None => format!("ffsr study — seed {seed}, {} cases", results.len()),
    };
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{t}</title>\n<style>{style}{STYLE}</style>\n</head>\n<body>\n<header><h1>{t}</h1>\
         <p>Random three-link free-floating robots, start states with κ ≥ 2κ0 and desired paths \
         inside the workspace (two thirds aimed through the singular surface), each planned with \
         {m}. κ0 = {THRESHOLD}. Every case is replayable: <code>ffsr plan --scenario \
         cases/NNNN.toml --method M --out DIR</code>.</p></header>\n<main>\n",
        t = esc(&title),
        style = crate::report::STYLE.replace("FONT_DATA", &font),
        m = esc(&methods.join(", "))
    );
    h.push_str("<section id=\"summary\"><h2>Methods</h2><div class=\"scroll\"><table id=\"methods\"><thead><tr><th>method</th><th>cases</th><th>completed</th><th>completion</th>");
    for c in StopClass::ALL {
        let _ = write!(h, "<th>{}</th>", c.name());
    }
    h.push_str("<th>below κ0</th><th>paused cases</th><th>pauses</th><th>added time median / p95 (s)</th><th>max position error median / p95 (m)</th><th>max attitude error median / p95 (°)</th></tr></thead><tbody>");
    for s in &sums {
        let q = |q: Option<Quantiles>, scale: f64| {
            format!(
                "{} / {}",
                cell_num(q.map(|q| q.median * scale), 3),
                cell_num(q.map(|q| q.p95 * scale), 3)
            )
        };
        let _ = write!(
            h,
            "<tr class=\"method\" data-method=\"{m}\"><td><b>{m}</b></td><td>{}</td><td>{}</td><td>{:.1} %</td>",
            s.cases,
            s.completed,
            100.0 * s.completion_rate,
            m = esc(&s.method)
        );
        for (_, n) in &s.stop_classes {
            let _ = write!(h, "<td>{n}</td>");
        }
        let _ = write!(
            h,
            "<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            s.went_below_threshold,
            s.paused,
            s.pauses,
            q(s.added_time, 1.0),
            q(s.tracking_error_position, 1.0),
            q(s.tracking_error_attitude, 1f64.to_degrees())
        );
    }
    h.push_str("</tbody></table></div><ul class=\"notes\">");
    if let Some((n, fr)) = none_below(results, methods) {
        let _ = write!(
            h,
            "<li>Plain RMRC (none) went below κ0 in {n} of {} cases ({:.1} %): the study tests \
             avoidance.</li>",
            results.len(),
            100.0 * fr
        );
    }
    for (m, c) in versus_qsm(results, methods) {
        if m != "lookahead" {
            continue;
        }
        let _ = write!(
            h,
            "<li>{m} against qsm: pauses more often in {} of {} cases, less often in {} of the {} \
             cases where qsm pauses; total time at most qsm's in {} of the {} cases both \
             completed (only {m} completed: {}, only qsm: {}).</li>",
            c.more_pauses,
            c.cases,
            c.fewer_pauses_where_reference_paused,
            c.reference_paused,
            c.total_time_not_longer,
            c.both_completed,
            c.only_method_completed,
            c.only_reference_completed,
            m = esc(m)
        );
    }
    h.push_str(
        "<li>Medians and 95th percentiles are over the completed cases of each method; tracking \
         errors over tracking phases (not reconfigurations). A pause is a reconfiguration during \
         tracking (τ &gt; 0); lookahead's preparatory one at τ = 0 is not.</li></ul></section>\n",
    );
    h.push_str("<section id=\"figures\"><h2>Distributions</h2>");
    for f in figures {
        let _ = write!(
            h,
            "<figure id=\"fig-{}\">{}<figcaption>{}</figcaption></figure>",
            esc(&f.stem),
            crate::report::inline_svg(&f.svg),
            caption(&f.stem)
        );
    }
    h.push_str("</section>\n");
    let listed = &results[..results.len().min(CASE_ROWS)];
    let more = if listed.len() < results.len() {
        format!(
            " The table lists the first {} of the {} cases; cases.csv holds them all.",
            listed.len(),
            results.len()
        )
    } else {
        String::new()
    };
    let _ = write!(
        h,
        "<section id=\"cases\"><h2>Cases</h2><p class=\"notes\">Click a column to sort by it \
         (again: reversed). Each case file replays with the command in its row, run in this \
         folder (its method is qsm; add <code>--method none</code>, <code>dls</code>, … for \
         the others).{more}</p>\
         <div class=\"scroll\"><table id=\"case-table\"><thead><tr>\
         <th data-key=\"case\" data-type=\"num\">case</th>\
         <th data-key=\"path\" data-type=\"text\">path</th>\
         <th data-key=\"duration\" data-type=\"num\">duration (s)</th>"
    );
    for m in methods {
        let m = esc(m);
        let _ = write!(
            h,
            "<th data-key=\"{m}\" data-type=\"text\">{m}</th>\
             <th data-key=\"{m}-kappa\" data-type=\"num\">{m} min κ</th>\
             <th data-key=\"{m}-pauses\" data-type=\"num\">{m} pauses</th>\
             <th data-key=\"{m}-error\" data-type=\"num\">{m} max error (m)</th>\
             <th data-key=\"{m}-added\" data-type=\"num\">{m} added (s)</th>"
        );
    }
    h.push_str("<th data-key=\"replay\" data-type=\"text\">replay</th></tr></thead><tbody>");
    // A number cell: the full value for sorting, the rounded one to read.
    let num =
        |v: f64, digits: usize| format!("<td data-v=\"{v:?}\">{}</td>", cell_num(Some(v), digits));
    for r in listed {
        let file = case_file_name(r.index);
        let _ = write!(
            h,
            "<tr><td data-v=\"{i}\"><a href=\"cases/{file}\">{i}</a></td><td>{} {}</td>{}",
            r.shape,
            r.aim.name(),
            num(r.path_duration, 2),
            i = r.index
        );
        for o in &r.outcomes {
            let (class, text) = match o.stop_class() {
                None => ("yes", "completed"),
                Some(c) => ("no", c.name()),
            };
            let reason = esc(&o.stop_reason().unwrap_or_default());
            let m = o.metrics;
            let _ = write!(
                h,
                "<td class=\"{class}\" title=\"{reason}\">{text}</td>{}<td data-v=\"{}\">{}</td>{}{}",
                num(m.min_tracking_kappa, 4),
                m.pauses,
                m.pauses,
                num(m.max_tracking_error_position, 4),
                num(m.added_time, 2)
            );
        }
        let _ = write!(
            h,
            "<td><code>ffsr plan --scenario cases/{file} --out plan-{:04}</code></td></tr>",
            r.index
        );
    }
    h.push_str("</tbody></table></div></section>\n</main>\n");
    let _ = write!(h, "<script>{SORTER}</script>\n</body>\n</html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_case_table_is_capped_and_says_so() {
        let methods = vec!["none"];
        let one = super::super::run_case(2, 0, &methods).unwrap();
        let spec = StudySpec { seed: 2, cases: CASE_ROWS + 1, methods };
        let results: Vec<CaseResult> =
            (0..=CASE_ROWS).map(|i| CaseResult { index: i, ..one.clone() }).collect();
        let rows = |html: &str| html.matches("<tr><td data-v=").count();
        let html = index_html(&spec, None, &results, &[]);
        assert_eq!(rows(&html), CASE_ROWS);
        assert!(html.contains(&format!("the first {CASE_ROWS} of the {} cases", CASE_ROWS + 1)));
        let few = index_html(&StudySpec { cases: 3, ..spec }, None, &results[..3], &[]);
        assert_eq!(rows(&few), 3);
        assert!(!few.contains("cases.csv holds them all"));
    }
}
