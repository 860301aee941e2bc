//! The bilateral coupling of a master and a slave tool over a delayed channel: each period,
//! from the two tools' measured poses and twists, the wrenches to command at each tool (the
//! arms' servos turn them into efforts, `u = J_aᵀ F + g`, on top of gravity compensation).
//!
//! Per period, in this order (each side acting on what has reached it):
//! 1. the master sends its tool pose, twist and energy packet;
//! 2. the slave takes the master's message of `delay_ms` periods ago: its target is the
//!    mapped master pose ([`Clutch::slave_target`]) and twist; its coupling wrench is the
//!    spring–damper `F_s = −K_s e − D_s ė` (e the 6-D pose error of [`pose_error`], ė the twist
//!    error), limited by its energy tank; it sends its pose, twist, the wrench to reflect and
//!    its packet;
//! 3. the master takes the slave's message of `delay_sm` periods ago and renders
//!    - force-reflecting: the reflected wrench, `F_m = k_f R F_env` ([`TeleopMapping::master_wrench`];
//!      F_env is the environment's wrench on the slave tool, measured or estimated, or the
//!      coupling's reaction −F_s when the slave has neither);
//!    - position–position: the reaction of the same spring–damper, evaluated between its own
//!      pose mapped to the slave's space and the slave's pose as received,
//!      `F_m = −k_f R F_s'` with `F_s' = −K_s e' − D_s ė'`; without delay this is exactly the
//!      reaction of the slave's coupling, so the two sides share one virtual spring (a
//!      master stiffness of its own would store energy the slave's does not return);
//!
//!    limited by its own tank.
//!
//! The two ports' energies are compared in the slave's units: a scaled teleoperator is an
//! ideal transformer of power gain k_f / s from slave to master (v_s = s v_m, F_m = k_f F_s), so
//! the master's port books P_m · s / k_f. While the clutch is open the slave holds the pose it
//! had when the clutch opened and the master renders nothing.
use super::delay::DelayLine;
use super::mapping::{Clutch, EngageRefused, TeleopMapping};
use super::passivity::EnergyTank;
use crate::pose_error::pose_error;
use ambf_spatial::{Mat3, Mat6, Se3, Vec3, Vec6};

/// How the two sides are coupled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Architecture {
    /// Position–position: each side's spring–damper pulls its tool toward the other's pose.
    PositionPosition,
    /// Force-reflecting (position–force): the slave tracks the master; the master renders the
    /// slave's reflected wrench.
    ForceReflecting,
}

impl Architecture {
    /// Every spelling [`Architecture::from_str`](std::str::FromStr) accepts.
    pub const NAMES: [&'static str; 2] = ["position_position", "force_reflecting"];

    /// The keyword.
    pub fn name(self) -> &'static str {
        match self {
            Self::PositionPosition => Self::NAMES[0],
            Self::ForceReflecting => Self::NAMES[1],
        }
    }
}

impl std::str::FromStr for Architecture {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "position_position" => Ok(Self::PositionPosition),
            "force_reflecting" => Ok(Self::ForceReflecting),
            _ => Err(format!(
                "architecture must be one of {}, got {s:?}",
                Self::NAMES.join(", ")
            )),
        }
    }
}

/// A 6-D spring–damper about a target pose (world axes; x, y, z, rx, ry, rz): symmetric,
/// positive semidefinite K and D.
#[derive(Clone, Copy, Debug)]
pub struct Coupling {
    /// N/m, N·m/rad and their cross terms.
    pub stiffness: Mat6,
    /// N·s/m, N·m·s/rad and their cross terms.
    pub damping: Mat6,
}

impl Coupling {
    /// Per-axis gains.
    pub fn diagonal(stiffness: Vec6, damping: Vec6) -> Coupling {
        Coupling {
            stiffness: Mat6::from_diagonal(&stiffness),
            damping: Mat6::from_diagonal(&damping),
        }
    }

    /// The critically damped coupling of bandwidth `hz` for a tool of task inertia `lambda`
    /// (Λ at the start): `K = ω² Λ`, `D = 2 ω Λ`, so that every direction, light or heavy,
    /// has the same bandwidth (the target dynamics `Λ ë + D ė + K e = 0`).
    pub fn with_bandwidth(lambda: &Mat6, hz: f64) -> Coupling {
        let w = 2.0 * std::f64::consts::PI * hz;
        let sym = (lambda + lambda.transpose()) * 0.5;
        Coupling {
            stiffness: sym * (w * w),
            damping: sym * (2.0 * w),
        }
    }

    /// `−K e − D ė` at the pose `x` moving at `v`, toward `target` moving at `target_v`.
    pub fn wrench(&self, x: &Se3, v: &Vec6, target: &Se3, target_v: &Vec6) -> Vec6 {
        let e = pose_error(x, target);
        -(self.stiffness * e + self.damping * (v - target_v))
    }
}

/// The energy tanks of the passivity layer (see [`super::passivity`]).
#[derive(Clone, Copy, Debug)]
pub struct TankSettings {
    /// The level above which a tank discards energy (J).
    pub cap: f64,
    /// The share of its level a tank sends the other side each period.
    pub share: f64,
}

/// Everything that defines a teleoperator.
#[derive(Clone, Copy, Debug)]
pub struct BilateralSettings {
    /// Frames and scales.
    pub mapping: TeleopMapping,
    /// How the sides are coupled.
    pub architecture: Architecture,
    /// The spring–damper between the slave and the mapped master pose (slave units).
    pub coupling: Coupling,
    /// The passivity layer (`None`: the plain architecture).
    pub passivity: Option<TankSettings>,
    /// Periods from the master to the slave.
    pub delay_master_to_slave: usize,
    /// Periods from the slave to the master.
    pub delay_slave_to_master: usize,
    /// The command latency (periods) of the master's and of the slave's plant: each applies
    /// a command this many periods after it is sent (AMBF in lock-step: 1).
    pub plant_latency: (usize, usize),
}

/// A tool's measured pose and twist ([v; ω], world axes, at the tool origin).
#[derive(Clone, Copy, Debug)]
pub struct ToolState {
    /// The pose.
    pub pose: Se3,
    /// The twist.
    pub twist: Vec6,
    /// The tool's inverse task inertia Λ⁻¹ = J M⁻¹ Jᵀ, when known ([`tool_mobility`]): the
    /// passivity layer predicts with it the velocity change the wrench it admits will cause.
    pub mobility: Option<Mat6>,
}

/// The wrenches of one period and what the two sides saw.
#[derive(Clone, Copy, Debug, Default)]
pub struct BilateralOutput {
    /// The wrench to command at the master tool (world axes of the master).
    pub master: Vec6,
    /// The wrench to command at the slave tool.
    pub slave: Vec6,
    /// The slave's target pose (the mapped master pose as received; `None` while open).
    pub slave_target: Option<Se3>,
    /// The factors the passivity controllers scaled the master's and the slave's wrench by
    /// (1: untouched).
    pub scale: (f64, f64),
}

/// Message layouts over the delay lines.
const POSE: usize = 12;
const MASTER_MSG: usize = POSE + 6 + 1;
const SLAVE_MSG: usize = POSE + 6 + 6 + 1;

fn write_pose(out: &mut [f64], x: &Se3) {
    out[..9].copy_from_slice(x.rot.as_slice());
    out[9..12].copy_from_slice(x.trans.as_slice());
}

fn read_pose(m: &[f64]) -> Se3 {
    Se3::new(
        Mat3::from_column_slice(&m[..9]),
        Vec3::from_column_slice(&m[9..12]),
    )
}

fn read6(m: &[f64]) -> Vec6 {
    Vec6::from_column_slice(&m[..6])
}

/// A master and a slave coupled over a delayed channel (see the module documentation).
#[derive(Clone, Debug)]
pub struct Bilateral {
    /// The settings.
    pub settings: BilateralSettings,
    clutch: Clutch,
    hold: Option<Se3>,
    m2s: DelayLine,
    s2m: DelayLine,
    /// The master's energy tank (slave units).
    pub master_tank: EnergyTank,
    /// The slave's energy tank.
    pub slave_tank: EnergyTank,
    packets: (f64, f64),
    msg_m: [f64; MASTER_MSG],
    msg_s: [f64; SLAVE_MSG],
    received_m: [f64; MASTER_MSG],
    received_s: [f64; SLAVE_MSG],
}

impl Bilateral {
    /// A teleoperator with the clutch open, its channel filled with the two tools' current
    /// states (what each side sees before the first message arrives).
    pub fn new(settings: BilateralSettings, master: &ToolState, slave: &ToolState) -> Self {
        let mut msg_m = [0.0; MASTER_MSG];
        write_pose(&mut msg_m, &master.pose);
        let mut msg_s = [0.0; SLAVE_MSG];
        write_pose(&mut msg_s, &slave.pose);
        let tank = |t: Option<TankSettings>, latency: usize| {
            let t = t.unwrap_or(TankSettings {
                cap: 0.0,
                share: 0.0,
            });
            EnergyTank::with_latency(t.cap, t.share, latency)
        };
        Bilateral {
            clutch: Clutch::default(),
            hold: Some(slave.pose),
            m2s: DelayLine::new(settings.delay_master_to_slave, &msg_m),
            s2m: DelayLine::new(settings.delay_slave_to_master, &msg_s),
            master_tank: tank(settings.passivity, settings.plant_latency.0),
            slave_tank: tank(settings.passivity, settings.plant_latency.1),
            packets: (0.0, 0.0),
            received_m: msg_m,
            received_s: msg_s,
            msg_m,
            msg_s,
            settings,
        }
    }

    /// Engages the clutch at the two tools' poses (refused when their orientations are not
    /// aligned in the camera frame).
    pub fn engage(&mut self, master: &Se3, slave: &Se3) -> Result<(), EngageRefused> {
        self.clutch.engage(&self.settings.mapping, master, slave)?;
        self.hold = None;
        Ok(())
    }

    /// Opens the clutch: the slave holds `slave`, its pose now.
    pub fn release(&mut self, slave: &Se3) {
        self.clutch.release();
        self.hold = Some(*slave);
    }

    /// Whether the clutch is engaged.
    pub fn is_engaged(&self) -> bool {
        self.clutch.is_engaged()
    }

    /// One period (see the module documentation). `environment` is the environment's wrench
    /// on the slave tool (slave world axes) if measured or estimated.
    pub fn step(
        &mut self,
        master: &ToolState,
        slave: &ToolState,
        environment: Option<&Vec6>,
        dt: f64,
    ) -> BilateralOutput {
        let s = self.settings;
        let map = &s.mapping;
        // 1. The master's message.
        write_pose(&mut self.msg_m, &master.pose);
        self.msg_m[POSE..POSE + 6].copy_from_slice(master.twist.as_slice());
        self.msg_m[POSE + 6] = self.packets.0;
        self.received_m
            .copy_from_slice(self.m2s.transmit(&self.msg_m));
        // 2. The slave.
        let m_pose = read_pose(&self.received_m);
        let m_twist = read6(&self.received_m[POSE..]);
        let (target, target_v) = match (self.hold, self.clutch.slave_target(map, &m_pose)) {
            (None, Some(t)) => (t, map.slave_twist(&m_twist)),
            (Some(h), _) => (h, Vec6::zeros()),
            // Engaged without a target cannot happen (engaging sets both); hold still.
            (None, None) => (slave.pose, Vec6::zeros()),
        };
        let mut f_s = s
            .coupling
            .wrench(&slave.pose, &slave.twist, &target, &target_v);
        let mut scale = (1.0, 1.0);
        if s.passivity.is_some() {
            let arrived = self.received_m[POSE + 6];
            let (packet, beta) = self.slave_tank.update(
                f_s.as_mut_slice(),
                slave.twist.as_slice(),
                slave.mobility.as_ref().map(|w| w.as_slice()),
                arrived,
                dt,
            );
            self.packets.1 = packet;
            scale.1 = beta;
        }
        let reflected = environment.copied().unwrap_or(-f_s);
        write_pose(&mut self.msg_s, &slave.pose);
        self.msg_s[POSE..POSE + 6].copy_from_slice(slave.twist.as_slice());
        self.msg_s[POSE + 6..POSE + 12].copy_from_slice(reflected.as_slice());
        self.msg_s[POSE + 12] = self.packets.1;
        self.received_s
            .copy_from_slice(self.s2m.transmit(&self.msg_s));
        // 3. The master.
        let mut f_m = if !self.clutch.is_engaged() {
            Vec6::zeros()
        } else {
            match s.architecture {
                Architecture::ForceReflecting => {
                    map.master_wrench(&read6(&self.received_s[POSE + 6..]))
                }
                Architecture::PositionPosition => {
                    let s_pose = read_pose(&self.received_s);
                    let s_twist = read6(&self.received_s[POSE..]);
                    match self.clutch.slave_target(map, &master.pose) {
                        Some(me) => {
                            let me_v = map.slave_twist(&master.twist);
                            let spring = s.coupling.wrench(&s_pose, &s_twist, &me, &me_v);
                            map.master_wrench(&-spring)
                        }
                        None => Vec6::zeros(),
                    }
                }
            }
        };
        if s.passivity.is_some() {
            // In the slave's units: F' = (s / k_f) F_m at the same twist.
            let to_slave = map.motion_scale / map.force_scale;
            let mut f = f_m * to_slave;
            let arrived = self.received_s[POSE + 12];
            // The same wrench in slave units moves the master by W_m F_m = (W_m / (s / k_f)) F.
            let mobility = master.mobility.map(|w| w / to_slave);
            let (packet, beta) = self.master_tank.update(
                f.as_mut_slice(),
                master.twist.as_slice(),
                mobility.as_ref().map(|w| w.as_slice()),
                arrived,
                dt,
            );
            f_m = f / to_slave;
            self.packets.0 = packet;
            scale.0 = beta;
        }
        BilateralOutput {
            master: f_m,
            slave: f_s,
            slave_target: self.hold.is_none().then_some(target),
            scale,
        }
    }
}

/// The pose and twist of `tool` at the state (q, q̇) of `view`'s coordinates' tree state:
/// `[v; ω] = J q̇_c` (world axes, at the tool origin).
pub fn tool_state<V: crate::DynamicsView + ?Sized>(
    view: &mut V,
    tool: &crate::ToolFrame,
    q: &[f64],
    qd: &[f64],
) -> Result<ToolState, ambf_algorithms::LoopError> {
    view.set_state(q, qd)?;
    let (pose, j, qd_c) = view.tool_jacobian(tool)?;
    let mut twist = Vec6::zeros();
    for (c, &v) in qd_c.iter().enumerate() {
        twist += j.column(c) * v;
    }
    Ok(ToolState {
        pose,
        twist,
        mobility: None,
    })
}

/// The inverse task inertia Λ⁻¹ = J M⁻¹ Jᵀ of `tool` (Khatib 1987) at the state `view` was
/// last set to (by [`tool_state`]), in the view's coordinates (the actuated ones of a closed
/// arm): the twist change a wrench F at the tool causes over Δt is Δt Λ⁻¹ F.
pub fn tool_mobility<V: crate::DynamicsView + ?Sized>(
    view: &mut V,
    tool: &crate::ToolFrame,
) -> Result<Mat6, ambf_algorithms::LoopError> {
    Ok(view.task(tool, false)?.lambda_inv)
}
