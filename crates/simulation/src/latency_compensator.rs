//! Latency compensation by state prediction (a model-based predictor, Smith 1957; in state
//! form Manitius & Olbrot 1979): with L steps of command latency, the command computed from
//! the measured state x_k acts during step k + L, on the state x_{k+L}. The L commands
//! already in flight are known (the controller sent them), so
//!
//!   x̂_{k+L} = Φ(… Φ(Φ(x_k, c_{k−L}), c_{k−L+1}) …, c_{k−1}),
//!
//! with Φ one step of the plant's own stepping (semi-implicit Euler, body damping, the loop
//! closures, limits) on the controller's model, and the wrapped law runs on x̂_{k+L} at time
//! t_k + L·dt. With the model exact the closed loop is then the zero-latency loop, delayed.
//!
//! What the model misses (an unmeasured external force, a mass error) biases the
//! prediction; an observer estimates it as a generalized acceleration b on the independent
//! coordinates from the one-step prediction error of the velocities,
//! `b ← b + α (q̇_meas − q̂̇_{k|k−1}) / dt` (the prediction q̂̇ includes b, so b → a_true − a_model), `α = 1 − exp(−2π f_o dt)` (a first-order estimate
//! of bandwidth f_o), and the predictor integrates with it.
use crate::options::SimOptions;
use crate::simulator::Simulator;
use ambf_control::{ControlError, ControlStatus, Controller, RobotState, SafeReason, Safety};
use ambf_model::Model;
use ambf_spatial::Vec6;

/// The default bandwidth (Hz) of the model-error observer.
pub const DEFAULT_OBSERVER_HZ: f64 = 20.0;

/// What a loop does about its plant's command latency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LatencyCompensation {
    /// Nothing: the law acts on the measured state (for comparison; the loop may lose
    /// stability, see [`crate::LatencyMargin`]).
    Off,
    /// The law acts on the state predicted for when its command acts ([`LatencyCompensator`]).
    Predictor {
        /// Bandwidth (Hz) of the model-error observer; 0 turns it off.
        observer_hz: f64,
    },
    /// The law's feedback is scaled about gravity compensation
    /// ([`ambf_control::FeedbackScaled`]) to half the scale at which the linearised loop with
    /// the plant's latency loses stability (a gain margin of 2, 6 dB; never above 1): stable,
    /// but softer.
    GainScaling,
}

/// The gain margin [`LatencyCompensation::GainScaling`] keeps: the scale is the critical
/// scale divided by it.
pub const GAIN_SCALING_MARGIN: f64 = 2.0;

impl Default for LatencyCompensation {
    fn default() -> Self {
        Self::Predictor {
            observer_hz: DEFAULT_OBSERVER_HZ,
        }
    }
}

impl LatencyCompensation {
    /// Every keyword the scenario files and the CLI accept.
    pub const NAMES: [&'static str; 3] = ["predictor", "gain_scaling", "off"];

    /// The keyword (`predictor`, `gain_scaling`, `off`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Off => "off",
            Self::Predictor { .. } => "predictor",
            Self::GainScaling => "gain_scaling",
        }
    }
}

impl std::fmt::Display for LatencyCompensation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Off => f.write_str("off"),
            Self::Predictor { observer_hz } if *observer_hz > 0.0 => {
                write!(f, "predictor (model-error observer {observer_hz} Hz)")
            }
            Self::Predictor { .. } => f.write_str("predictor (no observer)"),
            Self::GainScaling => write!(
                f,
                "gain scaling (feedback at 1/{GAIN_SCALING_MARGIN} of the critical scale)"
            ),
        }
    }
}

/// What the compensator predicts with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PredictorOptions {
    /// Command latency L (steps of the plant); 0 makes the compensator a pass-through.
    pub latency_steps: usize,
    /// The plant's stepping (its `latency_steps` is ignored: the predictor replays the
    /// commands in flight itself).
    pub stepping: SimOptions,
    /// Bandwidth (Hz) of the model-error observer; 0 turns it off.
    pub observer_hz: f64,
}

impl PredictorOptions {
    /// Refuses a non-finite or negative observer bandwidth, or one the step cannot resolve.
    pub fn check(&self) -> Result<(), String> {
        let nyquist = 0.5 / self.stepping.dt;
        if !(self.observer_hz.is_finite() && self.observer_hz >= 0.0 && self.observer_hz < nyquist)
        {
            return Err(format!(
                "the observer bandwidth {} Hz must be ≥ 0 and below {nyquist} Hz (half the step rate)",
                self.observer_hz
            ));
        }
        if self.latency_steps > crate::MAX_LATENCY_STEPS {
            return Err(format!(
                "latency_steps = {} is more than {} steps",
                self.latency_steps,
                crate::MAX_LATENCY_STEPS
            ));
        }
        Ok(())
    }
}

/// A law wrapped so that it acts on the predicted state its command will meet.
pub struct LatencyCompensator {
    inner: Box<dyn Controller>,
    predictor: Simulator,
    latency: usize,
    dt: f64,
    alpha: f64,
    /// The commands in flight, oldest at `head` (length L, nv each).
    in_flight: Vec<Vec<f64>>,
    head: usize,
    primed: bool,
    /// Model-error estimate (independent coordinates of the predictor).
    bias: Vec<f64>,
    /// The predictor's independent velocities one step ahead of the last prediction.
    one_step: Vec<f64>,
    have_one_step: bool,
    q_pred: Vec<f64>,
    qd_pred: Vec<f64>,
    /// Joints without motors (zeroed in what is replayed, as the plant ignores them).
    idle: Vec<usize>,
    fallbacks: usize,
    name: String,
}

impl LatencyCompensator {
    /// Wraps `inner`, predicting with `model` (the controller's) and the plant's stepping.
    pub fn new(
        inner: Box<dyn Controller>,
        model: Model,
        opts: PredictorOptions,
    ) -> Result<Self, String> {
        opts.check()?;
        let n = model.nv;
        let mut stepping = opts.stepping;
        stepping.latency_steps = 0;
        stepping.check().map_err(|e| e.to_string())?;
        let predictor = Simulator::new(model, stepping);
        let ni = predictor.independent().len();
        let idle = (0..n)
            .filter(|k| !predictor.actuated().contains(k))
            .collect();
        let dt = stepping.dt;
        let name = inner.name().to_string();
        Ok(Self {
            inner,
            latency: opts.latency_steps,
            dt,
            alpha: 1.0 - (-2.0 * std::f64::consts::PI * opts.observer_hz * dt).exp(),
            in_flight: vec![vec![0.0; n]; opts.latency_steps],
            head: 0,
            primed: false,
            bias: vec![0.0; ni],
            one_step: vec![0.0; ni],
            have_one_step: false,
            q_pred: vec![0.0; n],
            qd_pred: vec![0.0; n],
            idle,
            fallbacks: 0,
            name,
            predictor,
        })
    }

    /// The latency it compensates (steps).
    pub fn latency_steps(&self) -> usize {
        self.latency
    }

    /// The current model-error estimate (generalized acceleration on the independent
    /// coordinates of the predictor).
    pub fn model_error_estimate(&self) -> &[f64] {
        &self.bias
    }

    /// Steps at which the prediction failed (a state the predictor refused or that diverged)
    /// and the law ran on the measured state instead.
    pub fn fallbacks(&self) -> usize {
        self.fallbacks
    }

    /// Records the command just sent (oldest slot out, newest in); the first command
    /// fills every slot (the plant was primed with it).
    fn record(&mut self, tau: &[f64]) {
        if self.latency == 0 {
            return;
        }
        let idle = &self.idle;
        let mut put = |slot: &mut Vec<f64>| {
            slot.copy_from_slice(tau);
            for &j in idle {
                slot[j] = 0.0;
            }
        };
        if !self.primed {
            self.in_flight.iter_mut().for_each(&mut put);
            self.primed = true;
        } else {
            put(&mut self.in_flight[self.head]);
            self.head = (self.head + 1) % self.latency;
        }
    }

    /// x̂_{k+L} into `q_pred`, `qd_pred`; `false` if the predictor failed.
    fn predict(&mut self, state: &RobotState) -> bool {
        let ind = self.predictor.independent();
        if self.have_one_step && self.alpha > 0.0 {
            for (j, &k) in ind.iter().enumerate() {
                // The innovation r = a_true − (a_model + b): the prediction included b.
                let r = (state.qd[k] - self.one_step[j]) / self.dt;
                self.bias[j] += self.alpha * r;
            }
        }
        self.have_one_step = false;
        if self.predictor.set_acceleration_bias(&self.bias).is_err()
            || self.predictor.reset(state.q, state.qd).is_err()
        {
            self.bias.fill(0.0);
            return false;
        }
        for i in 0..self.latency {
            let slot = (self.head + i) % self.latency;
            if self.predictor.step(&self.in_flight[slot]).is_err() {
                return false;
            }
            if i == 0 {
                let qd = self.predictor.qd();
                for (j, &k) in self.predictor.independent().iter().enumerate() {
                    self.one_step[j] = qd[k];
                }
            }
        }
        self.have_one_step = true;
        self.q_pred.copy_from_slice(self.predictor.q());
        self.qd_pred.copy_from_slice(self.predictor.qd());
        true
    }
}

impl Controller for LatencyCompensator {
    fn update(
        &mut self,
        state: &RobotState,
        tau: &mut [f64],
    ) -> Result<ControlStatus, ControlError> {
        if self.latency == 0 {
            return self.inner.update(state, tau);
        }
        let first = !self.primed;
        if first {
            // Before its first command the robot has been receiving (a plant is primed with)
            // the first command sent; the prediction of that first command assumes the law's
            // output at the measured state.
            let status = self.inner.update(state, tau)?;
            self.record(tau);
            if status.safe.is_some() {
                return Ok(status);
            }
        }
        let status = if self.predict(state) {
            let predicted = RobotState {
                t: state.t + self.latency as f64 * self.dt,
                q: &self.q_pred,
                qd: &self.qd_pred,
                wrench_ext: state.wrench_ext,
            };
            self.inner.update(&predicted, tau)?
        } else {
            self.fallbacks += 1;
            self.inner.update(state, tau)?
        };
        if first {
            self.primed = false;
        }
        self.record(tau);
        Ok(status)
    }

    fn name(&self) -> &str {
        &self.name
    }
    fn safety(&self) -> &Safety {
        self.inner.safety()
    }
    fn safety_mut(&mut self) -> &mut Safety {
        self.inner.safety_mut()
    }
    fn coordinates(&self) -> &[usize] {
        self.inner.coordinates()
    }
    fn safe_output(&mut self, q: &[f64], tau: &mut [f64], reason: SafeReason) -> ControlStatus {
        let status = self.inner.safe_output(q, tau, reason);
        // The next measurement is not one step after a prediction of this compensator.
        self.have_one_step = false;
        self.record(tau);
        status
    }
    fn task_wrench(&self) -> Option<Vec6> {
        self.inner.task_wrench()
    }
    fn task_error(&self) -> Option<Vec6> {
        self.inner.task_error()
    }
}
