//! Reading a teleoperation scenario: two robots, each a single-robot scenario of its own
//! (`robots: {NAME: {model, loops, initial, tool, obstacles, ...}}`, every key of a scenario
//! file, the stepping keys inherited from the top), coupled by `teleoperation:` and driven by
//! the operator's `hand:`.
use crate::error::ScenarioError;
use crate::spec::Scenario;
use crate::tree::{self, Ctx, Node};
use ambf_control::teleoperation::{Architecture, Coupling, TankSettings};
use ambf_simulation::MAX_LATENCY_STEPS;
use ambf_spatial::{rpy_to_matrix, Mat3, Vec3, Vec6};
use std::path::{Path, PathBuf};

/// The top-level keys of a teleoperation scenario.
pub const TELEOP_TOP_KEYS: &[&str] = &[
    "name",
    "description",
    "duration",
    "dt",
    "gravity",
    "integrator",
    "body_damping",
    "latency_steps",
    "joint_limits",
    "robots",
    "teleoperation",
    "hand",
    "plots",
];

/// The keys every robot inherits from the top unless it sets its own.
const INHERITED: &[&str] = &[
    "duration",
    "dt",
    "gravity",
    "integrator",
    "body_damping",
    "latency_steps",
    "joint_limits",
];

const TELEOP_KEYS: &[&str] = &[
    "master",
    "slave",
    "architecture",
    "motion_scale",
    "force_scale",
    "coupling",
    "delay_steps",
    "passivity",
    "environment_wrench",
    "estimate_lowpass_hz",
    "camera",
];

const HAND_KEYS: &[&str] = &[
    "stiffness",
    "damping",
    "mass",
    "offset",
    "start",
    "duration",
];

/// The plots of a teleoperation run.
pub const TELEOP_PLOTS: &[&str] = &["position", "force", "energy"];

/// What the master renders as the environment's wrench in the force-reflecting architecture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvironmentWrench {
    /// The contact wrench on the slave tool, as a sensor at the tool measures it.
    Measured,
    /// None: the slave coupling's reaction.
    Coupling,
    /// The wrench estimated from the slave's joint efforts (`ambf_control::WrenchEstimator`,
    /// J_aᵀ on a closed arm, gravity, inertia and AMBF's body damping removed): what an arm
    /// without a force sensor knows (the PSM in AMBF).
    Estimated,
}

impl EnvironmentWrench {
    /// The keywords of `environment_wrench`.
    pub const NAMES: [&'static str; 3] = ["measured", "coupling", "estimated"];
}

/// The operator's hand: a spring–damper to a pose that moves by `offset` (camera frame)
/// along a minimum-jerk motion.
#[derive(Clone, Copy, Debug)]
pub struct HandSpec {
    /// Translational and rotational stiffness (N/m, N·m/rad).
    pub stiffness: (f64, f64),
    /// Translational and rotational damping (N·s/m, N·m·s/rad).
    pub damping: (f64, f64),
    /// The hand's own mass (kg) at the handle (inertia only: the operator carries its weight).
    pub mass: f64,
    /// The motion of the hand (m, camera frame).
    pub offset: Vec3,
    /// When it starts (s).
    pub start: f64,
    /// How long it takes (s).
    pub duration: f64,
}

/// A fully resolved teleoperation scenario.
#[derive(Clone)]
pub struct TeleopScenario {
    /// The scenario file.
    pub path: PathBuf,
    /// `name` (default: the file stem).
    pub name: String,
    /// `description`.
    pub description: String,
    /// Simulated time (s).
    pub duration: f64,
    /// The master's name in `robots` and its scenario.
    pub master_name: String,
    /// The master (its model, stepping, loops, initial state, tool).
    pub master: Scenario,
    /// The slave's name in `robots`.
    pub slave_name: String,
    /// The slave (its obstacles are what it touches).
    pub slave: Scenario,
    /// How the two are coupled.
    pub architecture: Architecture,
    /// Slave motion per unit master motion.
    pub motion_scale: f64,
    /// Master force per unit slave force.
    pub force_scale: f64,
    /// The spring–damper between the slave and the mapped master.
    pub coupling: Coupling,
    /// Channel delay (periods): master → slave, slave → master.
    pub delays: (usize, usize),
    /// The passivity layer (`None`: off).
    pub passivity: Option<TankSettings>,
    /// What the force-reflecting master renders.
    pub environment: EnvironmentWrench,
    /// The first-order low-pass (Hz) over the estimated wrench (`None`: unfiltered).
    pub estimate_lowpass_hz: Option<f64>,
    /// The camera's axes in the slave's world frame, `R_wc` (`teleoperation.camera`: the
    /// identity by default, an `rpy`, or the tool frame of an `ecm` at its initial pose): the
    /// common frame of the mapping and the pair's log.
    pub camera: Mat3,
    /// The operator's hand on the master.
    pub hand: HandSpec,
    /// The plots to draw.
    pub plots: Vec<String>,
}

/// Whether the scenario file is a teleoperation scenario (has a `teleoperation` key).
pub fn is_teleoperation(path: &Path) -> Result<bool, ScenarioError> {
    let root = tree::parse(&crate::spec::read_text(path)?, path)?;
    Ok(root.get("teleoperation").is_some())
}

/// `len` numbers, none negative (gains).
fn gains(c: &Ctx, n: &Node, what: &str, len: usize) -> Result<Vec<f64>, ScenarioError> {
    let v = c.numbers(n, what, len)?;
    if let Some(k) = v.iter().position(|x| *x < 0.0) {
        return Err(c.err(
            n,
            format!("`{what}[{k}]` must not be negative, got {}", v[k]),
        ));
    }
    Ok(v)
}

fn six(c: &Ctx, n: &Node, what: &str) -> Result<Vec6, ScenarioError> {
    Ok(Vec6::from_column_slice(&gains(c, n, what, 6)?))
}

fn pair(c: &Ctx, n: &Node, what: &str) -> Result<(f64, f64), ScenarioError> {
    let v = gains(c, n, what, 2)?;
    Ok((v[0], v[1]))
}

/// Reads a teleoperation scenario from the tree of its file.
pub(crate) fn read_teleop(root: &Node, path: &Path) -> Result<TeleopScenario, ScenarioError> {
    let top = Ctx {
        file: path,
        object: "scenario",
    };
    top.map(root, "scenario", TELEOP_TOP_KEYS)?;
    let (name, description) = crate::spec::read_name_description(&top, root, path)?;
    let duration = top.positive(top.require(root, "duration", "scenario")?, "duration")?;

    // The robots, each read as a scenario of its own.
    let robots_node = top.require(root, "robots", "scenario")?;
    let rc = top.with("robots");
    let entries = robots_node.entries().ok_or_else(|| {
        rc.err(
            robots_node,
            format!(
                "`robots` must be a mapping of names to robots, got {}",
                robots_node.describe()
            ),
        )
    })?;
    if entries.len() != 2 {
        return Err(rc.err(
            robots_node,
            format!(
                "`robots` must name two robots (a master and a slave), got {}",
                entries.len()
            ),
        ));
    }
    let t_node = top.require(root, "teleoperation", "scenario")?;
    let tc = top.with("teleoperation");
    tc.map(t_node, "teleoperation", TELEOP_KEYS)?;
    let robot_name = |key: &str| -> Result<(String, &Node), ScenarioError> {
        let n = tc.require(t_node, key, "teleoperation")?;
        let s = tc.str(n, key)?.to_string();
        let names: Vec<&str> = entries.iter().map(|(k, _, _)| k.as_str()).collect();
        let found = entries.iter().find(|(k, _, _)| *k == s);
        match found {
            Some((_, _, node)) => Ok((s, node)),
            None => Err(tc.err(
                n,
                format!(
                    "`{key}` is '{s}', which is not one of `robots` ({})",
                    names.join(", ")
                ),
            )),
        }
    };
    let (master_name, master_node) = robot_name("master")?;
    let (slave_name, slave_node) = robot_name("slave")?;
    if master_name == slave_name {
        return Err(tc.err(
            t_node,
            format!("the master and the slave are both '{master_name}'"),
        ));
    }
    let robot = |name: &str, node: &Node| -> Result<Scenario, ScenarioError> {
        let mut r = node.clone();
        if r.entries().is_none() {
            return Err(rc.err(
                node,
                format!("robot `{name}` must be a mapping, got {}", node.describe()),
            ));
        }
        for key in INHERITED {
            if r.get(key).is_none() {
                if let Some(v) = root.get(key) {
                    r.set_path(key, v.clone()).map_err(|e| rc.err(node, e))?;
                }
            }
        }
        if r.get("name").is_none() {
            r.set_path(
                "name",
                tree::parse_value(name, "robots").map_err(|e| rc.err(node, e))?,
            )
            .map_err(|e| rc.err(node, e))?;
        }
        if r.get("controller").is_none() {
            // The servo that applies the teleoperation's wrench holds the arm's gravity.
            let law = tree::parse_value("{type: gravity_compensation}", "teleoperation")
                .map_err(|e| rc.err(node, e))?;
            r.set_path("controller", law).map_err(|e| rc.err(node, e))?;
        }
        crate::spec::read(&r, path)
    };
    let master = robot(&master_name, master_node)?;
    let slave = robot(&slave_name, slave_node)?;
    if (master.sim.dt - slave.sim.dt).abs() > 0.0 {
        return Err(rc.err(
            robots_node,
            format!(
                "the robots step together: `dt` must be the same ({} s for {master_name}, {} s for {slave_name})",
                master.sim.dt, slave.sim.dt
            ),
        ));
    }

    let architecture = match t_node.get("architecture") {
        None => Architecture::PositionPosition,
        Some(n) => tc
            .choice(n, "architecture", &Architecture::NAMES)?
            .parse()
            .map_err(|e: String| tc.err(n, e))?,
    };
    let motion_scale = match t_node.get("motion_scale") {
        None => 0.4,
        Some(n) => tc.positive(n, "motion_scale")?,
    };
    let force_scale = match t_node.get("force_scale") {
        None => 1.0,
        Some(n) => tc.positive(n, "force_scale")?,
    };
    let c_node = tc.require(t_node, "coupling", "teleoperation")?;
    let cc = tc.with("teleoperation.coupling");
    cc.map(c_node, "coupling", &["stiffness", "damping"])?;
    let coupling = Coupling::diagonal(
        six(
            &cc,
            cc.require(c_node, "stiffness", "coupling")?,
            "stiffness",
        )?,
        six(&cc, cc.require(c_node, "damping", "coupling")?, "damping")?,
    );
    let delays = match t_node.get("delay_steps") {
        None => (0, 0),
        Some(n) if n.entries().is_some() => {
            let dc = tc.with("teleoperation.delay_steps");
            dc.map(n, "delay_steps", &["master_to_slave", "slave_to_master"])?;
            let d = |k: &str| -> Result<usize, ScenarioError> {
                n.get(k).map_or(Ok(0), |v| dc.usize(v, k))
            };
            (d("master_to_slave")?, d("slave_to_master")?)
        }
        Some(n) => {
            let d = tc.usize(n, "delay_steps")?;
            (d, d)
        }
    };
    if delays.0.max(delays.1) > MAX_LATENCY_STEPS {
        return Err(tc.err(
            t_node.get("delay_steps").unwrap_or(t_node),
            format!(
                "`delay_steps` of {} is more than {MAX_LATENCY_STEPS} steps",
                delays.0.max(delays.1)
            ),
        ));
    }
    let passivity = match t_node.get("passivity") {
        None => None,
        Some(n) if n.entries().is_some() => {
            let pc = tc.with("teleoperation.passivity");
            pc.map(n, "passivity", &["cap", "share"])?;
            let cap = pc.positive(pc.require(n, "cap", "passivity")?, "cap")?;
            let share_node = pc.require(n, "share", "passivity")?;
            let share = pc.nonneg(share_node, "share")?;
            if share > 1.0 {
                return Err(pc.err(
                    share_node,
                    format!("`share` must be at most 1, got {share}"),
                ));
            }
            Some(TankSettings { cap, share })
        }
        Some(n) => match tc.choice(n, "passivity", &["off"]) {
            Ok(_) => None,
            Err(_) => {
                return Err(tc.err(
                    n,
                    format!(
                        "`passivity` must be `off` or a mapping {{cap: J, share: 0-1}}, got {}",
                        n.describe()
                    ),
                ))
            }
        },
    };
    let environment = match t_node.get("environment_wrench") {
        None => EnvironmentWrench::Measured,
        Some(n) => match tc.choice(n, "environment_wrench", &EnvironmentWrench::NAMES)? {
            "measured" => EnvironmentWrench::Measured,
            "estimated" => EnvironmentWrench::Estimated,
            _ => EnvironmentWrench::Coupling,
        },
    };
    let camera =
        match t_node.get("camera") {
            None => Mat3::identity(),
            Some(n) => {
                let cc = tc.with("teleoperation.camera");
                cc.map(n, "camera", &["rpy", "ecm"])?;
                match (n.get("rpy"), n.get("ecm")) {
                    (Some(r), None) => {
                        let r = cc.vec3(r, "rpy")?;
                        rpy_to_matrix(r.x, r.y, r.z)
                    }
                    (None, Some(e)) => {
                        // The ECM is read as a robot of its own; the camera is its tool frame at
                        // its initial pose (loops closed), in the world it shares with the slave.
                        let ecm = robot("camera.ecm", e)?;
                        let mut data = ambf_algorithms::Data::new(&ecm.model);
                        ambf_algorithms::forward_kinematics(&ecm.model, &mut data, &ecm.q0)
                            .map_err(|err| cc.err(e, format!("the ECM's camera pose: {err}")))?;
                        (data.o_m_i[ecm.tool.link] * ecm.tool.placement).rot
                    }
                    _ => return Err(cc.err(
                        n,
                        "`camera` takes one of `rpy: [r, p, y]` (rad, the camera's axes in the \
                         slave's world) or `ecm: {model, loops, initial, tool}`"
                            .to_string(),
                    )),
                }
            }
        };
    let estimate_lowpass_hz = match t_node.get("estimate_lowpass_hz") {
        None => None,
        Some(n) => Some(tc.positive(n, "estimate_lowpass_hz")?),
    };

    let h_node = top.require(root, "hand", "scenario")?;
    let hc = top.with("hand");
    hc.map(h_node, "hand", HAND_KEYS)?;
    let hand = HandSpec {
        stiffness: pair(&hc, hc.require(h_node, "stiffness", "hand")?, "stiffness")?,
        damping: pair(&hc, hc.require(h_node, "damping", "hand")?, "damping")?,
        mass: match h_node.get("mass") {
            None => 0.0,
            Some(n) => hc.nonneg(n, "mass")?,
        },
        offset: match h_node.get("offset") {
            None => Vec3::zeros(),
            Some(n) => hc.vec3(n, "offset")?,
        },
        start: match h_node.get("start") {
            None => 0.0,
            Some(n) => hc.nonneg(n, "start")?,
        },
        duration: match h_node.get("duration") {
            None => 1.0,
            Some(n) => hc.positive(n, "duration")?,
        },
    };
    let plots = match root.get("plots") {
        None => TELEOP_PLOTS.iter().map(|s| s.to_string()).collect(),
        Some(n) => {
            let pc = top.with("plots");
            pc.seq(n, "plots")?
                .iter()
                .map(|p| pc.choice(p, "plots", TELEOP_PLOTS).map(str::to_string))
                .collect::<Result<Vec<_>, _>>()?
        }
    };
    Ok(TeleopScenario {
        path: path.to_path_buf(),
        name,
        description,
        duration,
        master_name,
        master,
        slave_name,
        slave,
        architecture,
        motion_scale,
        force_scale,
        coupling,
        delays,
        passivity,
        environment,
        estimate_lowpass_hz,
        camera,
        hand,
        plots,
    })
}

impl TeleopScenario {
    /// Reads a teleoperation scenario file with overrides `(dotted.key, YAML value)`.
    pub fn load_with(
        path: &Path,
        overrides: &[(String, String)],
    ) -> Result<TeleopScenario, ScenarioError> {
        Self::from_str_with(&crate::spec::read_text(path)?, path, overrides)
    }

    /// The same from text.
    pub fn from_str_with(
        text: &str,
        path: &Path,
        overrides: &[(String, String)],
    ) -> Result<TeleopScenario, ScenarioError> {
        let root = crate::spec::parse_with_overrides(text, path, overrides)?;
        read_teleop(&root, path)
    }
}
