//! Before the loop: everything a run needs from the linear analysis, computed once from
//! the validated [`Scenario`], so that the loop itself only steps.
//!
//! - the **step limits** of the configuration and strut model
//!   ([`StepLimits`]): the scenario's `step` must not exceed the binding one,
//!   `h <= h_max (1 + RATIO_TOLERANCE)`; refused with the reader's kind of message, at
//!   the key `step` with its line, column and value as written;
//! - the **mechanism** each fractured strut of the scenario leaves
//!   ([`mechanism`], massless struts like the fault-aware controller's table): the
//!   fault metrics take its lost axis when the flight software isolates that fracture.
//!
//! Every path that runs a scenario goes through [`load`] or [`Prepared::new`]: the run
//! functions take a [`Prepared`]. The flight-software node of a software-in-the-loop run
//! reads the scenario without this step (it integrates nothing; its plant checks).

use std::path::Path;

use vip_model::StrutModel;

use crate::analysis::mechanism::{Mechanism, mechanism};
use crate::analysis::step_limits::StepLimits;
use crate::input::scenario::{RATIO_TOLERANCE, Scenario, ScenarioError, load_scenario};

/// A scenario ready to run: validated, its step checked against the dynamics, the
/// mechanisms of its fractures computed.
#[derive(Debug, Clone)]
pub struct Prepared {
    scenario: Scenario,
    step_limits: StepLimits,
    mechanisms: Vec<Mechanism>,
}

/// Reads the scenario file at `path` ([`load_scenario`]) and prepares it.
pub fn load(path: &Path) -> Result<Prepared, ScenarioError> {
    Prepared::new(load_scenario(path)?)
}

impl Prepared {
    /// Checks the step of `scenario` against the dynamics and computes the mechanisms of
    /// its fractured struts. A scenario changed in code is prepared again after the
    /// change (the limits depend on the configuration and the strut model, the
    /// mechanisms on the failures).
    pub fn new(scenario: Scenario) -> Result<Self, ScenarioError> {
        let step_limits = check_step(&scenario)?;
        let mechanisms = fracture_mechanisms(&scenario)?;
        Ok(Self { scenario, step_limits, mechanisms })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The scenario, to change it (then prepare it again).
    pub fn into_scenario(self) -> Scenario {
        self.scenario
    }

    /// The step limits of the scenario's configuration and strut model.
    pub fn step_limits(&self) -> &StepLimits {
        &self.step_limits
    }

    /// The mechanisms of the scenario's fractured struts, in failure order (a fracture
    /// the other struts hold, as on the eight-strut platform, has none).
    pub fn mechanisms(&self) -> &[Mechanism] {
        &self.mechanisms
    }
}

/// The step limits of `scn`, and its step against the binding one.
fn check_step(scn: &Scenario) -> Result<StepLimits, ScenarioError> {
    let limits = StepLimits::of(&scn.config, scn.strut_model).map_err(|e| {
        scn.invalid(
            "strut_model",
            format!("cannot compute the flexible modes of the nominal linear model of {}: {e:#}", scn.config_path.display()),
        )
    })?;
    let (binding, h_max) = limits.max_step();
    if scn.step_s > h_max * (1.0 + RATIO_TOLERANCE) {
        let others = limits
            .steps()
            .iter()
            // A limit of dynamics the configuration does not have (no contacts) is infinite.
            .filter(|(l, h)| *l != binding && h.is_finite())
            .map(|(l, h)| format!("{} {h:.6} s", l.name()))
            .collect::<Vec<_>>()
            .join(", ");
        return Err(scn.invalid(
            "step",
            format!(
                "step larger than the fastest dynamics allow: the {} limit binds, h_max = {h_max:.6} s ({}; {}); the other limits: {others}",
                binding.name(),
                binding.formula(),
                limits.detail(binding),
            ),
        ));
    }
    Ok(limits)
}

/// The mechanism of each fractured strut of `scn` that leaves one.
fn fracture_mechanisms(scn: &Scenario) -> Result<Vec<Mechanism>, ScenarioError> {
    let mut found = Vec::new();
    for (i, f) in scn.failures.iter().enumerate().filter(|(_, f)| f.kind.is_fracture()) {
        // Massless struts, as the fault-aware controller's reconfiguration table: the
        // struts' mass moves the mechanism by under 1 %.
        let m = mechanism(&scn.config, StrutModel::Massless, f.strut).map_err(|e| {
            scn.invalid(
                &format!("failures[{i}].strut"),
                format!("cannot compute the mechanism strut {} leaves when fractured: {e:#}", f.strut),
            )
        })?;
        found.extend(m);
    }
    Ok(found)
}
