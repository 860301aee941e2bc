//! Reading a scenario file into a fully resolved [`Scenario`]: the model is loaded, every
//! body and joint name is looked up, the initial configuration is solved (IK), and every
//! value is checked, so a scenario that loads can be run. One file per part of the file:
//! [`model`] (the robot), [`stepping`] (the plant's stepping and loops), [`controller`],
//! [`initial`], [`trajectory`], [`environment`] (disturbances, obstacles, sensing, plots),
//! and [`values`] (the readers they share).
mod controller;
mod environment;
mod initial;
mod model;
mod stepping;
mod trajectory;
mod values;

pub use controller::STIFFNESS_REFERENCE;
pub use environment::PLOTS;

use crate::error::ScenarioError;
use crate::tree::{self, Ctx, Node, Origin};
use ambf_algorithms::{forward_kinematics, Data};
use ambf_control::trajectory::Reference;
use ambf_control::{ControllerSpec, Loops, Safety, ToolFrame, VelocityFilter};
use ambf_model::Model;
use ambf_simulation::{
    Disturbance, LatencyCompensation, Obstacle, SimOptions, GAIN_SCALING_MARGIN,
};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The top-level keys of a scenario file.
pub const TOP_KEYS: &[&str] = &[
    "name",
    "description",
    "model",
    "gravity",
    "duration",
    "dt",
    "integrator",
    "body_damping",
    "latency_steps",
    "joint_limits",
    "initial",
    "tool",
    "controller",
    "trajectory",
    "disturbances",
    "obstacles",
    "force_sensor",
    "plots",
    "effort_limits",
    "loops",
    "closure",
    "controller_model",
    "controller_mass_scale",
    "latency_compensation",
    "velocity_filter",
];

/// A fully resolved scenario: an experiment, independent of the plant it runs on.
#[derive(Clone)]
pub struct Scenario {
    /// The scenario file.
    pub path: PathBuf,
    /// `name` (default: the file stem).
    pub name: String,
    /// `description`.
    pub description: String,
    /// The model file.
    pub model_path: PathBuf,
    /// The model (gravity override applied): the plant's.
    pub model: Arc<Model>,
    /// The controller's model: `model`, or with `controller_mass_scale` its masses and
    /// inertias scaled (a model-error experiment).
    pub controller_model: Arc<Model>,
    /// Simulated time (s).
    pub duration: f64,
    /// The built-in simulator's options (step, integrator, damping, latency, limits, loops).
    pub sim: SimOptions,
    /// What the loop does about a plant's command latency (`latency_compensation`).
    pub latency_compensation: LatencyCompensation,
    /// What the law sees of the measured joint velocities (`velocity_filter: raw |
    /// lowpass:HZ`; the loop applies it on every plant).
    pub velocity_filter: VelocityFilter,
    /// Initial joint positions and velocities (model order; loops closed when the plant
    /// closes them).
    pub q0: Vec<f64>,
    /// Initial joint velocities.
    pub qd0: Vec<f64>,
    /// The tool frame (logs, Cartesian laws, disturbances and probes by default).
    pub tool: ToolFrame,
    /// The body the tool is on, and the tool's offset in its frame.
    pub tool_body: String,
    /// The control law and its gains.
    pub controller: ControllerSpec,
    /// Whether the law is the tree's or the closed mechanism's.
    pub controller_loops: Loops,
    /// Where the controller was given (for errors found when it is built).
    pub controller_origin: Origin,
    /// The controller's safety layer (`effort_limits`).
    pub safety: Safety,
    /// The reference motion.
    pub reference: Reference,
    /// External wrenches over time windows.
    pub disturbances: Vec<Disturbance>,
    /// Disturbances applied at the tool point (their steady displacement is compared with F/K).
    pub disturbance_at_tool: Vec<bool>,
    /// Compliant obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Whether the law receives the tool's measured external wrench.
    pub force_sensor: bool,
    /// The plots to draw.
    pub plots: Vec<String>,
    /// Residual of the IK that placed the tool at `initial.tool_pose` (position m, orientation rad).
    pub ik_residual: Option<(f64, f64)>,
    /// What the loader found suspicious but not wrong (printed by `ambf-force run`).
    pub warnings: Vec<String>,
}

impl Scenario {
    /// Reads a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        Self::load_with(path, &[])
    }

    /// Reads a scenario file with overrides `(dotted.key, YAML value)` applied to the file's
    /// tree first (what `--sweep` and `--duration` do).
    pub fn load_with(
        path: &Path,
        overrides: &[(String, String)],
    ) -> Result<Scenario, ScenarioError> {
        Self::from_str_with(&read_text(path)?, path, overrides)
    }

    /// Reads a scenario from text; `path` names it and anchors the model path.
    pub fn from_str_with(
        text: &str,
        path: &Path,
        overrides: &[(String, String)],
    ) -> Result<Scenario, ScenarioError> {
        let root = parse_with_overrides(text, path, overrides)?;
        if root.get("teleoperation").is_some() {
            return Err(ScenarioError::file(
                path,
                "this is a teleoperation scenario (two robots): run it with `ambf-force run`, or \
                 load it with TeleopScenario",
            ));
        }
        read(&root, path)
    }
}

/// A scenario file's text (any kind of scenario), or an error naming the file.
pub(crate) fn read_text(path: &Path) -> Result<String, ScenarioError> {
    ambf_description::input_file::read_input_text(path)
        .map_err(|e| ScenarioError::file(path, format!("cannot read the scenario: {e}")))
}

/// `name` (default: the file stem) and `description` (default: empty) of any scenario.
pub(crate) fn read_name_description(
    top: &Ctx,
    root: &Node,
    path: &Path,
) -> Result<(String, String), ScenarioError> {
    let name = match root.get("name") {
        Some(n) => top.str(n, "name")?.to_string(),
        None => path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
    };
    let description = match root.get("description") {
        Some(n) => top.str(n, "description")?.to_string(),
        None => String::new(),
    };
    Ok((name, description))
}

/// The file's tree with the overrides `(dotted.key, YAML value)` applied.
pub(crate) fn parse_with_overrides(
    text: &str,
    path: &Path,
    overrides: &[(String, String)],
) -> Result<Node, ScenarioError> {
    let mut root = tree::parse(text, path)?;
    for (key, value) in overrides {
        let origin = format!("{key}={value}");
        let v = tree::parse_value(value, &origin).map_err(|e| ScenarioError::file(path, e))?;
        root.set_path(key, v)
            .map_err(|e| ScenarioError::file(path, format!("{origin}: {e}")))?;
    }
    Ok(root)
}

/// The file top-down: the model, how it is stepped, the tool and the controller, the
/// reference as written, the initial state (which may need the reference's start), the
/// reference resolved from it, then what the robot meets and what is measured.
pub(crate) fn read(root: &Node, path: &Path) -> Result<Scenario, ScenarioError> {
    let top = Ctx {
        file: path,
        object: "scenario",
    };
    if root.entries().is_none() {
        return Err(top.err(
            root,
            format!("a scenario must be a mapping, got {}", root.describe()),
        ));
    }
    top.map(root, "scenario", TOP_KEYS)?;
    let (name, description) = read_name_description(&top, root, path)?;
    let (model_path, model) = model::read_model(&top, root, path)?;
    let duration = top.positive(top.require(root, "duration", "scenario")?, "duration")?;
    let (sim, controller_loops, mut warnings) =
        stepping::read_stepping(&top, root, &model, duration)?;
    let latency_compensation = stepping::read_latency_compensation(&top, root, sim.dt)?;
    let velocity_filter = match root.get("velocity_filter") {
        None => VelocityFilter::Raw,
        Some(n) => {
            VelocityFilter::parse(top.str(n, "velocity_filter")?).map_err(|e| top.err(n, e))?
        }
    };
    let controller_model = match root.get("controller_mass_scale") {
        None => None,
        Some(n) => Some(model.with_mass_scale(top.positive(n, "controller_mass_scale")?)),
    };
    let tool = values::read_tool(&model, root.get("tool"), path)?;
    let (mut controller, controller_origin) =
        controller::read_controller(&model, root, path, &tool)?;
    let safety = controller::read_safety(&top, root, &model)?;

    let traj_node = root.get("trajectory");
    let traj = trajectory::read_trajectory(&model, traj_node, path)?;
    let mut data = Data::new(&model);
    let init = initial::read_initial(&top, root, &model, &mut data, &sim, &tool, &traj)?;
    let q0 = init.q0;
    if let ControllerSpec::CartesianImpedance { gains, .. } = &mut controller {
        // The null-space posture, when asked for, is the initial configuration.
        if gains.posture.is_some() {
            gains.posture = Some(q0.clone());
        }
    }
    forward_kinematics(&model, &mut data, &q0)
        .map_err(|e| top.err(root, e.to_string()).with_source(e))?;
    let x0 = data.o_m_i[tool.frame.link] * tool.frame.placement;
    let center = init.reference_point.unwrap_or_else(|| {
        let mut c = x0;
        if let Some(from) = traj.line_from() {
            c.trans -= from;
        }
        c
    });
    let reference = trajectory::resolve_trajectory(
        sim.loops.is_closed(),
        &model,
        &mut data,
        traj,
        traj_node.unwrap_or(root),
        path,
        &controller,
        tool.frame,
        &trajectory::Start {
            q0: &q0,
            x0,
            center,
        },
    )?;

    let (disturbances, disturbance_at_tool) =
        environment::read_disturbances(&top, root, &model, &tool)?;
    let obstacles = environment::read_obstacles(&top, root, &model, &tool)?;
    let force_sensor = top.bool_or(root, "force_sensor", false)?;
    let plots = environment::read_plots(&top, root)?;
    warnings.extend(controller::stiffness_warnings(
        &model,
        &mut data,
        &controller,
        &q0,
        sim.dt,
    ));
    let model = Arc::new(model);
    let mut scenario = Scenario {
        path: path.to_path_buf(),
        name,
        description,
        model_path,
        controller_model: controller_model.map_or_else(|| Arc::clone(&model), Arc::new),
        model,
        duration,
        sim,
        latency_compensation,
        velocity_filter,
        q0,
        qd0: init.qd0,
        tool: tool.frame,
        tool_body: tool.body,
        controller,
        controller_loops,
        controller_origin,
        safety,
        reference,
        disturbances,
        disturbance_at_tool,
        obstacles,
        force_sensor,
        plots,
        ik_residual: init.ik_residual,
        warnings,
    };
    if let Some(w) = scenario.latency_warning()? {
        scenario.warnings.push(w);
    }
    Ok(scenario)
}

impl Scenario {
    /// The latency margin of the scenario's law (without compensation) at its initial state,
    /// on the built-in simulator's stepping, searching up to `max_latency` steps.
    pub fn latency_margin(
        &self,
        max_latency: usize,
    ) -> Result<ambf_simulation::LatencyMargin, ScenarioError> {
        self.latency_margin_at(&self.q0, &self.qd0, 0.0, max_latency)
    }

    /// The same at the state (q, q̇) and time t: the reference frozen at t, the disturbances
    /// active at t held.
    pub fn latency_margin_at(
        &self,
        q: &[f64],
        qd: &[f64],
        t: f64,
        max_latency: usize,
    ) -> Result<ambf_simulation::LatencyMargin, ScenarioError> {
        let mut law = crate::runner::build_controller(self)?;
        let lin = self.linear_loop(law.as_mut(), q, qd, t)?;
        Ok(lin.margin(&self.model, Some(self.tool), max_latency))
    }

    /// The feedback scale of `latency_compensation: gain_scaling` for `latency` steps, at the
    /// initial state: the critical scale s_c (searched up to [`GAIN_SCALING_MARGIN`]) divided
    /// by that margin, at most 1. Returns (s, s_c); refuses a law no scale keeps stable.
    pub fn feedback_scale_for_latency(&self, latency: usize) -> Result<(f64, f64), ScenarioError> {
        let mut law = crate::runner::build_controller(self)?;
        let lin = self.linear_loop(law.as_mut(), &self.q0, &self.qd0, 0.0)?;
        let mut gravity = self.gravity_law()?;
        let glin = self.linear_loop(gravity.as_mut(), &self.q0, &self.qd0, 0.0)?;
        let critical = lin.critical_feedback_scale(&glin, latency, GAIN_SCALING_MARGIN);
        if critical <= 0.0 {
            return Err(ScenarioError::file(
                &self.path,
                format!(
                    "gain scaling: no feedback scale keeps the law stable with {latency} steps \
                     of latency (use `latency_compensation: predictor`)"
                ),
            ));
        }
        Ok(((critical / GAIN_SCALING_MARGIN).min(1.0), critical))
    }

    /// Gravity compensation on the controller's model and coordinates (the point gain
    /// scaling scales the feedback about).
    pub fn gravity_law(&self) -> Result<Box<dyn ambf_control::Controller>, ScenarioError> {
        self.build_law(
            &ControllerSpec::GravityCompensation {
                friction: None,
                ambf_solver_iterations: None,
            },
            "gain scaling's gravity compensation: ",
        )
    }

    /// `spec` on the controller's model, loop treatment and reference, behind the scenario's
    /// safety layer; an error points at the `controller` entry, its message after `what`.
    pub(crate) fn build_law(
        &self,
        spec: &ControllerSpec,
        what: &str,
    ) -> Result<Box<dyn ambf_control::Controller>, ScenarioError> {
        spec.build(
            Arc::clone(&self.controller_model),
            self.controller_loops,
            &self.reference,
            Some(&self.safety),
        )
        .map_err(|e| {
            ScenarioError::at(
                &self.path,
                &self.controller_origin,
                "controller",
                format!("{what}{e}"),
            )
            .with_source(e)
        })
    }

    fn linear_loop(
        &self,
        law: &mut dyn ambf_control::Controller,
        q: &[f64],
        qd: &[f64],
        t: f64,
    ) -> Result<ambf_simulation::LinearLoop, ScenarioError> {
        ambf_simulation::linearise(law, &self.model, self.sim, &self.disturbances, q, qd, t)
            .map_err(|e| {
                ScenarioError::file(&self.path, format!("the latency analysis: {e}")).with_source(e)
            })
    }

    /// The warning for a configured latency the uncompensated law does not survive.
    fn latency_warning(&self) -> Result<Option<String>, ScenarioError> {
        let l = self.sim.latency_steps;
        if l == 0 || self.latency_compensation != LatencyCompensation::Off {
            return Ok(None);
        }
        let margin = self.latency_margin(l)?;
        Ok((!margin.is_stable(l)).then(|| {
            format!(
                "latency_steps: {l} is beyond the law's latency margin without compensation: \
                 {margin} (remove `latency_compensation: off`, or lower the gains)"
            )
        }))
    }
}
