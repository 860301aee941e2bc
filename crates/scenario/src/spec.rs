//! Reading a scenario file into a fully resolved [`Scenario`]: the model is loaded, every
//! body and joint name is looked up, the initial configuration is solved (IK), and every
//! value is checked, so a scenario that loads can be run.
use crate::error::ScenarioError;
use crate::tree::{self, nearest, Ctx, Node, Origin};
use ambf_algorithms::{forward_kinematics, solve_closure, Data, LoopData};
use ambf_control::trajectory::{
    CartesianHold, CartesianLine, CartesianTrajectory, JointHold, JointQuintic, JointTrajectory,
    MinimumJerk,
};
use ambf_control::{
    solve_ik, solve_ik_closed, CartesianImpedanceGains, Friction, IkMode, IkOptions, TaskMode,
    ToolFrame,
};
use ambf_description::{InertiaMode, LoadOptions};
use ambf_model::Model;
use ambf_simulation::{Disturbance, Integrator, LoopMode, Obstacle, SimOptions};
use ambf_spatial::{rpy_to_matrix, Force, Se3, Vec3, Vec6};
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
];

/// The controller types and their keys.
pub const CONTROLLERS: &[&str] = &[
    "gravity_compensation",
    "joint_pd",
    "joint_impedance",
    "computed_torque",
    "cartesian_impedance",
];

/// Plot kinds.
pub const PLOTS: &[&str] = &["position", "velocity", "efforts", "force", "joints"];

/// Default reference stiffness of `stiffness_scale` (N/m for x, y, z; N·m/rad for rx, ry, rz).
pub const STIFFNESS_REFERENCE: [f64; 6] = [1000.0, 1000.0, 1000.0, 50.0, 50.0, 50.0];

const AXES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// How the model's kinematic loops are simulated and controlled (keys `loops` and
/// `controller_model`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Loops {
    /// `loops: cut` (default): the spanning tree — the loops' closing joints cut, every tree
    /// joint simulated and driven (the passive ones as if actuated).
    #[default]
    Cut,
    /// `loops: closed`: the closed mechanism (the simulator's `LoopMode::Exact`) under the closed-loop
    /// laws, which drive the actuated joints only (actuated coordinates, Featherstone §8).
    Closed,
    /// `loops: closed` with `controller_model: serial`: the closed mechanism under the serial
    /// (loops cut) law, its efforts on the passive joints dropped — the real arm has no motors
    /// there. The poster's setup: a law computed on the serial model, applied to the real arm.
    SerialOnClosed,
}

impl Loops {
    /// The plant is the closed mechanism.
    pub fn closed_plant(self) -> bool {
        self != Loops::Cut
    }
}

/// A resolved controller.
#[derive(Clone, Debug)]
pub enum ControllerSpec {
    GravityCompensation {
        friction: Option<Friction>,
    },
    JointPd {
        kp: Vec<f64>,
        kd: Vec<f64>,
    },
    JointImpedance {
        stiffness: Vec<f64>,
        damping: Vec<f64>,
    },
    ComputedTorque {
        kp: Vec<f64>,
        kd: Vec<f64>,
    },
    CartesianImpedance {
        gains: Box<CartesianImpedanceGains>,
        mode: TaskMode,
    },
}

impl ControllerSpec {
    pub fn is_cartesian(&self) -> bool {
        matches!(self, ControllerSpec::CartesianImpedance { .. })
    }
    pub fn type_name(&self) -> &'static str {
        match self {
            ControllerSpec::GravityCompensation { .. } => "gravity_compensation",
            ControllerSpec::JointPd { .. } => "joint_pd",
            ControllerSpec::JointImpedance { .. } => "joint_impedance",
            ControllerSpec::ComputedTorque { .. } => "computed_torque",
            ControllerSpec::CartesianImpedance { .. } => "cartesian_impedance",
        }
    }
}

/// A resolved reference motion: joint space for the joint controllers, Cartesian (tool frame)
/// for Cartesian impedance.
#[derive(Clone, Debug)]
pub enum Reference {
    JointHold(JointHold),
    JointQuintic(JointQuintic),
    CartesianHold(CartesianHold),
    Line(CartesianLine),
    MinimumJerk(MinimumJerk),
}

impl Reference {
    pub fn joint(&self) -> Option<Box<dyn JointTrajectory>> {
        match self {
            Reference::JointHold(t) => Some(Box::new(t.clone())),
            Reference::JointQuintic(t) => Some(Box::new(t.clone())),
            _ => None,
        }
    }
    pub fn cartesian(&self) -> Option<Box<dyn CartesianTrajectory>> {
        match self {
            Reference::CartesianHold(t) => Some(Box::new(*t)),
            Reference::Line(t) => Some(Box::new(*t)),
            Reference::MinimumJerk(t) => Some(Box::new(*t)),
            _ => None,
        }
    }
    /// Time after which the reference holds still.
    pub fn end_time(&self) -> f64 {
        match self {
            Reference::JointHold(t) => t.end_time(),
            Reference::JointQuintic(t) => t.end_time(),
            Reference::CartesianHold(t) => t.end_time(),
            Reference::Line(t) => t.end_time(),
            Reference::MinimumJerk(t) => t.end_time(),
        }
    }
    pub fn is_hold(&self) -> bool {
        matches!(self, Reference::JointHold(_) | Reference::CartesianHold(_))
    }
}

/// A fully resolved scenario.
#[derive(Clone)]
pub struct Scenario {
    pub path: PathBuf,
    pub name: String,
    pub description: String,
    pub model_path: PathBuf,
    pub model: Arc<Model>,
    pub duration: f64,
    pub sim: SimOptions,
    pub q0: Vec<f64>,
    pub qd0: Vec<f64>,
    pub tool: ToolFrame,
    pub tool_body: String,
    pub controller: ControllerSpec,
    /// Where the controller was given (for errors found when it is built).
    pub controller_origin: Origin,
    pub reference: Reference,
    pub disturbances: Vec<Disturbance>,
    /// Disturbances applied at the tool point (their steady displacement is compared with F/K).
    pub disturbance_at_tool: Vec<bool>,
    pub obstacles: Vec<Obstacle>,
    pub force_sensor: bool,
    pub plots: Vec<String>,
    pub effort_limits: Vec<f64>,
    /// Residual of the IK that placed the tool at `initial.tool_pose` (position m, orientation rad).
    pub ik_residual: Option<(f64, f64)>,
    pub loops: Loops,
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
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::file(path, format!("cannot read the scenario: {e}")))?;
        Self::from_str_with(&text, path, overrides)
    }

    /// Reads a scenario from text; `path` names it and anchors the model path.
    pub fn from_str_with(
        text: &str,
        path: &Path,
        overrides: &[(String, String)],
    ) -> Result<Scenario, ScenarioError> {
        let mut root = tree::parse(text, path)?;
        for (key, value) in overrides {
            let origin = format!("{key}={value}");
            let v = tree::parse_value(value, &origin).map_err(|e| ScenarioError::file(path, e))?;
            root.set_path(key, v)
                .map_err(|e| ScenarioError::file(path, format!("{origin}: {e}")))?;
        }
        read(&root, path)
    }
}

fn read(root: &Node, path: &Path) -> Result<Scenario, ScenarioError> {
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

    // The model.
    let model_node = top.require(root, "model", "scenario")?;
    let rel = top.str(model_node, "model")?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let model_path = dir.join(rel);
    let gravity = root
        .get("gravity")
        .map(|g| top.vec3(g, "gravity"))
        .transpose()?;
    if !model_path.exists() {
        return Err(top.err(
            model_node,
            format!("the model file {} does not exist", model_path.display()),
        ));
    }
    let is_urdf = model_path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
    let loaded = if is_urdf {
        Model::from_urdf(&model_path, &ambf_model::UrdfOptions { gravity })
    } else {
        Model::from_adf(
            &model_path,
            &LoadOptions {
                inertia: InertiaMode::Ambf,
                gravity,
            },
        )
    };
    let model = loaded.map_err(|e| top.err(model_node, format!("cannot load the model: {e}")))?;
    let model = Arc::new(model);
    let n = model.nv;

    // Simulation options.
    let duration = top.positive(top.require(root, "duration", "scenario")?, "duration")?;
    let mut sim = SimOptions::default();
    if let Some(d) = root.get("dt") {
        sim.dt = top.positive(d, "dt")?;
        if sim.dt > 0.1 {
            return Err(top.err(
                d,
                format!("`dt` = {} s is too large (at most 0.1 s)", sim.dt),
            ));
        }
    }
    if duration / sim.dt > 5e7 {
        return Err(top.err(root, "`duration / dt` is more than 50 million steps"));
    }
    if let Some(i) = root.get("integrator") {
        sim.integrator = match top.choice(i, "integrator", &["semi_implicit_euler", "rk4"])? {
            "rk4" => Integrator::Rk4,
            _ => Integrator::SemiImplicitEuler,
        };
    }
    let loops = read_loops(&top, root, &model)?;
    // A closed plant: the simulator's exact loop mode (coordinate partitioning), with the
    // same stepping options as the tree (body damping, latency, limits on the actuated joints),
    // or with `closure: soft` AMBF's soft closure (Baumgarte ERP 0.1, p2p CFM 0.1).
    let closed = loops.closed_plant();
    let soft = match root.get("closure") {
        None => false,
        Some(n) => {
            let soft = top.choice(n, "closure", &["exact", "soft"])? == "soft";
            if !closed {
                return Err(top.err(n, "`closure` selects how `loops: closed` closes the loops: it needs `loops: closed`"));
            }
            soft
        }
    };
    sim.loops = match (closed, soft) {
        (false, _) => LoopMode::Cut,
        (true, false) => LoopMode::Exact,
        (true, true) => LoopMode::Soft(ambf_simulation::SoftClosure::default()),
    };
    sim.body_damping = top.bool_or(root, "body_damping", true)?;
    if let Some(l) = root.get("latency_steps") {
        sim.latency_steps = top.usize(l, "latency_steps")?;
    }
    sim.joint_limits = top.bool_or(root, "joint_limits", true)?;

    // The tool.
    let (tool, tool_body, tool_offset) = read_tool(&model, root.get("tool"), path)?;

    // The controller.
    let (controller, controller_origin) = read_controller(&model, root, path)?;

    // Initial state (IK may need the trajectory's start offset).
    let traj_node = root.get("trajectory");
    let traj = read_trajectory_raw(&model, traj_node, path)?;
    let mut data = Data::new(&model);
    let ictx = top.with("initial");
    let mut q0 = model.neutral();
    let mut qd0 = vec![0.0; n];
    let mut ik_residual = None;
    let mut reference_point: Option<Se3> = None;
    if let Some(init) = root.get("initial") {
        ictx.map(init, "initial", &["q", "qd", "tool_pose"])?;
        if let Some(q) = init.get("q") {
            joint_values(&ictx, q, "initial.q", &model, &mut q0)?;
        }
        if let Some(qd) = init.get("qd") {
            joint_values(&ictx, qd, "initial.qd", &model, &mut qd0)?;
        }
        if let Some(tp) = init.get("tool_pose") {
            let (pose, has_orientation) = read_pose(&ictx, tp, "initial.tool_pose")?;
            // Orientation not given: the one at the seed q.
            let mut target = pose;
            if !has_orientation {
                forward_kinematics(&model, &mut data, &q0)
                    .map_err(|e| ictx.err(tp, e.to_string()))?;
                target.rot = (data.o_m_i[tool.link] * tool.placement).rot;
            }
            reference_point = Some(target);
            let mut start = target;
            if let RawTrajectory::Line { from, .. } = &traj {
                start.trans += from;
            }
            let mode = if has_orientation {
                IkMode::Pose
            } else {
                IkMode::Position
            };
            let r = ik(&model, &mut data, closed, tool, &start, mode, &q0)
                .map_err(|e| ictx.err(tp, e))?;
            if !r.converged {
                return Err(ictx.err(
                    tp,
                    format!(
                        "the tool pose is not reachable from the seed `initial.q`: IK stopped \
                         {:.3e} m / {:.3e} rad away (tool origin target {:?})",
                        r.position_error,
                        r.orientation_error,
                        start.trans.as_slice()
                    ),
                ));
            }
            ik_residual = Some((r.position_error, r.orientation_error));
            q0 = r.q;
        }
    }
    if closed {
        // The passive coordinates follow from the actuated ones.
        let mut ld = LoopData::new(&model);
        solve_closure(&model, &mut data, &mut ld, &mut q0, 1e-12, 50).map_err(|e| {
            ictx.err(
                root.get("initial").unwrap_or(root),
                format!("the loops do not close at the initial configuration: {e}"),
            )
        })?;
    }
    for k in 0..n {
        if q0[k] < model.lower[k] - 1e-12 || q0[k] > model.upper[k] + 1e-12 {
            return Err(ictx.err(
                root.get("initial").unwrap_or(root),
                format!(
                    "the initial position of joint `{}` = {} is outside its limits [{}, {}]",
                    model.joints[k + 1].name,
                    q0[k],
                    model.lower[k],
                    model.upper[k]
                ),
            ));
        }
    }
    forward_kinematics(&model, &mut data, &q0).map_err(|e| top.err(root, e.to_string()))?;
    let x0 = data.o_m_i[tool.link] * tool.placement;
    let reference_point = reference_point.unwrap_or_else(|| {
        let mut c = x0;
        if let RawTrajectory::Line { from, .. } = &traj {
            c.trans -= from;
        }
        c
    });
    let reference = resolve_trajectory(
        closed,
        &model,
        &mut data,
        traj,
        traj_node.unwrap_or(root),
        path,
        &controller,
        tool,
        &q0,
        &x0,
        &reference_point,
    )?;

    // Disturbances and obstacles.
    let mut disturbances = Vec::new();
    let mut disturbance_at_tool = Vec::new();
    if let Some(ds) = root.get("disturbances") {
        for (k, d) in top.seq(ds, "disturbances")?.iter().enumerate() {
            let obj = format!("disturbances[{k}]");
            let c = top.with(&obj);
            c.map(
                d,
                &obj,
                &["body", "point", "force", "torque", "start", "end"],
            )?;
            let (link, point, at_tool) =
                body_point(&c, &model, d, &tool, &tool_body, &tool_offset)?;
            let force = d.get("force").map(|f| c.vec3(f, "force")).transpose()?;
            let torque = d.get("torque").map(|f| c.vec3(f, "torque")).transpose()?;
            if force.is_none() && torque.is_none() {
                return Err(c.err(d, "a disturbance needs a `force` and/or a `torque`"));
            }
            let start = c.f64_or(d, "start", 0.0)?;
            let end = c.f64_or(d, "end", f64::INFINITY)?;
            if end <= start {
                return Err(c.err(d, format!("`end` ({end}) must be after `start` ({start})")));
            }
            disturbances.push(Disturbance {
                link,
                point,
                wrench: Force::new(force.unwrap_or_default(), torque.unwrap_or_default()),
                t_start: start,
                t_end: end,
            });
            disturbance_at_tool.push(at_tool && torque.is_none());
        }
    }
    let mut obstacles = Vec::new();
    if let Some(os) = root.get("obstacles") {
        for (k, o) in top.seq(os, "obstacles")?.iter().enumerate() {
            let obj = format!("obstacles[{k}]");
            obstacles.push(read_obstacle(
                &top.with(&obj),
                &obj,
                &model,
                o,
                &tool,
                &tool_body,
                &tool_offset,
            )?);
        }
    }
    let force_sensor = top.bool_or(root, "force_sensor", false)?;
    let plots = match root.get("plots") {
        None => PLOTS.iter().map(|s| s.to_string()).collect(),
        Some(p) => match &p.value {
            tree::Value::Str(s) if s == "all" => PLOTS.iter().map(|s| s.to_string()).collect(),
            tree::Value::Str(s) if s == "none" => Vec::new(),
            _ => top
                .seq(p, "plots")?
                .iter()
                .map(|i| top.choice(i, "plots", PLOTS).map(str::to_string))
                .collect::<Result<_, _>>()?,
        },
    };
    let mut effort_limits = vec![f64::INFINITY; n];
    if let Some(e) = root.get("effort_limits") {
        let g = joint_gains(
            &top.with("effort_limits"),
            e,
            "effort_limits",
            &model,
            Some(f64::INFINITY),
        )?;
        if let Some(k) = g.iter().position(|x| *x == 0.0) {
            return Err(top.err(
                e,
                format!("the effort limit of `{}` is zero", model.joints[k + 1].name),
            ));
        }
        effort_limits = g;
    }

    let warnings = stiffness_warnings(&model, &mut data, &controller, tool, &q0, sim.dt);
    Ok(Scenario {
        path: path.to_path_buf(),
        name,
        description,
        model_path,
        model,
        duration,
        sim,
        q0,
        qd0,
        tool,
        tool_body,
        controller,
        controller_origin,
        reference,
        disturbances,
        disturbance_at_tool,
        obstacles,
        force_sensor,
        plots,
        effort_limits,
        ik_residual,
        loops,
        warnings,
    })
}

/// A Cartesian impedance whose target dynamics are too fast for the step: the fastest mode
/// of `M_d ë + K e = 0` at q0, `ω_max² = λ_max(K^½ M_d⁻¹ K^½)` with M_d = Λ (the tree's, at
/// q0) unless `inertia` is given; an explicit 1-step-latency loop loses stability near
/// `ω·dt ≈ 1`, so `ω_max·dt > 0.5` is reported.
fn stiffness_warnings(
    model: &Model,
    data: &mut Data,
    controller: &ControllerSpec,
    tool: ToolFrame,
    q0: &[f64],
    dt: f64,
) -> Vec<String> {
    let ControllerSpec::CartesianImpedance { gains, mode } = controller else {
        return Vec::new();
    };
    if ambf_algorithms::task_space_inertia(
        model,
        data,
        q0,
        tool.link,
        &tool.placement,
        ambf_algorithms::ReferenceFrame::LocalWorldAligned,
        gains.singularity_damping,
    )
    .is_err()
    {
        return Vec::new();
    }
    let axes = if *mode == TaskMode::Position { 3 } else { 6 };
    let m_inv = match gains.inertia {
        Some(md) => {
            ambf_spatial::Mat6::from_diagonal(&md.map(|m| if m > 0.0 { 1.0 / m } else { 0.0 }))
        }
        None => data.lambda_inv,
    };
    let k = gains.stiffness.map(|x| x.max(0.0).sqrt());
    let s = nalgebra::DMatrix::from_fn(axes, axes, |i, j| k[i] * m_inv[(i, j)] * k[j]);
    let Some(top) = s
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .reduce(f64::max)
    else {
        return Vec::new();
    };
    let w = top.max(0.0).sqrt();
    if w * dt > 0.5 {
        vec![format!(
            "cartesian_impedance: the stiffest mode of the target dynamics at the initial pose has \
             ω_n·dt = {:.2} (ω_n = {w:.0} rad/s, dt = {dt} s); a sampled loop is unstable near 1 \
             (lower the stiffness, set `inertia`, or use `mode: position`)",
            w * dt
        )]
    } else {
        Vec::new()
    }
}

/// `loops: cut | closed` and `controller_model: full | serial`.
fn read_loops(top: &Ctx, root: &Node, model: &Model) -> Result<Loops, ScenarioError> {
    let closed = match root.get("loops") {
        None => false,
        Some(n) => {
            let closed = top.choice(n, "loops", &["cut", "closed"])? == "closed";
            if closed && model.loops.is_empty() {
                return Err(top.err(
                    n,
                    "`loops: closed`: the model has no loop closures (use the default `cut`)",
                ));
            }
            closed
        }
    };
    let serial = match root.get("controller_model") {
        None => false,
        Some(n) => {
            let serial = top.choice(n, "controller_model", &["full", "serial"])? == "serial";
            if serial && !closed {
                return Err(top.err(
                    n,
                    "`controller_model: serial` applies the serial (loops cut) law to the closed \
                     mechanism: it needs `loops: closed`",
                ));
            }
            serial
        }
    };
    Ok(match (closed, serial) {
        (false, _) => Loops::Cut,
        (true, false) => Loops::Closed,
        (true, true) => Loops::SerialOnClosed,
    })
}

/// IK from `seed` with the seed as null-space posture, then without it if that fails; with
/// `closed`, on the closed mechanism (actuated coordinates, loops closed at every trial).
fn ik(
    model: &Model,
    data: &mut Data,
    closed: bool,
    tool: ToolFrame,
    target: &Se3,
    mode: IkMode,
    seed: &[f64],
) -> Result<ambf_control::IkResult, String> {
    let mut loops = closed.then(|| LoopData::new(model));
    let mut solve = |data: &mut Data, q0: &[f64], opts: &IkOptions| match &mut loops {
        Some(ld) => solve_ik_closed(model, data, ld, tool, target, mode, q0, opts),
        None => solve_ik(model, data, tool, target, mode, q0, opts),
    };
    let opts = IkOptions {
        posture: Some(seed.to_vec()),
        max_iterations: 2000,
        ..IkOptions::default()
    };
    let r = solve(data, seed, &opts)?;
    if r.converged {
        return Ok(r);
    }
    // Without the posture term the solver is free to use the whole null space.
    let opts = IkOptions {
        max_iterations: 2000,
        ..IkOptions::default()
    };
    solve(data, &r.q, &opts)
}

fn body_names(model: &Model) -> impl Iterator<Item = &str> {
    model.bodies.iter().map(|b| b.name.as_str())
}

/// A body of the model by name; errors suggest the nearest name.
fn find_body(c: &Ctx, model: &Model, n: &Node, what: &str) -> Result<usize, ScenarioError> {
    let name = c.str(n, what)?;
    let Some(i) = model.body_index(name) else {
        let hint = nearest(name, body_names(model))
            .map(|s| format!(" (did you mean `{s}`?)"))
            .unwrap_or_default();
        return Err(c.err(
            n,
            format!(
                "unknown body `{name}`{hint}; the model's bodies are: {}",
                body_names(model).collect::<Vec<_>>().join(", ")
            ),
        ));
    };
    if model.bodies[i].link == 0 {
        return Err(c.err(
            n,
            format!("body `{name}` is fixed to the world (it does not move with any joint)"),
        ));
    }
    Ok(i)
}

fn read_tool(
    model: &Model,
    node: Option<&Node>,
    path: &Path,
) -> Result<(ToolFrame, String, Vec3), ScenarioError> {
    let c = Ctx {
        file: path,
        object: "tool",
    };
    let (body, offset) = match node {
        None => {
            // The last link's body (the one the joint of link nv moves).
            let link = model.nv;
            let b = model
                .bodies
                .iter()
                .position(|b| b.link == link && b.name == model.link_names[link])
                .or_else(|| model.bodies.iter().position(|b| b.link == link))
                .unwrap_or(0);
            (b, Vec3::zeros())
        }
        Some(t) => {
            c.map(t, "tool", &["body", "offset"])?;
            let b = find_body(&c, model, c.require(t, "body", "tool")?, "tool.body")?;
            let off = t
                .get("offset")
                .map(|o| c.vec3(o, "tool.offset"))
                .transpose()?;
            (b, off.unwrap_or_default())
        }
    };
    let b = &model.bodies[body];
    Ok((
        ToolFrame {
            link: b.link,
            placement: b.body_placement * Se3::from_translation(offset),
        },
        b.name.clone(),
        offset,
    ))
}

/// `body` + `point` (body frame) of a disturbance or probe; both default to the tool point.
/// Returns (link, point in link coordinates, at the tool point).
fn body_point(
    c: &Ctx,
    model: &Model,
    n: &Node,
    tool: &ToolFrame,
    tool_body: &str,
    tool_offset: &Vec3,
) -> Result<(usize, Vec3, bool), ScenarioError> {
    let point = n.get("point").map(|p| c.vec3(p, "point")).transpose()?;
    match n.get("body") {
        None => match point {
            None => Ok((tool.link, tool.placement.trans, true)),
            Some(p) => {
                let b = &model.bodies[model.body_index(tool_body).unwrap_or(0)];
                Ok((b.link, b.body_placement.act_point(&p), p == *tool_offset))
            }
        },
        Some(bn) => {
            let bi = find_body(c, model, bn, "body")?;
            let b = &model.bodies[bi];
            let p = point.unwrap_or_default();
            let at_tool = b.name == tool_body && p == *tool_offset;
            Ok((b.link, b.body_placement.act_point(&p), at_tool))
        }
    }
}

/// A mapping from joint name to value (absent joints keep `out`'s value) or a list of nv.
fn joint_values(
    c: &Ctx,
    n: &Node,
    what: &str,
    model: &Model,
    out: &mut [f64],
) -> Result<(), ScenarioError> {
    if let Some(entries) = n.entries() {
        for (name, origin, v) in entries {
            let k = joint_index(c, model, name, origin)?;
            out[k] = c.f64(v, &format!("{what}.{name}"))?;
        }
        return Ok(());
    }
    if let tree::Value::Seq(items) = &n.value {
        if items.len() != model.nv {
            return Err(c.err(
                n,
                format!(
                    "`{what}` has {} values, the model has {} joints ({})",
                    items.len(),
                    model.nv,
                    model.joint_names().collect::<Vec<_>>().join(", ")
                ),
            ));
        }
        for (k, v) in items.iter().enumerate() {
            out[k] = c.f64(v, &format!("{what}[{k}]"))?;
        }
        return Ok(());
    }
    Err(c.err(
        n,
        format!(
            "`{what}` must be a mapping from joint name to value or a list, got {}",
            n.describe()
        ),
    ))
}

fn joint_index(
    c: &Ctx,
    model: &Model,
    name: &str,
    origin: &Origin,
) -> Result<usize, ScenarioError> {
    model.joint_index(name).ok_or_else(|| {
        let hint = nearest(name, model.joint_names())
            .map(|s| format!(" (did you mean `{s}`?)"))
            .unwrap_or_default();
        c.err_at(
            origin,
            format!(
                "unknown joint `{name}`{hint}; the model's joints are: {}",
                model.joint_names().collect::<Vec<_>>().join(", ")
            ),
        )
    })
}

/// Per-joint non-negative gains: a scalar for all, a list of nv, or a mapping name → value
/// (with an optional `default` for the joints not named; without it every joint is needed
/// unless `missing` gives their value).
fn joint_gains(
    c: &Ctx,
    n: &Node,
    what: &str,
    model: &Model,
    missing: Option<f64>,
) -> Result<Vec<f64>, ScenarioError> {
    let nv = model.nv;
    let check = |v: f64, node: &Node, name: &str| -> Result<f64, ScenarioError> {
        if v < 0.0 {
            Err(c.err(
                node,
                format!("`{what}` of `{name}` must not be negative, got {v}"),
            ))
        } else {
            Ok(v)
        }
    };
    if n.as_number().is_some() {
        let v = c.f64(n, what)?;
        return Ok(vec![check(v, n, "every joint")?; nv]);
    }
    if let tree::Value::Str(s) = &n.value {
        if s == "inf" || s == ".inf" {
            return Ok(vec![f64::INFINITY; nv]);
        }
    }
    if let tree::Value::Seq(items) = &n.value {
        if items.len() != nv {
            return Err(c.err(
                n,
                format!(
                    "`{what}` has {} gains, the model has {nv} joints ({}); give one per joint, \
                     a mapping by joint name or a single number",
                    items.len(),
                    model.joint_names().collect::<Vec<_>>().join(", ")
                ),
            ));
        }
        return items
            .iter()
            .enumerate()
            .map(|(k, v)| check(c.f64(v, what)?, v, &model.joints[k + 1].name))
            .collect();
    }
    let Some(entries) = n.entries() else {
        return Err(c.err(
            n,
            format!(
                "`{what}` must be a number, a list of {nv} or a mapping by joint name, got {}",
                n.describe()
            ),
        ));
    };
    let mut out = vec![f64::NAN; nv];
    let mut default = missing;
    for (name, origin, v) in entries {
        if name == "default" {
            default = Some(check(c.f64(v, what)?, v, "default")?);
            continue;
        }
        let k = joint_index(c, model, name, origin)?;
        out[k] = check(c.f64(v, &format!("{what}.{name}"))?, v, name)?;
    }
    for k in 0..nv {
        if out[k].is_nan() {
            match default {
                Some(d) => out[k] = d,
                None => {
                    return Err(c.err(
                        n,
                        format!(
                            "`{what}` gives no value for joint `{}` (name every joint or add \
                             `default: VALUE`)",
                            model.joints[k + 1].name
                        ),
                    ))
                }
            }
        }
    }
    Ok(out)
}

/// Six per-axis non-negative values: a number for all six, a list of six, or a mapping with
/// keys x, y, z, rx, ry, rz, translational, rotational; axes not given keep `default`.
fn axis6(c: &Ctx, n: &Node, what: &str, default: Vec6) -> Result<Vec6, ScenarioError> {
    let mut out = default;
    if n.as_number().is_some() {
        let v = c.nonneg(n, what)?;
        return Ok(Vec6::repeat(v));
    }
    if let tree::Value::Seq(_) = &n.value {
        let v = c.numbers(n, what, 6)?;
        for (k, x) in v.iter().enumerate() {
            if *x < 0.0 {
                return Err(c.err(
                    n,
                    format!("`{what}.{}` must not be negative, got {x}", AXES[k]),
                ));
            }
            out[k] = *x;
        }
        return Ok(out);
    }
    let mut keys: Vec<&str> = AXES.to_vec();
    keys.extend(["translational", "rotational"]);
    let entries = c.map(n, what, &keys)?;
    for (k, _, v) in entries {
        let x = c.nonneg(v, &format!("{what}.{k}"))?;
        match k.as_str() {
            "translational" => out.fixed_rows_mut::<3>(0).fill(x),
            "rotational" => out.fixed_rows_mut::<3>(3).fill(x),
            _ => {}
        }
    }
    for (k, _, v) in entries {
        if let Some(i) = AXES.iter().position(|a| a == k) {
            out[i] = c.nonneg(v, &format!("{what}.{k}"))?;
        }
    }
    Ok(out)
}

fn read_controller(
    model: &Model,
    root: &Node,
    path: &Path,
) -> Result<(ControllerSpec, Origin), ScenarioError> {
    let c = Ctx {
        file: path,
        object: "controller",
    };
    let top = c.with("scenario");
    let node = top.require(root, "controller", "scenario")?;
    if node.entries().is_none() {
        return Err(c.err(
            node,
            format!("`controller` must be a mapping, got {}", node.describe()),
        ));
    }
    let ty = c.choice(
        c.require(node, "type", "controller")?,
        "controller.type",
        CONTROLLERS,
    )?;
    let obj = format!("controller ({ty})");
    let c = c.with(&obj);
    let scale = || -> Result<f64, ScenarioError> {
        node.get("stiffness_scale")
            .map_or(Ok(1.0), |s| c.nonneg(s, "stiffness_scale"))
    };
    let spec = match ty {
        "gravity_compensation" => {
            c.map(node, "controller", &["type", "friction"])?;
            let friction = match node.get("friction") {
                None => None,
                Some(f) => {
                    c.map(f, "controller.friction", &["viscous", "coulomb", "epsilon"])?;
                    let zero = |k: &str| -> Result<Vec<f64>, ScenarioError> {
                        f.get(k).map_or(Ok(vec![0.0; model.nv]), |v| {
                            joint_gains(&c, v, &format!("friction.{k}"), model, None)
                        })
                    };
                    let epsilon = f
                        .get("epsilon")
                        .map_or(Ok(0.01), |e| c.positive(e, "friction.epsilon"))?;
                    Some(Friction {
                        viscous: zero("viscous")?,
                        coulomb: zero("coulomb")?,
                        epsilon,
                    })
                }
            };
            ControllerSpec::GravityCompensation { friction }
        }
        "joint_pd" | "computed_torque" => {
            c.map(node, "controller", &["type", "kp", "kd", "stiffness_scale"])?;
            let s = scale()?;
            let kp = joint_gains(&c, c.require(node, "kp", "controller")?, "kp", model, None)?;
            let kd = joint_gains(&c, c.require(node, "kd", "controller")?, "kd", model, None)?;
            let kp = kp.iter().map(|k| k * s).collect();
            if ty == "joint_pd" {
                ControllerSpec::JointPd { kp, kd }
            } else {
                ControllerSpec::ComputedTorque { kp, kd }
            }
        }
        "joint_impedance" => {
            c.map(
                node,
                "controller",
                &["type", "stiffness", "damping", "stiffness_scale"],
            )?;
            let s = scale()?;
            let k = joint_gains(
                &c,
                c.require(node, "stiffness", "controller")?,
                "stiffness",
                model,
                None,
            )?;
            let d = joint_gains(
                &c,
                c.require(node, "damping", "controller")?,
                "damping",
                model,
                None,
            )?;
            ControllerSpec::JointImpedance {
                stiffness: k.iter().map(|x| x * s).collect(),
                damping: d,
            }
        }
        _ => {
            c.map(
                node,
                "controller",
                &[
                    "type",
                    "mode",
                    "stiffness",
                    "stiffness_reference",
                    "stiffness_scale",
                    "damping",
                    "damping_ratio",
                    "inertia",
                    "compensate_coriolis",
                    "singularity_damping",
                    "posture_stiffness",
                    "posture_damping",
                ],
            )?;
            let mode = match node.get("mode") {
                None => TaskMode::Pose,
                Some(m) => match c.choice(m, "controller.mode", &["pose", "position"])? {
                    "position" => TaskMode::Position,
                    _ => TaskMode::Pose,
                },
            };
            let reference = Vec6::from_row_slice(&STIFFNESS_REFERENCE);
            let base = match (node.get("stiffness"), node.get("stiffness_reference")) {
                (Some(_), Some(r)) => {
                    return Err(c.err(
                        r,
                        "give either `stiffness` or `stiffness_reference` (scaled by \
                         `stiffness_scale`), not both",
                    ))
                }
                (Some(k), None) => axis6(&c, k, "stiffness", reference)?,
                (None, Some(r)) => axis6(&c, r, "stiffness_reference", reference)?,
                (None, None) => reference,
            };
            let s = match node.get("stiffness_scale") {
                None => Vec6::repeat(1.0),
                Some(s) => axis6(&c, s, "stiffness_scale", Vec6::repeat(1.0))?,
            };
            let mut gains = CartesianImpedanceGains::new(model, base.component_mul(&s));
            if let Some(d) = node.get("damping") {
                gains.damping = Some(axis6(&c, d, "damping", Vec6::zeros())?);
            }
            if let Some(z) = node.get("damping_ratio") {
                gains.damping_ratio = c.nonneg(z, "damping_ratio")?;
            }
            if let Some(m) = node.get("inertia") {
                let m6 = axis6(&c, m, "inertia", Vec6::repeat(f64::NAN))?;
                if let Some(k) = m6.iter().position(|x| !x.is_finite() || *x <= 0.0) {
                    return Err(c.err(
                        m,
                        format!(
                            "`inertia.{}` must be given and positive (kg or kg·m²)",
                            AXES[k]
                        ),
                    ));
                }
                gains.inertia = Some(m6);
            }
            gains.compensate_coriolis = c.bool_or(node, "compensate_coriolis", true)?;
            if let Some(mu) = node.get("singularity_damping") {
                gains.singularity_damping = c.nonneg(mu, "singularity_damping")?;
            }
            if let Some(k) = node.get("posture_stiffness") {
                gains.posture_stiffness = joint_gains(&c, k, "posture_stiffness", model, None)?;
                gains.posture = Some(Vec::new()); // set to q0 when the controller is built
            }
            if let Some(d) = node.get("posture_damping") {
                gains.posture_damping = joint_gains(&c, d, "posture_damping", model, None)?;
                gains.posture.get_or_insert_with(Vec::new);
            }
            ControllerSpec::CartesianImpedance {
                gains: Box::new(gains),
                mode,
            }
        }
    };
    Ok((spec, node.origin.clone()))
}

/// `{position: [x,y,z], orientation: [r,p,y]}` (or just `[x,y,z]`); returns whether an
/// orientation was given.
fn read_pose(c: &Ctx, n: &Node, what: &str) -> Result<(Se3, bool), ScenarioError> {
    if let tree::Value::Seq(_) = &n.value {
        return Ok((Se3::from_translation(c.vec3(n, what)?), false));
    }
    c.map(n, what, &["position", "orientation"])?;
    let p = c.vec3(c.require(n, "position", what)?, &format!("{what}.position"))?;
    let o = n
        .get("orientation")
        .map(|o| c.vec3(o, &format!("{what}.orientation")))
        .transpose()?;
    let rot = o.map_or(ambf_spatial::Mat3::identity(), |r| {
        rpy_to_matrix(r.x, r.y, r.z)
    });
    Ok((Se3::new(rot, p), o.is_some()))
}

enum RawTrajectory {
    Hold {
        offset: Option<Vec3>,
    },
    JointQuintic {
        to: Vec<(usize, f64)>,
        duration: f64,
        start: f64,
    },
    Line {
        from: Vec3,
        to: Vec3,
        speed: f64,
        start: f64,
    },
    MinimumJerk {
        to: Se3,
        duration: f64,
        start: f64,
    },
}

fn read_trajectory_raw(
    model: &Model,
    node: Option<&Node>,
    path: &Path,
) -> Result<RawTrajectory, ScenarioError> {
    let Some(n) = node else {
        return Ok(RawTrajectory::Hold { offset: None });
    };
    let c = Ctx {
        file: path,
        object: "trajectory",
    };
    if n.entries().is_none() {
        return Err(c.err(
            n,
            format!("`trajectory` must be a mapping, got {}", n.describe()),
        ));
    }
    let ty = c.choice(
        c.require(n, "type", "trajectory")?,
        "trajectory.type",
        &["hold", "joint_quintic", "line", "min_jerk"],
    )?;
    Ok(match ty {
        "hold" => {
            c.map(n, "trajectory", &["type", "offset"])?;
            RawTrajectory::Hold {
                offset: n.get("offset").map(|o| c.vec3(o, "offset")).transpose()?,
            }
        }
        "joint_quintic" => {
            c.map(n, "trajectory", &["type", "to", "duration", "start"])?;
            let to_node = c.require(n, "to", "trajectory")?;
            let entries = to_node.entries().ok_or_else(|| {
                c.err(
                    to_node,
                    "`to` must be a mapping from joint name to position",
                )
            })?;
            let mut to = Vec::new();
            for (name, origin, v) in entries {
                to.push((
                    joint_index(&c, model, name, origin)?,
                    c.f64(v, &format!("to.{name}"))?,
                ));
            }
            RawTrajectory::JointQuintic {
                to,
                duration: c.positive(c.require(n, "duration", "trajectory")?, "duration")?,
                start: c.f64_or(n, "start", 0.0)?,
            }
        }
        "line" => {
            c.map(n, "trajectory", &["type", "from", "to", "speed", "start"])?;
            RawTrajectory::Line {
                from: n
                    .get("from")
                    .map(|f| c.vec3(f, "from"))
                    .transpose()?
                    .unwrap_or_default(),
                to: c.vec3(c.require(n, "to", "trajectory")?, "to")?,
                speed: c.positive(c.require(n, "speed", "trajectory")?, "speed")?,
                start: c.f64_or(n, "start", 0.0)?,
            }
        }
        _ => {
            c.map(n, "trajectory", &["type", "to", "duration", "start"])?;
            let (to, _) = read_pose(&c, c.require(n, "to", "trajectory")?, "to")?;
            RawTrajectory::MinimumJerk {
                to,
                duration: c.positive(c.require(n, "duration", "trajectory")?, "duration")?,
                start: c.f64_or(n, "start", 0.0)?,
            }
        }
    })
}

#[allow(clippy::too_many_arguments)]
fn resolve_trajectory(
    closed: bool,
    model: &Model,
    data: &mut Data,
    raw: RawTrajectory,
    node: &Node,
    path: &Path,
    controller: &ControllerSpec,
    tool: ToolFrame,
    q0: &[f64],
    x0: &Se3,
    center: &Se3,
) -> Result<Reference, ScenarioError> {
    let c = Ctx {
        file: path,
        object: "trajectory",
    };
    let cartesian = controller.is_cartesian();
    let to_joint = |data: &mut Data, target: &Se3| -> Result<Vec<f64>, ScenarioError> {
        let r =
            ik(model, data, closed, tool, target, IkMode::Pose, q0).map_err(|e| c.err(node, e))?;
        if !r.converged {
            return Err(c.err(
                node,
                format!(
                    "the target tool pose is not reachable (IK stopped {:.3e} m / {:.3e} rad away)",
                    r.position_error, r.orientation_error
                ),
            ));
        }
        Ok(r.q)
    };
    Ok(match raw {
        RawTrajectory::Hold { offset } => {
            let mut pose = *x0;
            pose.trans += offset.unwrap_or_default();
            if cartesian {
                Reference::CartesianHold(CartesianHold { pose })
            } else if offset.is_some() {
                Reference::JointHold(JointHold {
                    q: to_joint(data, &pose)?,
                })
            } else {
                Reference::JointHold(JointHold { q: q0.to_vec() })
            }
        }
        RawTrajectory::JointQuintic {
            to,
            duration,
            start,
        } => {
            if cartesian {
                return Err(c.err(
                    node,
                    "`joint_quintic` is a joint-space trajectory; the Cartesian impedance \
                     controller needs `hold`, `line` or `min_jerk`",
                ));
            }
            let mut q1 = q0.to_vec();
            for (k, v) in to {
                if v < model.lower[k] || v > model.upper[k] {
                    return Err(c.err(
                        node,
                        format!(
                            "the target of joint `{}` = {v} is outside its limits [{}, {}]",
                            model.joints[k + 1].name,
                            model.lower[k],
                            model.upper[k]
                        ),
                    ));
                }
                q1[k] = v;
            }
            Reference::JointQuintic(JointQuintic {
                q0: q0.to_vec(),
                q1,
                t0: start,
                duration,
            })
        }
        RawTrajectory::Line {
            to, speed, start, ..
        } => {
            if !cartesian {
                return Err(c.err(
                    node,
                    "a `line` is a Cartesian trajectory: use the `cartesian_impedance` controller",
                ));
            }
            Reference::Line(CartesianLine {
                start: *x0,
                end: center.trans + to,
                speed,
                t0: start,
            })
        }
        RawTrajectory::MinimumJerk {
            to,
            duration,
            start,
        } => {
            let end = Se3::new(x0.rot * to.rot, x0.trans + to.trans);
            if cartesian {
                Reference::MinimumJerk(MinimumJerk {
                    start: *x0,
                    end,
                    t0: start,
                    duration,
                })
            } else {
                Reference::JointQuintic(JointQuintic {
                    q0: q0.to_vec(),
                    q1: to_joint(data, &end)?,
                    t0: start,
                    duration,
                })
            }
        }
    })
}

#[allow(clippy::too_many_arguments)]
fn read_obstacle(
    c: &Ctx,
    obj: &str,
    model: &Model,
    o: &Node,
    tool: &ToolFrame,
    tool_body: &str,
    tool_offset: &Vec3,
) -> Result<Obstacle, ScenarioError> {
    if o.entries().is_none() {
        return Err(c.err(
            o,
            format!("`{obj}` must be a mapping, got {}", o.describe()),
        ));
    }
    let ty = c.choice(c.require(o, "type", obj)?, "type", &["plane", "box"])?;
    let common = ["type", "stiffness", "damping", "friction", "probes"];
    let mut keys: Vec<&str> = common.to_vec();
    if ty == "plane" {
        keys.extend(["point", "normal"]);
    } else {
        keys.extend(["position", "orientation", "half_extents"]);
    }
    c.map(o, obj, &keys)?;
    let stiffness = c.nonneg(c.require(o, "stiffness", obj)?, "stiffness")?;
    let damping = o
        .get("damping")
        .map_or(Ok(0.0), |d| c.nonneg(d, "damping"))?;
    let friction = o
        .get("friction")
        .map_or(Ok(0.0), |d| c.nonneg(d, "friction"))?;
    let mut obstacle = if ty == "plane" {
        let normal = c.vec3(c.require(o, "normal", obj)?, "normal")?;
        if normal.norm() == 0.0 {
            return Err(c.err(o, "the plane `normal` must not be zero"));
        }
        Obstacle::plane(
            c.vec3(c.require(o, "point", obj)?, "point")?,
            normal,
            stiffness,
            damping,
        )
    } else {
        let h = c.vec3(c.require(o, "half_extents", obj)?, "half_extents")?;
        if h.iter().any(|x| *x <= 0.0) {
            return Err(c.err(o, "`half_extents` must be positive"));
        }
        let p = c.vec3(c.require(o, "position", obj)?, "position")?;
        let r = o
            .get("orientation")
            .map(|r| c.vec3(r, "orientation"))
            .transpose()?;
        let rot = r.map_or(ambf_spatial::Mat3::identity(), |r| {
            rpy_to_matrix(r.x, r.y, r.z)
        });
        Obstacle::cuboid(Se3::new(rot, p), h, stiffness, damping)
    }
    .with_friction(friction);
    match o.get("probes") {
        None => obstacle = obstacle.with_probe(tool.link, tool.placement.trans),
        Some(ps) => {
            for p in c.seq(ps, "probes")? {
                c.map(p, "probes[]", &["body", "point"])?;
                let (link, point, _) = body_point(c, model, p, tool, tool_body, tool_offset)?;
                obstacle = obstacle.with_probe(link, point);
            }
        }
    }
    Ok(obstacle)
}
