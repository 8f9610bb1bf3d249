//! `ffsr demo`: the paper's whole study in one command — singular surface, poses without
//! quasi-self-motion, the planners (the paper's three, lookahead, and the time-scaling and
//! fixed-base comparisons), the feasible start attitudes — written under one folder with an
//! HTML report.

use anyhow::{Result, anyhow};
use clap::Args;
use ffsr::planner::{
    DlsOptions, Limits, LookaheadOptions, Method, NoneOptions, Phase, Plan, PlanMetrics,
    QsmOptions, Scenario, TimescaleOptions,
};
use ffsr::singularity::SurfaceOptions;
use ffsr::{Robot, State};
use ffsr_io::render::Rendered;
use ffsr_io::report::{AnimFrame, AnimLoop, Animation, FigureBlock, MethodRow, Report};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Scenario file (TOML) or a built-in name (paper, paper-smooth) [default: paper]
    #[arg(long, value_name = "FILE|paper|paper-smooth")]
    pub scenario: Option<String>,
    /// Output folder of the report
    #[arg(long, value_name = "DIR", default_value = "ffsr-report")]
    pub out: PathBuf,
}

/// The methods compared, in table order.
const METHODS: [&str; 6] = ["none", "dls", "qsm", "lookahead", "timescale", "fixedbase"];
/// Grid step of the feasible-attitude figure, degrees.
const FEASIBLE_STEP_DEG: f64 = 0.1;
/// At most this many animation frames per method (the page stays small and smooth).
const MAX_FRAMES: usize = 900;

/// One stage of the run, shown on the terminal (hidden when stdout is not a terminal).
struct Stages {
    bar: ProgressBar,
}

impl Stages {
    fn new(total: u64) -> Stages {
        let bar = if std::io::stdout().is_terminal() {
            let b = ProgressBar::new(total);
            if let Ok(style) =
                ProgressStyle::with_template("{prefix:>6} [{bar:30}] {pos}/{len} {msg}")
            {
                b.set_style(style.progress_chars("=> "));
            }
            b.set_prefix("demo");
            b
        } else {
            ProgressBar::hidden()
        };
        Stages { bar }
    }
    fn start(&self, what: &str) {
        self.bar.set_message(what.to_string());
    }
    fn done(&self) {
        self.bar.inc(1);
    }
}

/// The scenario with another method: the scenario's own parameters when it names this
/// method, the paper's otherwise.
fn with_method(base: &Scenario, name: &str) -> Scenario {
    let mut s = base.clone();
    if s.method.name() != name {
        s.method = Method::paper(name).expect("a built-in method");
    }
    s
}

/// Name of the extra row: qsm on the scenario's smooth variant ([`smooth_variant`]).
const SMOOTH: &str = "qsm-smooth";

/// qsm on the scenario with the limits of the built-in `paper-smooth` scenario
/// ([`Limits::paper_smooth`]: 100 °/s², 1 m, 10°) wherever the scenario declares none of its
/// own; `None` when it already declares all three (then its qsm row is the smooth one).
fn smooth_variant(base: &Scenario) -> Option<Scenario> {
    let mut s = with_method(base, "qsm");
    let own = s.options.limits;
    let smooth = Limits::paper_smooth();
    let limits = Limits {
        joint_accel: own.joint_accel.or(smooth.joint_accel),
        excursion_m: own.excursion_m.or(smooth.excursion_m),
        excursion_rad: own.excursion_rad.or(smooth.excursion_rad),
        ..own
    };
    if limits == own {
        return None;
    }
    s.options.limits = limits;
    Some(s)
}

/// The SVG text of a rendered figure for the report (moved out: the file is written already).
fn take_svg(figures: &mut [Rendered], stem: &str) -> Result<String> {
    let f = figures.iter_mut().find(|f| f.stem == stem);
    f.map(|f| std::mem::take(&mut f.svg)).ok_or_else(|| anyhow!("no figure {stem}"))
}

/// What the report says of one plan, computed once: the inverse dynamics
/// ([`crate::cmd::plan::plan_torques`]; `None` for a plan without motion) and the metrics
/// derived from them.
struct Analysed {
    name: &'static str,
    plan: Plan,
    dynamics: Option<ffsr::planner::PlanDynamics>,
    metrics: PlanMetrics,
}

impl Analysed {
    fn new(name: &'static str, s: &Scenario, plan: Plan) -> Result<Analysed> {
        let dynamics = crate::cmd::plan::plan_torques(s, &plan)?;
        let metrics = ffsr::planner::plan_metrics(&s.robot, &plan, dynamics.as_ref());
        Ok(Analysed { name, plan, dynamics, metrics })
    }
}

pub fn run(args: &DemoArgs) -> Result<()> {
    let started = Instant::now();
    let (report, index) = build(args)?;
    ffsr_io::output::emit(&print_summary(&report, &index, started.elapsed().as_secs_f64()))
}

/// Computes, renders and writes the report; returns it and the final path of its index.html.
/// Each thing is computed once: the singular surface (drawn by the surface figures and the
/// joint-space figure of every plan), each plan and its dynamics (for its files, its table
/// row, its animation and the notes); the report's figures are the SVG text just rendered.
fn build(args: &DemoArgs) -> Result<(Report, PathBuf)> {
    let label = args.scenario.clone().unwrap_or_else(|| "paper".into());
    let scenario = crate::scope::planar_scenario(
        "demo",
        args.scenario.as_deref(),
        "`ffsr plan --scenario FILE --method none|dls` for its plans",
    )?;
    let robot = scenario.robot.clone();
    robot.require_three_links()?;
    // The paper's own study (its robot on its path): the report compares with the paper's
    // figures and numbers; any other scenario gets no paper-specific text.
    let paper =
        robot == Robot::paper() && Scenario::paper("qsm").is_some_and(|p| p.path == scenario.path);
    let cf = |fig: &str| if paper { format!(" (cf. Fig. {fig})") } else { String::new() };
    // The report is built in a temporary folder beside --out and swapped in at the end.
    let set = ffsr_io::output::OutputSet::new(&args.out, "--out")?;
    let out = set.path();
    let smooth = smooth_variant(&scenario);
    let stages = Stages::new(5 + METHODS.len() as u64 + u64::from(smooth.is_some()));
    let mut figures = Vec::new();

    // Fig. 2: singular surface.
    stages.start("singular surface");
    let surface = crate::cmd::surface::compute(&robot, &SurfaceOptions::default(), None)?;
    let mut rendered = ffsr_io::render::surface::figures(&surface)?;
    crate::cmd::surface::write_outputs(&surface, &rendered, &out.join("surface"))?;
    figures.push(FigureBlock {
        id: "fig2b".into(),
        caption: format!(
            "<b>Singular surface, θ1–θ2 view{}.</b> det J_g = 0 ⇔ M(θ1, θ2) = 0 for every θ3 \
             (Property 1: independent of the base attitude); {} roots on a 2° θ1 grid, refined to \
             1e-12 rad, and the traced curves. The set is symmetric about the origin (Property 2).",
            cf("2b"),
            surface.roots.len()
        ),
        svg: take_svg(&mut rendered, "surface")?,
    });
    figures.push(FigureBlock {
        id: "fig2a".into(),
        caption: format!(
            "<b>Singular surface in joint space{}.</b> The curves of M = 0 extruded along θ3.",
            cf("2a")
        ),
        svg: take_svg(&mut rendered, "surface_3d")?,
    });
    stages.done();

    // Fig. 5: poses without quasi-self-motion.
    stages.start("poses without quasi-self-motion");
    let region_dir = out.join("no_qsm_region");
    ffsr_io::output::ensure_dir(&region_dir)?;
    let csv = crate::cmd::no_qsm_region::region_csv(&robot, 5f64.to_radians(), 72)?;
    ffsr_io::output::write_atomic(&region_dir.join("no_qsm_region.csv"), csv.as_bytes())?;
    let mut region = crate::cmd::no_qsm_region::Region::of(&robot)?.render()?;
    region.write(&region_dir)?;
    figures.push(FigureBlock {
        id: "fig5".into(),
        caption: format!(
            "<b>End-effector poses without quasi-self-motion{}.</b> On these surfaces the base \
             attitude that reaches the pose is unique, so no reconfiguration exists; they bound \
             the reachable poses (shaded: unreachable).{}",
            cf("5"),
            inner_surfaces(&robot)
        ),
        svg: std::mem::take(&mut region.svg),
    });
    stages.done();

    // Fig. 6: the desired path.
    stages.start("desired path");
    let mut path = ffsr_io::render::desired_path::render(&scenario)?;
    path.write(out)?;
    figures.push(FigureBlock {
        id: "fig6".into(),
        caption: format!(
            "<b>Desired end-effector path{}.</b> Velocity and displacement of each pose \
             coordinate over the path time τ ∈ [0, {:.2}] s.",
            cf("6"),
            scenario.path.duration()
        ),
        svg: std::mem::take(&mut path.svg),
    });
    stages.done();

    // Figs. 7–9: the three planners. κ0 of the table: the scenario's qsm threshold.
    let kappa0 = with_method(&scenario, "qsm").method.threshold().expect("qsm has a threshold");
    let mut rows = Vec::new();
    let mut animations = Vec::new();
    let mut plans = Vec::new();
    for name in METHODS {
        stages.start(&format!("planning with {name}"));
        let s = with_method(&scenario, name);
        let a = Analysed::new(name, &s, crate::cmd::plan::run_plan(&s)?)?;
        let rendered = ffsr_io::render::plan::render(&a.plan, Some(&surface))?;
        let dir = out.join(name);
        ffsr_io::plan_files::write_computed(
            &dir,
            &label,
            &s,
            &a.plan,
            a.dynamics.as_ref(),
            &rendered,
        )?;
        let fig_no = match name {
            "none" => Some(7),
            "dls" => Some(8),
            "qsm" => Some(9),
            _ => None,
        };
        for r in rendered {
            figures.push(FigureBlock {
                id: format!("{name}-{}", r.stem),
                caption: plan_caption(name, &r.stem, fig_no, &a.plan, paper),
                svg: r.svg,
            });
        }
        rows.push(method_row(&robot, &a, kappa0));
        animations.push(animation(&robot, &s, &a));
        plans.push(a);
        stages.done();
    }
    // qsm once more under the paper-smooth limits, beside the scenario's own qsm: the table
    // row, the animation (with the excursion bound) and the plan's files; no figures.
    if let Some(s) = &smooth {
        stages.start(&format!("planning with {SMOOTH}"));
        let a = Analysed::new(SMOOTH, s, crate::cmd::plan::run_plan(s)?)?;
        let rendered = ffsr_io::render::plan::render(&a.plan, Some(&surface))?;
        let smooth_label = format!("{label}, smooth");
        let dir = out.join(SMOOTH);
        ffsr_io::plan_files::write_computed(
            &dir,
            &smooth_label,
            s,
            &a.plan,
            a.dynamics.as_ref(),
            &rendered,
        )?;
        rows.push(method_row(&robot, &a, kappa0));
        animations.push(animation(&robot, s, &a));
        plans.push(a);
        stages.done();
    }

    // The feasible start attitudes of the path (what lookahead chooses from).
    stages.start("feasible start attitudes");
    let fopts = ffsr::planner::FeasibleOptions {
        step: FEASIBLE_STEP_DEG.to_radians(),
        ..ffsr::planner::FeasibleOptions::default()
    };
    let la = with_method(&scenario, "lookahead");
    let feasible = ffsr::planner::feasible_attitudes(&la, &fopts)?;
    let mut rendered = ffsr_io::render::feasible::render(&la, &feasible)?;
    let feasible_dir = out.join("feasible");
    crate::cmd::feasible_attitudes::write_outputs(
        &feasible_dir,
        &label,
        &la,
        &feasible,
        &rendered,
    )?;
    figures.push(FigureBlock {
        id: "feasible".into(),
        caption: feasible_caption(
            &feasible,
            plans.iter().find(|a| a.name == "lookahead").map(|a| &a.plan),
        ),
        svg: std::mem::take(&mut rendered.svg),
    });
    stages.done();

    // The closed-loop term fights the damping of DLS; show the paper's open-loop DLS beside it.
    let mut extra_notes = Vec::new();
    if scenario.options.feedback_gain != 0.0 {
        let mut open = with_method(&scenario, "dls");
        open.options.feedback_gain = 0.0;
        let p = crate::cmd::plan::run_plan(&open)?;
        let f = p.final_error();
        let closed = plans.iter().find(|a| a.name == "dls").map(|a| a.plan.min_kappa());
        // What the comparison shows, from the two plans' numbers.
        let verdict = match closed {
            Some(c) if c < p.min_kappa() => {
                " — the feedback pulls DLS closer to the singular surface"
            }
            Some(c) if c > p.min_kappa() => " — the open loop comes closer to the singular surface",
            _ => "",
        };
        let shown = |v: f64| if v.abs() < 5e-5 { 0.0 } else { v };
        extra_notes.push(format!(
            "dls with the paper's open loop (feedback gain 0) instead of K = {} 1/s: min κ {:.4}, \
             final error {:.4}°, {:.4} m, {:.4} m{verdict}.",
            scenario.options.feedback_gain,
            p.min_kappa(),
            shown(f[0].to_degrees()),
            shown(f[1]),
            shown(f[2])
        ));
    }

    stages.start("report");
    let font = ffsr_io::report::base64(dejavu::sans::regular());
    let report = Report {
        title: format!("ffsr report — {}", scenario_title(&label, &robot)),
        intro: "Singularity analysis and continuous-path planning of a planar free-floating space \
                robot: plain resolved motion rate control (none), damped least squares with adaptive \
                damping (dls), the quasi-self-motion method (qsm) and its look-ahead form, which \
                chooses the start with the whole path in view (lookahead), against the time scaling \
                of the path (timescale) and RMRC with the fixed-base Jacobian (fixedbase), on the \
                same desired path."
            .into(),
        robot: robot_rows(&robot),
        scenario: scenario_rows(&label, &scenario, smooth.as_ref()),
        kappa0,
        methods: rows,
        figures,
        animations,
        notes: notes(&plans, paper).into_iter().chain(extra_notes).collect(),
    };
    let html = ffsr_io::report::render(&report, &font);
    ffsr_io::output::write_atomic(&out.join("index.html"), html.as_bytes())?;
    let index = set.final_path(&out.join("index.html"));
    set.commit()?;
    stages.done();
    stages.bar.finish_and_clear();
    Ok((report, index))
}

fn scenario_title(label: &str, robot: &Robot) -> String {
    match robot.name() {
        Some(n) => format!("scenario {label}, robot {n}"),
        None => format!("scenario {label}"),
    }
}

fn robot_rows(robot: &Robot) -> Vec<(String, String)> {
    let b = robot.base();
    let mut rows = vec![
        ("name".to_string(), robot.name().unwrap_or("(unnamed)").to_string()),
        (
            "base B0".into(),
            format!("m = {} kg, I = {} kg m², L0 = {} m", b.mass, b.inertia, b.joint_offset),
        ),
    ];
    for (j, l) in robot.links().iter().enumerate() {
        let range = match robot.joint_ranges()[j] {
            Some(r) => {
                format!(", θ{} ∈ [{:.1}°, {:.1}°]", j + 1, r.min.to_degrees(), r.max.to_degrees())
            }
            None => String::new(),
        };
        rows.push((
            format!("link B{}", j + 1),
            format!(
                "m = {} kg, I = {:.3} kg m², L = {} m, CoM at {}·L{range}",
                l.mass, l.inertia, l.length, l.com
            ),
        ));
    }
    let v = robot.virtual_lengths();
    rows.push((
        "virtual lengths".into(),
        format!(
            "b̂0 = {:.4} m, L̂ = {} m",
            v[0],
            v[1..].iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", ")
        ),
    ));
    rows.push(("total mass".into(), format!("{} kg", robot.total_mass())));
    rows
}

fn deg_list(v: &[f64]) -> String {
    v.iter().map(|x| format!("{:.2}", x.to_degrees())).collect::<Vec<_>>().join(", ")
}

/// The declared limits beyond the joint rate, for people.
fn describe_limits(l: &Limits) -> String {
    let mut parts = Vec::new();
    if let Some(a) = l.joint_accel {
        parts.push(format!("joint accel ≤ {:.1} °/s²", a.to_degrees()));
    }
    if let Some(t) = l.joint_torque {
        parts.push(format!("joint torque ≤ {}, {}, {} N·m", t[0], t[1], t[2]));
    }
    if let Some(b) = l.base_rate {
        parts.push(format!("base rate ≤ {:.1} °/s", b.to_degrees()));
    }
    if let Some(m) = l.excursion_m {
        parts.push(format!("excursion ≤ {m} m"));
    }
    if let Some(r) = l.excursion_rad {
        parts.push(format!("excursion ≤ {:.1}°", r.to_degrees()));
    }
    if parts.is_empty() { "none (the paper's settings)".into() } else { parts.join(", ") }
}

fn scenario_rows(label: &str, s: &Scenario, smooth: Option<&Scenario>) -> Vec<(String, String)> {
    let start = s.robot.pose(&s.initial);
    let mut rows = vec![
        ("scenario".into(), label.to_string()),
        (
            "initial state".into(),
            format!(
                "φ0 = {:.2}°, θ = ({})°",
                s.initial.base_attitude.to_degrees(),
                deg_list(&s.initial.joints)
            ),
        ),
        (
            "initial pose".into(),
            format!(
                "φ_e = {:.3}°, x = {:.4} m, y = {:.4} m",
                start.attitude.to_degrees(),
                start.x,
                start.y
            ),
        ),
        ("desired path".into(), format!("{:.2} s of path time", s.path.duration())),
        ("methods".into(), METHODS.map(|m| describe(&with_method(s, m).method)).join("; ")),
        (
            "integration".into(),
            format!("{}, step {} s", s.options.integrator.name(), s.options.step),
        ),
        (
            "feedback gain".into(),
            if s.options.feedback_gain == 0.0 {
                "0 (open loop, as in the paper)".into()
            } else {
                format!("{} 1/s (closed-loop correction K·(X_d − X_e))", s.options.feedback_gain)
            },
        ),
        (
            "joint-rate limit".into(),
            format!("{} °/s", ffsr::angle::degrees_as_written(s.options.max_joint_rate)),
        ),
        ("other limits".into(), describe_limits(&s.options.limits)),
    ];
    if let Some(v) = smooth {
        rows.push((
            SMOOTH.into(),
            format!("qsm with {} (the paper-smooth limits)", describe_limits(&v.options.limits)),
        ));
    }
    rows
}

/// The method and its parameters, for people.
fn describe(m: &Method) -> String {
    match m {
        Method::None(NoneOptions { kappa_floor, blowup_rate }) => format!(
            "none (stop when κ < {kappa_floor} or a joint rate > {:.0} °/s)",
            blowup_rate.to_degrees()
        ),
        Method::Dls(DlsOptions { threshold, max_damping }) => format!(
            "dls (κ0 = {threshold}, λ²_m = {}, {}, {})",
            max_damping[0], max_damping[1], max_damping[2]
        ),
        Method::Qsm(QsmOptions { threshold, rate_trigger, .. }) => format!(
            "qsm (κ0 = {threshold}{})",
            if *rate_trigger { ", also before a joint rate would exceed the limit" } else { "" }
        ),
        Method::Lookahead(LookaheadOptions { threshold, margin, screen_step, .. }) => format!(
            "lookahead (κ0 = {threshold}, margin {margin}, starts screened every {}°)",
            ffsr::angle::degrees_as_written(*screen_step)
        ),
        Method::Timescale(TimescaleOptions { kappa_floor }) => {
            format!("timescale (path clock slowed to the rate limit; stalls at κ < {kappa_floor})")
        }
        Method::FixedBase => "fixedbase (RMRC with the fixed-base Jacobian)".into(),
        Method::Nullspace(o) => format!(
            "nullspace (pseudo-inverse RMRC climbing κ in the null space, gain {}, κ0 = {}{})",
            o.gain,
            o.threshold,
            if o.always { "" } else { ", below κ0 only" }
        ),
    }
}

/// The caption of the feasible start attitudes; what lookahead did comes from its `plan`
/// (a reconfiguration before the motion only if it made one).
fn feasible_caption(f: &ffsr::planner::FeasibleAttitudes, lookahead: Option<&Plan>) -> String {
    let current = match f.current.sample.first_below {
        Some(t) => format!("goes below κ0 = {} at τ = {t:.2} s", f.threshold),
        None => format!("keeps κ ≥ κ0 = {} throughout", f.threshold),
    };
    let did = match lookahead.and_then(Plan::preparatory) {
        Some(r) => {
            format!(
                "lookahead reconfigures once before the motion, to φ0 = {:.2}° (the screened \
                 choice: φ0 = {:.2}°, branch {:+}, min κ {:.4})",
                r.end.base_attitude.to_degrees(),
                f.chosen.state.base_attitude.to_degrees(),
                f.chosen.branch.sign(),
                f.chosen.sample.min_kappa
            )
        }
        None => "lookahead starts from the current state (no reconfiguration before the \
                 motion)"
            .into(),
    };
    let ranges: Vec<String> = f
        .intervals
        .iter()
        .map(|i| {
            format!(
                "[{:.3}°, {:.3}°] on branch {:+} (best min κ {:.4})",
                i.start.to_degrees(),
                i.end.to_degrees(),
                i.branch.sign(),
                i.best_min_kappa
            )
        })
        .collect();
    format!(
        "<b>Feasible start attitudes.</b> Along a given path the motion is fixed by its start, so κ \
         over the whole path is a function of the base attitude φ0 and the elbow branch at X_d(0): \
         {} starts simulated (every {}°, both branches). {} The current state (φ0 = {:.2}°) \
         {current}; {did}.",
        f.samples.len(),
        ffsr::angle::degrees_as_written(f.step),
        if ranges.is_empty() {
            "No start keeps κ ≥ κ0 over the whole path.".to_string()
        } else {
            format!("κ ≥ κ0 throughout for φ0 in {}.", ranges.join(", "))
        },
        f.current.state.base_attitude.to_degrees(),
    )
}

/// One table row; `k0` is the report's κ0 (the same for every row, so `none` is measured
/// against the threshold the other methods use).
fn method_row(robot: &Robot, a: &Analysed, k0: f64) -> MethodRow {
    let (name, plan, m) = (a.name, &a.plan, &a.metrics);
    let mut below = 0.0;
    for w in plan.records.windows(2) {
        if w[0].phase == Phase::Track && w[0].kappa < k0 {
            below += w[1].t - w[0].t;
        }
    }
    let e = plan.max_tracking_error();
    let f = plan.final_error();
    let violations = ffsr::planner::limit_violations(robot, plan, a.dynamics.as_ref());
    MethodRow {
        method: name.to_string(),
        completed: plan.completed(),
        stop_class: plan.stop_class().map(|c| c.name().to_string()),
        singular_at: plan.singular_at(),
        // The tracking minimum: a reconfiguration passes low κ on purpose (its own minimum is
        // `min_kappa_reconfiguring`).
        min_kappa: plan.min_tracking_kappa(),
        min_kappa_reconfiguring: plan
            .records
            .iter()
            .filter(|r| r.phase == Phase::Reconfigure)
            .map(|r| r.kappa)
            .reduce(f64::min),
        time_below_kappa0: below,
        max_joint_rate_deg_s: plan.max_joint_rate().to_degrees(),
        max_tracking_error: [e[0].to_degrees(), e[1], e[2]],
        final_error: [f[0].to_degrees(), f[1], f[2]],
        reconfigurations: plan.reconfigurations.len(),
        pauses: plan.pauses(),
        added_time: plan.total_time() - plan.path_time(),
        max_joint_accel_deg_s2: m.max_joint_accel.map(f64::to_degrees),
        max_joint_torque_nm: m.max_joint_torque,
        max_excursion: [m.max_excursion.position, m.max_excursion.attitude.to_degrees()],
        base_attitude_range_deg: [
            m.base_attitude_range.0.to_degrees(),
            m.base_attitude_range.1.to_degrees(),
        ],
        max_base_rate_deg_s: m.max_base_rate.to_degrees(),
        limit_violations: violations.iter().map(|v| v.to_string()).collect(),
    }
}

/// The inner no-QSM surfaces this robot has (the outer one, the paper's Eq. 84, always exists).
fn inner_surfaces(robot: &Robot) -> String {
    let v = robot.virtual_lengths();
    let (b0, l1, l2) = (v[0], v[1], v[2]);
    let mut parts = Vec::new();
    if (l1 - l2).abs() > b0 {
        parts.push("ρ = |L̂1 − L̂2| − b̂0");
    }
    if b0 > l1 + l2 {
        parts.push("ρ = b̂0 − (L̂1 + L̂2)");
    }
    match parts.as_slice() {
        [] => " This robot has only the outer surface (Eq. 84).".into(),
        _ => format!(
            " Besides the outer surface (Eq. 84), this robot has the inner surface {}.",
            parts.join(" and ")
        ),
    }
}

/// What the reconfigurations of a plan did, for a caption: how many, how many paused the
/// tracking, whether one came before the motion, the time they add.
fn reconfiguration_summary(plan: &Plan) -> String {
    let n = plan.reconfigurations.len();
    let plural = |k: usize, one: &str, many: &str| {
        if k == 1 { format!("1 {one}") } else { format!("{k} {many}") }
    };
    let mut parts = vec![plural(plan.pauses(), "pause", "pauses") + " during tracking"];
    if plan.preparatory().is_some() {
        parts.push("one before the motion (τ = 0)".into());
    }
    format!(
        "{} (orange: {}) adding {:.2} s",
        plural(n, "reconfiguration", "reconfigurations"),
        parts.join(", "),
        plan.reconfiguration_time()
    )
}

fn plan_caption(name: &str, stem: &str, fig: Option<u32>, plan: &Plan, paper: bool) -> String {
    let what = match stem {
        "kappa" => "singularity measure κ(t) with the threshold κ0",
        "joints" => "joint trajectory in the θ1–θ2 plane over the singular surface",
        "rates" => "joint rates",
        "pose" => "end-effector pose and its tracking error",
        "damping" => "damping factors λ²_i of Eq. 40",
        other => other,
    };
    let outcome = if let Some(t) = plan.singular_at() {
        format!(" Stopped at the singularity at t = {t:.3} s.")
    } else if let Some(class) = plan.stop_class() {
        format!(" Failed ({class}) at t = {:.3} s: see the notes.", plan.total_time())
    } else if !plan.reconfigurations.is_empty() {
        format!(" {}.", reconfiguration_summary(plan))
    } else {
        String::new()
    };
    match fig {
        Some(fig) if paper => format!("<b>{name}: {what} (cf. Fig. {fig}).</b>{outcome}"),
        Some(_) => format!("<b>{name}: {what}.</b>{outcome}"),
        None => format!("<b>{name}: {what}.</b>{outcome}"),
    }
}

/// Frames of the animation: records decimated to at most [`MAX_FRAMES`], phase changes kept;
/// each reconfiguration's trigger position with the excursion bound around it (or, without a
/// bound, the excursion it reached).
fn animation(robot: &Robot, s: &Scenario, a: &Analysed) -> Animation {
    let (name, plan) = (a.name, &a.plan);
    let n = plan.records.len();
    let stride = n.div_ceil(MAX_FRAMES).max(1);
    let l0 = robot.base().joint_offset;
    let reach: f64 = robot.links().iter().map(|l| l.length).sum();
    let half = if l0 > 0.0 { l0 } else { 0.05 * reach };
    let frames = plan
        .records
        .iter()
        .enumerate()
        .filter(|(i, r)| {
            i % stride == 0 || *i + 1 == n || (*i > 0 && plan.records[i - 1].phase != r.phase)
        })
        .map(|(_, r)| {
            let state = State::new(r.base_attitude, r.joints.to_vec());
            let chain = robot.joint_positions(&state);
            let (sn, cs) = r.base_attitude.sin_cos();
            let c = [chain[0][0] - l0 * cs, chain[0][1] - l0 * sn];
            let corner =
                |a: f64, b: f64| [c[0] + half * (a * cs - b * sn), c[1] + half * (a * sn + b * cs)];
            AnimFrame {
                t: r.t,
                tau: r.tau,
                reconfiguring: r.phase == Phase::Reconfigure,
                base: [corner(1.0, 1.0), corner(-1.0, 1.0), corner(-1.0, -1.0), corner(1.0, -1.0)],
                chain,
            }
        })
        .collect();
    let duration = s.path.duration();
    let desired = (0..=300)
        .map(|k| {
            let p = s.path.pose(duration * k as f64 / 300.0);
            [p.x, p.y]
        })
        .collect();
    let bound = s.options.limits.excursion_m;
    let loops = plan
        .reconfigurations
        .iter()
        .zip(&a.metrics.reconfiguration_excursions)
        .map(|(r, e)| {
            let p = robot.pose(&r.start);
            AnimLoop {
                t_start: r.t_start,
                t_end: r.t_end,
                trigger: [p.x, p.y],
                radius: bound.unwrap_or(e.position),
                bounded: bound.is_some(),
            }
        })
        .collect();
    Animation { method: name.to_string(), frames, desired, loops }
}

fn notes(plans: &[Analysed], paper: bool) -> Vec<String> {
    let mut out = Vec::new();
    for Analysed { name, plan, metrics, .. } in plans {
        if let Some(reason) = plan.stop_reason() {
            out.push(format!("{name}: {reason}"));
        }
        let reached = &metrics.reconfiguration_excursions;
        for (i, (r, e)) in plan.reconfigurations.iter().zip(reached).enumerate() {
            let pieces =
                if r.pieces > 1 { format!(" in {} loops", r.pieces) } else { String::new() };
            out.push(format!(
                "{name} reconfiguration {}: t = {:.3} → {:.3} s ({:.2} s{pieces}), amplitude {:.1}°, \
                 κ {:.4} → {:.4}, loop closure error {:.1e}, end-effector excursion {:.3} m, {:.2}°",
                i + 1,
                r.t_start,
                r.t_end,
                r.duration,
                r.max_amplitude.to_degrees(),
                r.kappa_before,
                r.kappa_after,
                r.loop_closure_error,
                e.position,
                e.attitude.to_degrees()
            ));
        }
    }
    if paper {
        out.push(
            "The paper reports reconfiguration durations of 7.18, 7.99 and 8.26 s at ≤ 50 °/s; \
             ffsr's Basis-Algorithm paths are time-scaled so one joint runs at the limit \
             throughout."
                .into(),
        );
    }
    out
}

/// The table printed at the end of the run.
fn print_summary(report: &Report, index: &Path, seconds: f64) -> String {
    let mut o = String::new();
    outln!(o, "{}", report.title);
    outln!(
        o,
        "{:<10} {:>16} {:>11} {:>8} {:>13} {:>24} {:>6} {:>6} {:>9} {:>11} {:>15} {:>6}",
        "method",
        "completed",
        "singular s",
        "min κ track",
        "max rate °/s",
        "final error °, m, m",
        "reconf",
        "pauses",
        "added s",
        "max τ N·m",
        "excursion m, °",
        "limits"
    );
    for m in &report.methods {
        outln!(
            o,
            "{:<10} {:>16} {:>11} {:>8.4} {:>13.1} {:>24} {:>6} {:>6} {:>9.2} {:>11} {:>15} {:>6}",
            m.method,
            m.completed_text(),
            m.singular_at.map(|t| format!("{t:.3}")).unwrap_or_else(|| "–".into()),
            m.min_kappa,
            m.max_joint_rate_deg_s,
            {
                let z = |v: f64, d: usize| ffsr_io::report::unsigned_zero(format!("{v:.d$}"));
                format!(
                    "{}, {}, {}",
                    z(m.final_error[0], 3),
                    z(m.final_error[1], 4),
                    z(m.final_error[2], 4)
                )
            },
            m.reconfigurations,
            m.pauses,
            m.added_time,
            m.max_joint_torque_nm.map_or("–".into(), |v| format!("{v:.4e}")),
            format!("{:.2}, {:.1}", m.max_excursion[0], m.max_excursion[1]),
            if m.limit_violations.is_empty() {
                "held".to_string()
            } else {
                format!("{} over", m.limit_violations.len())
            }
        );
    }
    outln!(o, "report: {} ({seconds:.1} s)", index.display());
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_demo_computes_each_thing_once_and_reports_what_it_wrote() {
        // The paper's scenario on a 5 s path at a 10 ms step (every stage, a third of the work).
        let dir = tempfile::tempdir().unwrap();
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/paper.toml"))
                .unwrap()
                .replace("step = 0.001 ", "step = 0.01 ")
                .replace("duration = 15.0", "duration = 5.0");
        let file = dir.path().join("short.toml");
        std::fs::write(&file, text).unwrap();
        let scenario = ffsr_io::scenario::load_scenario(file.to_str()).unwrap();
        assert_eq!((scenario.options.step, scenario.path.duration()), (0.01, 5.0));
        let out = dir.path().join("report");
        // Counted on this thread only, so tests running beside this one do not count.
        let before = crate::counts::counts();
        let args = DemoArgs { scenario: Some(file.to_str().unwrap().into()), out: out.clone() };
        let (report, index) = build(&args).unwrap();
        let after = crate::counts::counts();
        let done = |w: crate::counts::Work| after[w as usize] - before[w as usize];
        // The six methods and qsm under the smooth limits, each planned once with its
        // dynamics once, plus the open-loop dls of the notes (the scenario's feedback gain is
        // not 0; no dynamics); one singular surface for the two surface figures and the
        // seven joint-space figures.
        assert!(smooth_variant(&scenario).is_some());
        assert_ne!(scenario.options.feedback_gain, 0.0);
        let plans = METHODS.len() + 1;
        assert_eq!(done(crate::counts::Work::Plan), plans + 1);
        assert_eq!(done(crate::counts::Work::Dynamics), plans);
        assert_eq!(done(crate::counts::Work::Surface), 1);
        assert_eq!(index, out.join("index.html"));
        for m in METHODS.iter().copied().chain([SMOOTH]) {
            assert!(out.join(m).join("joints.svg").is_file(), "{m}: no joints.svg");
        }
        // The report's figures are the files written (taken from memory, not re-read).
        let page = std::fs::read_to_string(&index).unwrap();
        let files = [
            ("fig2b", "surface/surface.svg"),
            ("fig2a", "surface/surface_3d.svg"),
            ("fig5", "no_qsm_region/no_qsm_region.svg"),
            ("fig6", "desired_path.svg"),
            ("qsm-joints", "qsm/joints.svg"),
            ("dls-damping", "dls/damping.svg"),
            ("feasible", "feasible/feasible.svg"),
        ];
        assert_eq!(report.figures.len(), 4 + 4 * METHODS.len() + 1 + 1);
        for (id, file) in files {
            let block = report.figures.iter().find(|f| f.id == id).expect(id);
            let svg = std::fs::read_to_string(out.join(file)).unwrap();
            assert_eq!(block.svg, svg, "{id} is not {file}");
            let inline = ffsr_io::report::inline_svg(&svg);
            assert!(svg.starts_with("<svg") && page.contains(&inline), "{file} not in the page");
        }
    }

    #[test]
    fn a_singular_stop_of_fixedbase_or_timescale_has_its_time_in_the_row() {
        // fixedbase driving the small servicer's arm through its fixed-base singularity
        // (an unresolved step) and timescale on the paper path (a stalled clock): each row
        // gives the stop's own time, never "–".
        use ffsr::path::DesiredPath;
        use ffsr::planner::{Method, PlanOptions, Stop};
        let link =
            |mass: f64, inertia: f64, length: f64| ffsr::Link { mass, inertia, length, com: 0.5 };
        let smallsat = Robot::new(
            None,
            ffsr::Base { mass: 150.0, inertia: 25.0, joint_offset: 0.5 },
            vec![link(20.0, 6.6667, 2.0), link(15.0, 4.05, 1.8), link(10.0, 0.8333, 1.0)],
        )
        .unwrap();
        let s = ffsr::State::new(0.0, [60.0f64, 30.0, -20.0].map(f64::to_radians).to_vec());
        let still = ffsr::path::Trapezoid { rate: 0.0, ramp: 0.0, duration: 6.0 };
        let inward = ffsr::path::Trapezoid { rate: -0.2, ramp: 0.5, duration: 6.0 };
        let path = DesiredPath::trapezoid(smallsat.pose(&s), [still, inward, still]).unwrap();
        let options = PlanOptions { step: 0.01, ..Default::default() };
        let fixed =
            ffsr::planner::plan(&smallsat, &s, &path, &Method::FixedBase, &options).unwrap();
        let paper = Scenario::paper("timescale").unwrap();
        let fast = PlanOptions { step: 0.01, ..paper.options };
        let clock =
            ffsr::planner::plan(&paper.robot, &paper.initial, &paper.path, &paper.method, &fast)
                .unwrap();
        for (name, robot, plan) in
            [("fixedbase", &smallsat, fixed), ("timescale", &paper.robot, clock)]
        {
            let t = match plan.stop {
                Some(Stop::Unresolved { t, .. } | Stop::ClockStalled { t, .. }) => t,
                ref other => panic!("{name}: {other:?}"),
            };
            let metrics = ffsr::planner::plan_metrics(robot, &plan, None);
            let a = Analysed { name: "x", plan, dynamics: None, metrics };
            assert_eq!(method_row(robot, &a, 0.05).singular_at, Some(t), "{name}");
        }
    }
}
