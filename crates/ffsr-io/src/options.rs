//! The options a front end sets on a planar scenario (the CLI's `ffsr plan` flags, the Python
//! package's `ffsr.plan` keywords): method and integrator names and [`PlanOverrides`].

use anyhow::{Result, bail};
use ffsr::planner::{Integrator, Method, Scenario, Target};

/// A planning method by name (`ffsr plan --method`, `ffsr.plan(method=…)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum MethodName {
    /// Plain resolved motion rate control (stops at the singular blow-up)
    None,
    /// Damped least squares with adaptive half-cosine damping (Eq. 40)
    Dls,
    /// Quasi-self-motion: pause, reconfigure to max κ, resume (Sec. 5.3.2)
    Qsm,
    /// Look-ahead QSM: choose the start (and any later target) with the whole path in view
    Lookahead,
    /// Exact tracking on a path clock slowed to the joint-rate limit (fails in a singularity)
    Timescale,
    /// RMRC with the fixed-base manipulator Jacobian (tracking error, no guarantee)
    Fixedbase,
    /// Pseudo-inverse RMRC climbing κ in the null space (redundant arms)
    Nullspace,
}

impl MethodName {
    /// Every method, in the order of the help text.
    pub const ALL: [MethodName; 7] = [
        MethodName::None,
        MethodName::Dls,
        MethodName::Qsm,
        MethodName::Lookahead,
        MethodName::Timescale,
        MethodName::Fixedbase,
        MethodName::Nullspace,
    ];

    /// The library's method name.
    pub fn name(self) -> &'static str {
        match self {
            MethodName::None => "none",
            MethodName::Dls => "dls",
            MethodName::Qsm => "qsm",
            MethodName::Lookahead => "lookahead",
            MethodName::Timescale => "timescale",
            MethodName::Fixedbase => "fixedbase",
            MethodName::Nullspace => "nullspace",
        }
    }
}

impl std::str::FromStr for MethodName {
    type Err = anyhow::Error;

    /// The method of a name (exactly one of [`MethodName::ALL`]'s names).
    fn from_str(s: &str) -> Result<MethodName> {
        match MethodName::ALL.into_iter().find(|m| m.name() == s) {
            Some(m) => Ok(m),
            None => {
                let names: Vec<&str> = MethodName::ALL.iter().map(|m| m.name()).collect();
                bail!("method must be one of {}, got '{s}'", names.join(", "))
            }
        }
    }
}

/// qsm's reconfiguration target by name (`ffsr plan --target`, `ffsr.plan(target=…)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum TargetName {
    /// The max-κ configuration of the pose (the paper's; default of the built-in scenarios)
    #[cfg_attr(feature = "clap", value(name = "max_kappa"))]
    MaxKappa,
    /// The cheapest reconfiguration that keeps κ ≥ κ0 + margin on the rest of the path
    /// (default of scenario files)
    Nearest,
    /// lookahead's screened choice at each trigger
    Lookahead,
}

impl TargetName {
    /// The library's target.
    pub fn target(self) -> Target {
        match self {
            TargetName::MaxKappa => Target::MaxKappa,
            TargetName::Nearest => Target::Nearest,
            TargetName::Lookahead => Target::Lookahead,
        }
    }
}

impl std::str::FromStr for TargetName {
    type Err = anyhow::Error;

    /// The target of a name ([`Target::NAMES`]).
    fn from_str(s: &str) -> Result<TargetName> {
        match s.parse::<Target>() {
            Ok(Target::MaxKappa) => Ok(TargetName::MaxKappa),
            Ok(Target::Nearest) => Ok(TargetName::Nearest),
            Ok(Target::Lookahead) => Ok(TargetName::Lookahead),
            Err(_) => bail!("target must be one of {}, got '{s}'", Target::NAMES.join(", ")),
        }
    }
}

/// An integrator by name (`--integrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum IntegratorName {
    /// Classic 4th-order Runge–Kutta
    Rk4,
    /// Explicit Euler (with --step 0.01 it reproduces the paper's printed digits)
    Euler,
}

impl IntegratorName {
    /// The name as written (`rk4`, `euler`).
    pub fn name(self) -> &'static str {
        match self {
            IntegratorName::Rk4 => "rk4",
            IntegratorName::Euler => "euler",
        }
    }

    /// The library's integrator.
    pub fn integrator(self) -> Integrator {
        match self {
            IntegratorName::Rk4 => Integrator::Rk4,
            IntegratorName::Euler => Integrator::Euler,
        }
    }
}

impl std::str::FromStr for IntegratorName {
    type Err = anyhow::Error;

    /// The integrator of a name (`rk4` or `euler`).
    fn from_str(s: &str) -> Result<IntegratorName> {
        match s {
            "rk4" => Ok(IntegratorName::Rk4),
            "euler" => Ok(IntegratorName::Euler),
            _ => bail!("integrator must be one of rk4, euler, got '{s}'"),
        }
    }
}

/// What a front end overrides in a scenario; `None` keeps the scenario's value.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PlanOverrides {
    /// The method; the scenario's parameters are kept when it names the same method, else the
    /// general values are used ([`Method::general`]: the paper's, with qsm's target
    /// `nearest`; the built-in scenarios are qsm, so a switch is never to the paper's preset).
    pub method: Option<MethodName>,
    /// qsm's reconfiguration target (an error for another method).
    pub target: Option<TargetName>,
    /// Closed-loop correction gain K, 1/s, in [0, [`MAX_FEEDBACK_GAIN`](ffsr::planner::MAX_FEEDBACK_GAIN)].
    pub feedback_gain: Option<f64>,
    /// The integrator.
    pub integrator: Option<IntegratorName>,
    /// The fixed integration step, s (within the work budget of
    /// [`step_budget`](ffsr::planner::step_budget)).
    pub step: Option<f64>,
}

impl PlanOverrides {
    /// Applies the overrides to a scenario and validates the result; messages name the CLI's
    /// flags (`--feedback-gain`, `--step`).
    pub fn apply(&self, s: &mut Scenario) -> Result<()> {
        if let Some(m) = self.method {
            let name = m.name();
            if s.method.name() != name {
                s.method = Method::general(name).expect("a known method");
            }
        }
        if let Some(t) = self.target {
            match &mut s.method {
                Method::Qsm(o) => o.target = t.target(),
                other => bail!("--target is an option of method qsm, not of '{}'", other.name()),
            }
        }
        if let Some(k) = self.feedback_gain {
            let max = ffsr::planner::MAX_FEEDBACK_GAIN;
            if !(k.is_finite() && (0.0..=max).contains(&k)) {
                bail!(
                    "--feedback-gain must be a number in [0, {max:e}] 1/s, got {}",
                    ffsr::error::show_number(k)
                );
            }
            s.options.feedback_gain = k;
        }
        if let Some(i) = self.integrator {
            s.options.integrator = i.integrator();
        }
        if let Some(h) = self.step {
            // The work budget, with the flag's name in the message.
            if let Err(ffsr::Error::InvalidParameter { message, .. }) =
                ffsr::planner::step_budget(s.path.duration(), h)
            {
                bail!("--step {message}");
            }
            s.options.step = h;
        }
        s.validate()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_read_back_and_unknown_names_list_the_choices() {
        for m in MethodName::ALL {
            assert_eq!(m.name().parse::<MethodName>().unwrap(), m);
        }
        let e = "qsn".parse::<MethodName>().unwrap_err().to_string();
        assert_eq!(
            e,
            "method must be one of none, dls, qsm, lookahead, timescale, fixedbase, nullspace, \
             got 'qsn'"
        );
        for i in [IntegratorName::Rk4, IntegratorName::Euler] {
            assert_eq!(i.name().parse::<IntegratorName>().unwrap(), i);
        }
        assert!("rk5".parse::<IntegratorName>().is_err());
    }

    #[test]
    fn overrides_change_only_what_they_name_and_check_the_gain_and_the_step() {
        let paper = Scenario::paper("qsm").unwrap();
        let mut s = paper.clone();
        PlanOverrides::default().apply(&mut s).unwrap();
        assert_eq!(s, paper);
        let o = PlanOverrides {
            method: Some(MethodName::Dls),
            feedback_gain: Some(0.0),
            integrator: Some(IntegratorName::Euler),
            step: Some(0.01),
            target: None,
        };
        o.apply(&mut s).unwrap();
        assert_eq!(s.method, Method::paper("dls").unwrap());
        assert_eq!(
            (s.options.feedback_gain, s.options.integrator, s.options.step),
            (0.0, Integrator::Euler, 0.01)
        );
        assert_eq!(s.path, paper.path);
        let gain = PlanOverrides { feedback_gain: Some(-1.0), ..Default::default() };
        let e = gain.apply(&mut paper.clone()).unwrap_err().to_string();
        assert!(e.starts_with("--feedback-gain must be a number in [0, "), "{e}");
        let step = PlanOverrides { step: Some(1e-9), ..Default::default() };
        let e = step.apply(&mut paper.clone()).unwrap_err().to_string();
        assert!(e.starts_with("--step "), "{e}");
    }

    #[test]
    fn targets_apply_to_qsm_only_and_a_switch_to_qsm_targets_by_cost() {
        for t in [TargetName::MaxKappa, TargetName::Nearest, TargetName::Lookahead] {
            assert_eq!(t.target().name().parse::<TargetName>().unwrap(), t);
        }
        let e = "closest".parse::<TargetName>().unwrap_err().to_string();
        assert_eq!(e, "target must be one of max_kappa, nearest, lookahead, got 'closest'");
        // The built-in scenario keeps the paper's max-κ target unless told otherwise.
        let mut s = Scenario::paper("qsm").unwrap();
        PlanOverrides { method: Some(MethodName::Qsm), ..Default::default() }
            .apply(&mut s)
            .unwrap();
        assert_eq!(s, Scenario::paper("qsm").unwrap());
        let near = PlanOverrides { target: Some(TargetName::Nearest), ..Default::default() };
        near.apply(&mut s).unwrap();
        let Method::Qsm(o) = s.method else { unreachable!() };
        assert_eq!(o.target, Target::Nearest);
        // A switch from another method gets the general defaults.
        let mut s = Scenario::paper("dls").unwrap();
        PlanOverrides { method: Some(MethodName::Qsm), ..Default::default() }
            .apply(&mut s)
            .unwrap();
        assert_eq!(s.method, Method::general("qsm").unwrap());
        let mut s = Scenario::paper("dls").unwrap();
        let e = near.apply(&mut s).unwrap_err().to_string();
        assert_eq!(e, "--target is an option of method qsm, not of 'dls'");
    }
}
