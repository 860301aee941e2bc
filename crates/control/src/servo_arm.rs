//! An arm as a CRTK device presents it: an operating state (`DISABLED`, `ENABLED`, `PAUSED`,
//! `FAULT`, with `is_homed` and `is_busy`), the state commands that move it (`enable`,
//! `disable`, `home`, `unhome`, `pause`, `resume`), and the servo commands
//! ([`crate::Servo`]), which it accepts only when enabled and homed — as a dVRK arm does.
//!
//! - `enable` powers the arm and holds its current joint positions (`servo_jp`).
//! - `home` (enabling first if needed) moves it along a rest-to-rest quintic to the home
//!   configuration at no more than the homing speed (at least half a second), busy meanwhile,
//!   then holds it there; it is homed once within [`HOME_TOLERANCE`] of home and slower
//!   than [`HOME_VELOCITY_TOLERANCE`] (as a dVRK arm, which homes to a tolerance), or
//!   `FAULT` when that has not happened [`HOMING_TIMEOUT`] after the quintic ended.
//! - `pause` holds the current positions and refuses servo commands until `resume`.
//! - `disable` sends no effort; the arm stays homed (its encoders do not forget).
//! - A servo command that cannot be applied (not finite, wrong size) moves the arm to
//!   `FAULT`, holding its position; `enable` clears the fault.
use crate::controller::{Controller, RobotState};
use crate::error::ControlError;
use crate::loops::Loops;
use crate::safety::Safety;
use crate::servo::{ServoCommands, ServoGains, ServoMode, WrenchFrame};
use crate::status::{ControlStatus, SafeReason};
use crate::trajectory::{JointQuintic, JointTrajectory};
use crate::ToolFrame;
use ambf_model::Model;
use ambf_spatial::{Se3, Vec6};
use std::fmt;
use std::sync::Arc;

/// CRTK's operating states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OperatingState {
    /// No effort is sent.
    Disabled,
    /// Servo commands are followed (once homed).
    Enabled,
    /// Holding position; servo commands are refused.
    Paused,
    /// A command could not be applied; holding position until `enable`.
    Fault,
}

impl OperatingState {
    /// The state's name in `crtk_msgs/OperatingState.state`.
    pub fn crtk_name(self) -> &'static str {
        match self {
            Self::Disabled => "DISABLED",
            Self::Enabled => "ENABLED",
            Self::Paused => "PAUSED",
            Self::Fault => "FAULT",
        }
    }
}

impl fmt::Display for OperatingState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.crtk_name())
    }
}

/// CRTK's state commands (`crtk_msgs/StringStamped.string` on `state_command`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateCommand {
    /// Power the arm and hold position.
    Enable,
    /// No effort.
    Disable,
    /// Move to the home configuration.
    Home,
    /// Forget the homing.
    Unhome,
    /// Hold position, refuse servo commands.
    Pause,
    /// Leave `PAUSED`.
    Resume,
}

impl StateCommand {
    /// Every command, as CRTK spells it.
    pub const NAMES: [&'static str; 6] = ["enable", "disable", "home", "unhome", "pause", "resume"];
}

impl std::str::FromStr for StateCommand {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "enable" => Self::Enable,
            "disable" => Self::Disable,
            "home" => Self::Home,
            "unhome" => Self::Unhome,
            "pause" => Self::Pause,
            "resume" => Self::Resume,
            _ => {
                return Err(format!(
                    "unknown state command {s:?} (CRTK's are {})",
                    Self::NAMES.join(", ")
                ))
            }
        })
    }
}

/// Why a servo command was not applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServoRefused {
    /// The arm is not enabled and homed (or is busy homing).
    #[error("the arm is {state}{}{}: servo commands need it ENABLED and homed", if *.homed { "" } else { ", not homed" }, if *.busy { ", busy homing" } else { "" })]
    NotReady {
        /// Its operating state.
        state: OperatingState,
        /// Whether it is homed.
        homed: bool,
        /// Whether it is homing.
        busy: bool,
    },
    /// The command itself was wrong (the arm went to `FAULT`).
    #[error("{0} (the arm is now FAULT, holding its position)")]
    Invalid(ControlError),
}

/// The homing speed (rad/s or m/s) of [`ServoArm::new`]: the largest joint moves at most
/// this fast on average.
pub const HOMING_SPEED: f64 = 0.5;

/// Homing ends once the quintic has ended and every driven joint is within this distance
/// of home (rad or m)…
pub const HOME_TOLERANCE: f64 = 1e-3;
/// … and moves slower than this (rad/s or m/s).
pub const HOME_VELOCITY_TOLERANCE: f64 = 1e-2;
/// A home this close outside a joint limit (rad or m) is put on the limit: a measured pose
/// rests on a limit with the float32 round-off of AMBF's state and the softness of Bullet's
/// limits (the real AMBF's full MTM rests 4.3e-4 rad past `ArmParallel-BottomArm`'s).
pub const HOME_LIMIT_SLACK: f64 = 1e-2;
/// An arm not home this long (s) after its quintic ended has failed to home: `FAULT`.
pub const HOMING_TIMEOUT: f64 = 10.0;

/// An arm's operating state and servo commands (see the module documentation).
pub struct ServoArm {
    servo: Box<dyn ServoCommands>,
    state: OperatingState,
    homed: bool,
    home: Vec<f64>,
    homing: Option<JointQuintic>,
    homing_started: bool,
    homing_speed: f64,
    /// The last measured positions (what `enable` and `pause` hold).
    q_last: Vec<f64>,
    q_buf: Vec<f64>,
    qd_buf: Vec<f64>,
    qdd_buf: Vec<f64>,
}

impl ServoArm {
    /// The arm of `model`, `DISABLED` and not homed, with its tool, servo gains and home
    /// configuration (model order; within [`HOME_LIMIT_SLACK`] of the joint limits); on the
    /// tree or, with `Loops::Closed`, on a closed arm's actuated joints.
    pub fn new(
        model: Arc<Model>,
        loops: Loops,
        tool: ToolFrame,
        gains: ServoGains,
        home: Vec<f64>,
    ) -> Result<Self, ControlError> {
        let n = model.nv;
        let mut home = home;
        crate::error::check_len("home", &home, n)?;
        // A measured home may sit a little outside a limit it rests on (HOME_LIMIT_SLACK).
        for k in 0..n {
            let (lo, hi) = (model.lower[k], model.upper[k]);
            if home[k] < lo && home[k] >= lo - HOME_LIMIT_SLACK {
                home[k] = lo;
            } else if home[k] > hi && home[k] <= hi + HOME_LIMIT_SLACK {
                home[k] = hi;
            }
        }
        if let Some(k) = model.limit_violation(&home) {
            return Err(ControlError::Config(format!(
                "the home configuration puts joint {} at {} outside its limits [{}, {}]",
                model.joints[k + 1].name,
                home[k],
                model.lower[k],
                model.upper[k]
            )));
        }
        let servo = crate::servo::servo_for(model, loops, tool, gains)?;
        Ok(Self {
            servo,
            state: OperatingState::Disabled,
            homed: false,
            q_last: home.clone(),
            home,
            homing: None,
            homing_started: false,
            homing_speed: HOMING_SPEED,
            q_buf: vec![0.0; n],
            qd_buf: vec![0.0; n],
            qdd_buf: vec![0.0; n],
        })
    }

    /// The operating state.
    pub fn state(&self) -> OperatingState {
        self.state
    }
    /// Whether the arm is homed.
    pub fn is_homed(&self) -> bool {
        self.homed
    }
    /// Whether the arm is busy (homing).
    pub fn is_busy(&self) -> bool {
        self.homing.is_some()
    }
    /// The servo commands (to read the mode, the tool, the setpoints).
    pub fn servo(&self) -> &dyn ServoCommands {
        &*self.servo
    }
    /// The home configuration (model order).
    pub fn home(&self) -> &[f64] {
        &self.home
    }

    /// Holds the last measured positions (`servo_jp` there; what `enable`, `pause` and a
    /// fault do, and what a server does when a client's command stream stops).
    pub fn hold(&mut self) {
        // q_last is finite and of length nv (set from a checked state or the home).
        let _ = self.servo.servo_jp(&self.q_last, None);
    }

    /// A state command (CRTK's `state_command`); `q` the arm's current positions (model
    /// order), what `enable` and `pause` hold.
    pub fn command(&mut self, c: StateCommand, q: &[f64]) {
        if q.len() == self.q_last.len() && q.iter().all(|x| x.is_finite()) {
            self.q_last.copy_from_slice(q);
        }
        match c {
            StateCommand::Enable => {
                if self.state != OperatingState::Enabled {
                    self.state = OperatingState::Enabled;
                    self.homing = None;
                    self.hold();
                }
            }
            StateCommand::Disable => {
                self.state = OperatingState::Disabled;
                self.homing = None;
                self.servo.off();
            }
            StateCommand::Home => {
                self.state = OperatingState::Enabled;
                let span = self
                    .q_last
                    .iter()
                    .zip(&self.home)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                self.homed = false;
                self.homing = Some(JointQuintic {
                    q0: self.q_last.clone(),
                    q1: self.home.clone(),
                    t0: 0.0,
                    duration: (span / self.homing_speed).max(0.5),
                });
                self.homing_started = false;
            }
            StateCommand::Unhome => self.homed = false,
            StateCommand::Pause => {
                if self.state == OperatingState::Enabled {
                    self.state = OperatingState::Paused;
                    self.homing = None;
                    self.hold();
                }
            }
            StateCommand::Resume => {
                if self.state == OperatingState::Paused {
                    self.state = OperatingState::Enabled;
                }
            }
        }
    }

    fn ready(&self) -> Result<(), ServoRefused> {
        if self.state == OperatingState::Enabled && self.homed && self.homing.is_none() {
            Ok(())
        } else {
            Err(ServoRefused::NotReady {
                state: self.state,
                homed: self.homed,
                busy: self.homing.is_some(),
            })
        }
    }

    fn applied(&mut self, r: Result<(), ControlError>) -> Result<(), ServoRefused> {
        r.map_err(|e| {
            self.state = OperatingState::Fault;
            self.hold();
            ServoRefused::Invalid(e)
        })
    }

    /// `servo_jf` (see [`ServoCommands::servo_jf`]), when enabled and homed.
    pub fn servo_jf(&mut self, tau: &[f64]) -> Result<(), ServoRefused> {
        self.ready()?;
        let r = self.servo.servo_jf(tau);
        self.applied(r)
    }
    /// `servo_jp` (see [`ServoCommands::servo_jp`]), when enabled and homed.
    pub fn servo_jp(&mut self, q: &[f64], qd: Option<&[f64]>) -> Result<(), ServoRefused> {
        self.ready()?;
        let r = self.servo.servo_jp(q, qd);
        self.applied(r)
    }
    /// `servo_cp` (see [`ServoCommands::servo_cp`]), when enabled and homed.
    pub fn servo_cp(&mut self, pose: Se3) -> Result<(), ServoRefused> {
        self.ready()?;
        let r = self.servo.servo_cp(pose);
        self.applied(r)
    }
    /// `servo_cf` (see [`ServoCommands::servo_cf`]), when enabled and homed; `q` the current
    /// positions (for a body-frame wrench).
    pub fn servo_cf(
        &mut self,
        wrench: Vec6,
        frame: WrenchFrame,
        q: &[f64],
    ) -> Result<(), ServoRefused> {
        self.ready()?;
        let r = self.servo.servo_cf(wrench, frame, q);
        self.applied(r)
    }
    /// CRTK's `use_gravity_compensation` (any state).
    pub fn set_gravity_compensation(&mut self, on: bool) {
        self.servo.set_gravity_compensation(on);
    }
    /// The tool's world pose at `q` (model order).
    pub fn tool_pose(&mut self, q: &[f64]) -> Result<Se3, ControlError> {
        self.servo.tool_pose(q)
    }
}

impl Controller for ServoArm {
    fn update(&mut self, s: &RobotState, tau: &mut [f64]) -> Result<ControlStatus, ControlError> {
        if s.q.len() == self.q_last.len() && s.q.iter().all(|x| x.is_finite()) {
            self.q_last.copy_from_slice(s.q);
        }
        if let Some(h) = &mut self.homing {
            if !self.homing_started {
                h.t0 = s.t;
                self.homing_started = true;
            }
            h.sample(s.t, &mut self.q_buf, &mut self.qd_buf, &mut self.qdd_buf);
            let _ = self.servo.servo_jp(&self.q_buf, Some(&self.qd_buf));
            let end = h.end_time();
            let coords = self.servo.coordinates();
            let home = &self.home;
            let at_home = s.q.len() == home.len()
                && s.qd.len() == home.len()
                && coords.iter().all(|&k| {
                    (s.q[k] - home[k]).abs() <= HOME_TOLERANCE
                        && s.qd[k].abs() <= HOME_VELOCITY_TOLERANCE
                });
            if s.t >= end && at_home {
                self.homing = None;
                self.homed = true;
            } else if s.t >= end + HOMING_TIMEOUT {
                self.homing = None;
                self.state = OperatingState::Fault;
            }
        }
        if self.state == OperatingState::Disabled {
            self.servo.off();
        }
        self.servo.update(s, tau)
    }
    fn name(&self) -> &str {
        "CRTK arm"
    }
    fn safety(&self) -> &Safety {
        self.servo.safety()
    }
    fn safety_mut(&mut self) -> &mut Safety {
        self.servo.safety_mut()
    }
    fn coordinates(&self) -> &[usize] {
        self.servo.coordinates()
    }
    fn safe_output(&mut self, q: &[f64], tau: &mut [f64], reason: SafeReason) -> ControlStatus {
        if self.state == OperatingState::Disabled {
            tau.fill(0.0);
            return ControlStatus {
                safe: Some(reason),
                saturated: false,
            };
        }
        self.servo.safe_output(q, tau, reason)
    }
}

impl ServoArm {
    /// The servo mode in force (`off` while disabled).
    pub fn mode(&self) -> ServoMode {
        if self.state == OperatingState::Disabled {
            ServoMode::Off
        } else {
            self.servo.mode()
        }
    }
}
