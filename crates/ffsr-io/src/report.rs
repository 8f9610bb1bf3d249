//! The HTML report of `ffsr demo`: one self-contained page (inline SVG figures, inline
//! script and an embedded font; nothing is fetched from the network).

use std::fmt::Write as _;

/// One row of the method comparison table.
#[derive(Debug, Clone)]
pub struct MethodRow {
    pub method: String,
    pub completed: bool,
    /// `stop_class` of a plan that did not complete (`singular`, `no_escape`, …).
    pub stop_class: Option<String>,
    /// s, when the plain RMRC stopped at the singular blow-up.
    pub singular_at: Option<f64>,
    pub min_kappa: f64,
    /// Time spent tracking with κ < κ0, s.
    pub time_below_kappa0: f64,
    pub max_joint_rate_deg_s: f64,
    /// Over tracking phases: (attitude °, x m, y m), absolute values.
    pub max_tracking_error: [f64; 3],
    /// At the end: (attitude °, x m, y m), signed.
    pub final_error: [f64; 3],
    pub reconfigurations: usize,
    /// Reconfigurations during tracking (path time τ > 0; one at τ = 0 prepares the motion).
    pub pauses: usize,
    /// Total time minus path time, s.
    pub added_time: f64,
    /// Peak joint acceleration, °/s², and torque, N·m (`None` for a plan without motion).
    pub max_joint_accel_deg_s2: Option<f64>,
    pub max_joint_torque_nm: Option<f64>,
    /// Largest end-effector excursion from the trigger pose in a reconfiguration: (m, °).
    pub max_excursion: [f64; 2],
    /// Smallest and largest base attitude, °.
    pub base_attitude_range_deg: [f64; 2],
    pub max_base_rate_deg_s: f64,
    /// Every declared limit the plan does not keep, for people (empty: all held).
    pub limit_violations: Vec<String>,
}

impl MethodRow {
    /// `yes`, `yes (limits)` (completed but a declared limit was not kept), `no (class)`.
    pub fn completed_text(&self) -> String {
        match (self.completed, &self.stop_class) {
            (true, _) if !self.limit_violations.is_empty() => "yes (limits)".into(),
            (true, _) => "yes".into(),
            (false, Some(c)) => format!("no ({c})"),
            (false, None) => "no".into(),
        }
    }
    /// The style class of the completed cell: `yes`, `warn` or `no`.
    pub fn completed_class(&self) -> &'static str {
        match (self.completed, self.limit_violations.is_empty()) {
            (true, true) => "yes",
            (true, false) => "warn",
            (false, _) => "no",
        }
    }
}

/// A captioned figure, as SVG text.
#[derive(Debug, Clone)]
pub struct FigureBlock {
    pub id: String,
    pub caption: String,
    pub svg: String,
}

/// One animation frame: the robot drawn at time `t`.
#[derive(Debug, Clone)]
pub struct AnimFrame {
    pub t: f64,
    pub tau: f64,
    pub reconfiguring: bool,
    /// Corners of the base (a square of side 2·L0 centred on the base CoM, turned by φ0).
    pub base: [[f64; 2]; 4],
    /// Joint positions J1..Jn, then the end-effector, m.
    pub chain: Vec<[f64; 2]>,
}

/// One reconfiguration in an animation: where the end-effector left the path and how far it
/// may go (drawn while the reconfiguration runs).
#[derive(Debug, Clone)]
pub struct AnimLoop {
    /// Global times of the reconfiguration, s.
    pub t_start: f64,
    pub t_end: f64,
    /// End-effector position at the trigger, m.
    pub trigger: [f64; 2],
    /// The excursion bound (`bounded`), or the excursion reached, m.
    pub radius: f64,
    pub bounded: bool,
}

/// The animation of one method.
#[derive(Debug, Clone)]
pub struct Animation {
    pub method: String,
    pub frames: Vec<AnimFrame>,
    /// The desired end-effector path, m.
    pub desired: Vec<[f64; 2]>,
    /// The reconfigurations, in order.
    pub loops: Vec<AnimLoop>,
}

/// Everything the page shows.
#[derive(Debug, Clone)]
pub struct Report {
    pub title: String,
    pub intro: String,
    pub robot: Vec<(String, String)>,
    pub scenario: Vec<(String, String)>,
    pub kappa0: f64,
    pub methods: Vec<MethodRow>,
    pub figures: Vec<FigureBlock>,
    pub animations: Vec<Animation>,
    pub notes: Vec<String>,
}

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// An SVG document made embeddable: no XML prolog, scales to its container.
pub fn inline_svg(svg: &str) -> String {
    let body = match svg.find("<svg") {
        Some(i) => &svg[i..],
        None => svg,
    };
    body.replacen("<svg ", "<svg class=\"fig\" role=\"img\" ", 1)
}

fn num(v: f64, digits: usize) -> String {
    if v.is_finite() { format!("{v:.digits$}") } else { "–".into() }
}

fn sci(v: f64) -> String {
    if !v.is_finite() {
        "–".into()
    } else if v == 0.0 || (v.abs() >= 1e-3 && v.abs() < 1e4) {
        format!("{v:.4}")
    } else {
        format!("{v:.2e}")
    }
}

fn animation_json(a: &Animation) -> String {
    // Compact hand-written JSON: fixed 4-decimal metres keep the page small and deterministic.
    let pt = |p: &[f64; 2]| format!("[{:.4},{:.4}]", p[0], p[1]);
    let mut s = String::from("{\"frames\":[");
    for (i, f) in a.frames.iter().enumerate() {
        if i > 0 {
            s.push(',');
        }
        let chain: Vec<String> = f.chain.iter().map(pt).collect();
        let base: Vec<String> = f.base.iter().map(pt).collect();
        let _ = write!(
            s,
            "{{\"t\":{:.3},\"tau\":{:.3},\"r\":{},\"b\":[{}],\"c\":[{}]}}",
            f.t,
            f.tau,
            u8::from(f.reconfiguring),
            base.join(","),
            chain.join(",")
        );
    }
    s.push_str("],\"desired\":[");
    s.push_str(&a.desired.iter().map(pt).collect::<Vec<_>>().join(","));
    s.push_str("],\"loops\":[");
    for (i, l) in a.loops.iter().enumerate() {
        if i > 0 {
            s.push(',');
        }
        let _ = write!(
            s,
            "{{\"t0\":{:.3},\"t1\":{:.3},\"p\":{},\"rad\":{:.4},\"bound\":{}}}",
            l.t_start,
            l.t_end,
            pt(&l.trigger),
            l.radius,
            u8::from(l.bounded)
        );
    }
    s.push_str("]}");
    s
}

pub const STYLE: &str = r##"
@font-face { font-family: "FfsrSans"; src: url(data:font/ttf;base64,FONT_DATA) format("truetype"); }
:root { --ink: #1d2330; --muted: #5b6475; --line: #d9dde5; --track: #0072b2; --reconf: #d55e00; --bg: #f7f8fa; }
* { box-sizing: border-box; }
body { margin: 0; font-family: "FfsrSans", sans-serif; color: var(--ink); background: var(--bg); line-height: 1.5; }
header { background: #14213d; color: #fff; padding: 28px 40px 22px; }
header h1 { margin: 0 0 6px; font-size: 26px; font-weight: bold; }
header p { margin: 0; max-width: 980px; color: #d7def0; }
main { max-width: 1180px; margin: 0 auto; padding: 10px 40px 60px; }
section { background: #fff; border: 1px solid var(--line); border-radius: 8px; padding: 18px 24px; margin: 22px 0; }
h2 { font-size: 20px; margin: 4px 0 12px; }
table { border-collapse: collapse; width: 100%; font-size: 14px; }
th, td { border-bottom: 1px solid var(--line); padding: 6px 8px; text-align: right; vertical-align: top; }
td { white-space: nowrap; } th { vertical-align: bottom; }
.scroll { overflow-x: auto; }
th:first-child, td:first-child { text-align: left; }
th { background: #eef1f6; font-weight: bold; }
td.yes { color: #0a7d45; font-weight: bold; } td.no { color: #b3261e; font-weight: bold; }
td.warn { color: #9a5b00; font-weight: bold; background: #fff4e0; }
td.violations { white-space: normal; min-width: 16em; text-align: left; font-size: 13px; }
.kv { display: grid; grid-template-columns: 1fr 1fr; gap: 24px; }
.kv table td { text-align: left; white-space: normal; }
figure { margin: 18px auto 30px; max-width: 1040px; }
figure svg.fig { width: 100%; height: auto; border: 1px solid var(--line); border-radius: 6px; background: #fff; }
figcaption { color: var(--muted); font-size: 14px; margin-top: 6px; }
figcaption b { color: var(--ink); }
.anims { display: grid; grid-template-columns: repeat(auto-fit, minmax(320px, 1fr)); gap: 14px; margin-top: 10px; }
.anim { border: 1px solid var(--line); border-radius: 6px; padding: 10px; }
.anim h3 { margin: 0 0 6px; font-size: 16px; }
.anim svg { width: 100%; display: block; background: #fbfcfe; border-radius: 4px; }
.anim svg.whole { height: 260px; } .anim svg.zoom { height: 180px; margin-top: 6px; border-top: 1px dashed var(--line); }
.anim .time { font-size: 13px; color: var(--muted); min-height: 2.6em; }
.controls { display: flex; gap: 10px; align-items: center; font-size: 14px; margin-top: 6px; }
.controls input[type=range] { flex: 1; }
.legend span { display: inline-block; margin-right: 14px; font-size: 13px; color: var(--muted); }
.legend i { display: inline-block; width: 18px; height: 4px; margin-right: 5px; vertical-align: middle; }
ul.notes { color: var(--muted); font-size: 14px; }
"##;

const PLAYER: &str = r##"
(function () {
  const NS = "http://www.w3.org/2000/svg";
  const TRACK = "#0072b2", RECONF = "#d55e00";
  function el(name, attrs, parent) {
    const e = document.createElementNS(NS, name);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }
  function bounds(points, pad) {
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    points.forEach(p => { x0 = Math.min(x0, p[0]); x1 = Math.max(x1, p[0]); y0 = Math.min(y0, p[1]); y1 = Math.max(y1, p[1]); });
    const d = Math.max(x1 - x0, y1 - y0, 1e-6) * pad + 0.05;
    return [x0 - d, x1 + d, y0 - d, y1 + d];
  }
  // One view of the robot: draws into `svg` within bounds `b`; returns show(i).
  function scene(svg, frames, desired, loops, b, robot) {
    const [x0, x1, y0, y1] = b;
    svg.setAttribute("viewBox", x0 + " " + (-y1) + " " + (x1 - x0) + " " + (y1 - y0));
    svg.setAttribute("preserveAspectRatio", "xMidYMid meet");
    const g = el("g", { transform: "scale(1,-1)" }, svg);
    const w = Math.max(x1 - x0, y1 - y0) / 300;
    el("circle", { cx: 0, cy: 0, r: 3 * w, fill: "#888" }, g);
    const traceGroup = el("g", {}, g);
    // The desired path on top of the trace: where tracking is exact its dashes sit on the trace.
    el("polyline", { points: desired.map(p => p.join(",")).join(" "), fill: "none",
      stroke: "#5b6475", "stroke-width": 1.5 * w, "stroke-dasharray": (5 * w) + "," + (4 * w) }, g);
    // While a reconfiguration runs: its trigger position and the excursion bound around it
    // (dashed: no bound declared, the excursion reached).
    const ring = el("circle", { fill: "none", stroke: RECONF, "stroke-width": 1.5 * w, visibility: "hidden" }, g);
    const mark = el("path", { fill: "none", stroke: RECONF, "stroke-width": 1.5 * w, visibility: "hidden" }, g);
    const base = robot ? el("polygon", { fill: "#c9d3e6", stroke: "#44506a", "stroke-width": 1.5 * w }, g) : null;
    const arm = el("polyline", { fill: "none", "stroke-width": (robot ? 5 : 3) * w, "stroke-linecap": "round", "stroke-linejoin": "round" }, g);
    const joints = el("g", {}, g);
    return function (i) {
      const f = frames[i];
      const lp = f.r ? loops.find(l => f.t >= l.t0 - 1e-6 && f.t <= l.t1 + 1e-6) : null;
      [ring, mark].forEach(e => e.setAttribute("visibility", lp ? "visible" : "hidden"));
      if (lp) {
        ring.setAttribute("cx", lp.p[0]); ring.setAttribute("cy", lp.p[1]); ring.setAttribute("r", lp.rad);
        ring.setAttribute("stroke-dasharray", lp.bound ? "none" : (4 * w) + "," + (3 * w));
        const d = 6 * w;
        mark.setAttribute("d", "M" + (lp.p[0] - d) + "," + lp.p[1] + "h" + 2 * d + "M" + lp.p[0] + "," + (lp.p[1] - d) + "v" + 2 * d);
      }
      if (base) base.setAttribute("points", f.b.map(p => p.join(",")).join(" "));
      const start = [(f.b[0][0] + f.b[2][0]) / 2, (f.b[0][1] + f.b[2][1]) / 2];
      arm.setAttribute("points", [start].concat(f.c).map(p => p.join(",")).join(" "));
      arm.setAttribute("stroke", f.r ? RECONF : TRACK);
      joints.innerHTML = "";
      f.c.forEach((p, k) => el("circle", { cx: p[0], cy: p[1], r: (k === f.c.length - 1 ? 5 : 4) * w,
        fill: k === f.c.length - 1 ? "#111" : "#fff", stroke: "#111", "stroke-width": 1.2 * w }, joints));
      traceGroup.innerHTML = "";
      let cur = null, phase = -1, pts = [];
      for (let k = 0; k <= i; k++) {
        const fk = frames[k], p = fk.c[fk.c.length - 1];
        if (fk.r !== phase) {
          if (cur) cur.setAttribute("points", pts.join(" "));
          pts = pts.length ? [pts[pts.length - 1]] : [];
          phase = fk.r;
          cur = el("polyline", { fill: "none", stroke: phase ? RECONF : TRACK, "stroke-width": 2.5 * w }, traceGroup);
        }
        pts.push(p[0] + "," + p[1]);
      }
      if (cur) cur.setAttribute("points", pts.join(" "));
    };
  }
  document.querySelectorAll(".anim").forEach(function (box) {
    const data = JSON.parse(box.querySelector("script[type='application/json']").textContent);
    const frames = data.frames;
    if (!frames.length) return;
    let all = data.desired.slice(), tips = data.desired.slice();
    frames.forEach(f => { all = all.concat(f.c, f.b); tips.push(f.c[f.c.length - 1]); });
    all.push([0, 0]);
    const loops = data.loops || [];
    const views = [
      scene(box.querySelector("svg.whole"), frames, data.desired, loops, bounds(all, 0.04), true),
      scene(box.querySelector("svg.zoom"), frames, data.desired, loops, bounds(tips, 0.12), false),
    ];
    const slider = box.querySelector("input[type=range]");
    const label = box.querySelector(".time");
    const button = box.querySelector("button");
    const speed = box.querySelector("select");
    slider.max = frames.length - 1;
    function show(i) {
      views.forEach(v => v(i));
      const f = frames[i];
      label.textContent = "t = " + f.t.toFixed(2) + " s, path time τ = " + f.tau.toFixed(2) + " s: " +
        (f.r ? "reconfiguring (quasi-self-motion)" : "tracking");
      slider.value = i;
    }
    let timer = null, idx = 0;
    function stop() { if (timer) clearInterval(timer); timer = null; button.textContent = "Play"; }
    function step() {
      idx = Math.min(frames.length - 1, idx + parseInt(speed.value, 10));
      show(idx);
      if (idx >= frames.length - 1) stop();
    }
    button.addEventListener("click", function () {
      if (timer) { stop(); return; }
      if (idx >= frames.length - 1) idx = 0;
      timer = setInterval(step, 40); button.textContent = "Pause";
    });
    slider.addEventListener("input", function () { stop(); idx = parseInt(slider.value, 10); show(idx); });
    idx = frames.length - 1;
    show(idx);
  });
})();
"##;

fn setup_section(h: &mut String, report: &Report) {
    h.push_str("<section id=\"setup\"><h2>Robot and scenario</h2><div class=\"kv\">");
    for (title, rows) in [("Robot", &report.robot), ("Scenario", &report.scenario)] {
        let _ = write!(h, "<div><h3>{title}</h3><table>");
        for (k, v) in rows {
            let _ = write!(h, "<tr><td>{}</td><td>{}</td></tr>", esc(k), esc(v));
        }
        h.push_str("</table></div>");
    }
    h.push_str("</div></section>\n");
}

/// Three numbers (attitude °, x m, y m) as labelled lines of one cell.
fn triple(v: &[f64; 3]) -> String {
    format!("φ_e {}°<br>x {} m<br>y {} m", sci(v[0]), sci(v[1]), sci(v[2]))
}

fn comparison_section(h: &mut String, report: &Report) {
    let _ = write!(
        h,
        "<section id=\"comparison\"><h2>Methods compared</h2><div class=\"scroll\"><table id=\"methods\">\
         <thead><tr><th>method</th><th>completed</th><th>singular at (s)</th><th>min κ</th>\
         <th>time with κ &lt; κ0 = {} (s)</th><th>max joint rate (°/s)</th>\
         <th>max tracking error</th><th>final error</th>\
         <th>reconfig&shy;urations</th><th>pauses (τ &gt; 0)</th><th>added time (s)</th>\
         <th>max joint accel (°/s²)</th><th>max joint torque (N·m)</th>\
         <th>max excursion (m, °)</th><th>base attitude (°)</th><th>max base rate (°/s)</th>\
         <th>declared limits</th></tr></thead><tbody>",
        report.kappa0
    );
    for m in &report.methods {
        let excursion = format!("{}, {}", num(m.max_excursion[0], 2), num(m.max_excursion[1], 1));
        let base = format!(
            "{} … {}",
            num(m.base_attitude_range_deg[0], 1),
            num(m.base_attitude_range_deg[1], 1)
        );
        let _ = write!(
            h,
            "<tr class=\"method\" data-method=\"{}\"><td><b>{}</b></td><td class=\"{}\">{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"violations\">{}</td></tr>",
            esc(&m.method),
            esc(&m.method),
            m.completed_class(),
            esc(&m.completed_text()),
            m.singular_at.map(|t| num(t, 3)).unwrap_or_else(|| "–".into()),
            num(m.min_kappa, 4),
            num(m.time_below_kappa0, 2),
            num(m.max_joint_rate_deg_s, 1),
            triple(&m.max_tracking_error),
            triple(&m.final_error),
            m.reconfigurations,
            m.pauses,
            num(m.added_time, 2),
            m.max_joint_accel_deg_s2.map_or("–".into(), sci),
            m.max_joint_torque_nm.map_or("–".into(), sci),
            excursion,
            base,
            num(m.max_base_rate_deg_s, 1),
            if m.limit_violations.is_empty() {
                "all held".to_string()
            } else {
                m.limit_violations.iter().map(|v| esc(v)).collect::<Vec<_>>().join("<br>")
            },
        );
    }
    h.push_str("</tbody></table></div>");
    if !report.notes.is_empty() {
        h.push_str("<ul class=\"notes\">");
        for n in &report.notes {
            let _ = write!(h, "<li>{}</li>", esc(n));
        }
        h.push_str("</ul>");
    }
    h.push_str("</section>\n");
}

fn animation_section(h: &mut String, report: &Report) {
    if report.animations.is_empty() {
        return;
    }
    h.push_str(
        "<section id=\"animations\"><h2>Animations</h2>\
         <div class=\"legend\"><span><i style=\"background:#0072b2\"></i>tracking</span>\
         <span><i style=\"background:#d55e00\"></i>reconfiguring (quasi-self-motion)</span>\
         <span><i style=\"background:#5b6475\"></i>desired end-effector path (dashed)</span>\
         <span>orange ring while reconfiguring: the excursion bound around the trigger position \
         (dashed: no bound declared, the excursion reached)</span>\
         <span>grey dot: system centre of mass (inertial origin); lower view: close-up of the \
         end-effector</span></div><div class=\"anims\">",
    );
    for a in &report.animations {
        let _ = write!(
            h,
            "<div class=\"anim\" data-method=\"{m}\"><h3>{m}</h3>\
             <svg class=\"whole\" xmlns=\"http://www.w3.org/2000/svg\"></svg>\
             <svg class=\"zoom\" xmlns=\"http://www.w3.org/2000/svg\"></svg>\
             <div class=\"controls\"><button type=\"button\">Play</button>\
             <select aria-label=\"speed\"><option value=\"1\">1×</option><option value=\"3\" selected>3×</option>\
             <option value=\"10\">10×</option></select><input type=\"range\" min=\"0\" value=\"0\"></div>\
             <div class=\"time\"></div>\
             <script type=\"application/json\">{json}</script></div>",
            m = esc(&a.method),
            json = animation_json(a)
        );
    }
    h.push_str("</div></section>\n");
}

fn figure_section(h: &mut String, report: &Report) {
    h.push_str("<section id=\"figures\"><h2>Figures</h2>");
    for f in &report.figures {
        let _ = writeln!(
            h,
            "<figure id=\"{}\">{}<figcaption>{}</figcaption></figure>",
            esc(&f.id),
            inline_svg(&f.svg),
            f.caption // captions are trusted HTML written by ffsr (may hold <b>)
        );
    }
    h.push_str("</section>\n");
}

/// The whole page. Deterministic: the same report gives the same bytes.
pub fn render(report: &Report, font_base64: &str) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>{}</style>\n</head>\n<body>\n",
        esc(&report.title),
        STYLE.replace("FONT_DATA", font_base64)
    );
    let _ = write!(
        h,
        "<header><h1>{}</h1><p>{}</p></header>\n<main>\n",
        esc(&report.title),
        esc(&report.intro)
    );
    comparison_section(&mut h, report);
    animation_section(&mut h, report);
    setup_section(&mut h, report);
    figure_section(&mut h, report);
    h.push_str("</main>\n");
    let _ = write!(h, "<script>{PLAYER}</script>\n</body>\n</html>\n");
    h
}

/// Base64 of `bytes`, for the embedded font.
pub fn base64(bytes: &[u8]) -> String {
    use base64::Engine as _;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_known_values() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }

    #[test]
    fn page_is_self_contained() {
        let r = Report {
            title: "t <1>".into(),
            intro: "i".into(),
            robot: vec![("mass".into(), "1 kg".into())],
            scenario: vec![],
            kappa0: 0.05,
            methods: vec![MethodRow {
                method: "qsm".into(),
                completed: true,
                stop_class: None,
                singular_at: None,
                min_kappa: 0.05,
                time_below_kappa0: 0.0,
                max_joint_rate_deg_s: 50.0,
                max_tracking_error: [1e-12, 1e-11, 2e-11],
                final_error: [0.0, 0.0, 0.0],
                reconfigurations: 3,
                pauses: 3,
                added_time: 9.0,
                max_joint_accel_deg_s2: Some(8e4),
                max_joint_torque_nm: None,
                max_excursion: [5.4, 50.0],
                base_attitude_range_deg: [-26.0, 64.0],
                max_base_rate_deg_s: 63.0,
                limit_violations: vec!["joint_accel <over>".into()],
            }],
            figures: vec![FigureBlock {
                id: "f".into(),
                caption: "c".into(),
                svg: "<?xml version=\"1.0\"?><svg width=\"10\" height=\"10\" viewBox=\"0 0 10 10\"></svg>".into(),
            }],
            animations: vec![Animation {
                method: "qsm".into(),
                frames: vec![AnimFrame { t: 0.0, tau: 0.0, reconfiguring: false, base: [[0.0; 2]; 4], chain: vec![[1.0, 2.0]] }],
                desired: vec![[1.0, 2.0]],
                loops: vec![AnimLoop { t_start: 0.0, t_end: 1.0, trigger: [1.0, 2.0], radius: 1.0, bounded: true }],
            }],
            notes: vec![],
        };
        let html = render(&r, "AAAA");
        assert!(html.contains("t &lt;1&gt;"));
        assert!(!html.contains("<?xml"));
        assert!(html.contains("<svg class=\"fig\""));
        assert!(html.contains("data-method=\"qsm\""));
        assert!(html.contains("\"loops\":[{\"t0\":0.000,\"t1\":1.000,\"p\":[1.0000,2.0000],\"rad\":1.0000,\"bound\":1}]"));
        // A completed plan over a declared limit is a warning, never a plain green yes.
        assert!(html.contains("<td class=\"warn\">yes (limits)</td>"), "{html}");
        assert!(html.contains("joint_accel &lt;over&gt;"));
        // No resource is loaded from elsewhere (the only URL is the SVG namespace name).
        for bad in ["src=\"http", "href=\"http", "url(http", "<link", "<script src"] {
            assert!(!html.contains(bad), "{bad}");
        }
        assert_eq!(html, render(&r, "AAAA"));
    }
}
