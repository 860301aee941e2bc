//! What the two ROS plants (AMBF's and CRTK's) share about their link: the record of what it
//! did, how current a measurement is, and the pacing of a free-running loop.
use crate::stats::LatencyHistogram;
use ambf_model::JointMap;
use ambf_simulation::Freshness;
use roslibrust::codegen::Time;
use std::fmt::Write as _;
use std::time::{Duration, Instant, SystemTime};

/// What the link did over a run.
#[derive(Clone, Default)]
pub struct LinkReport {
    /// Control periods commanded.
    pub cycles: u64,
    /// Periods with no new state (free-running) or no state within the timeout (lock-step).
    pub missed: u64,
    /// Periods the measurement was missing (fault or timeout).
    pub missing: u64,
    /// Times AMBF's step counter went back (a restart or a reset).
    pub restarts: u64,
    /// State received → command sent (our share of the cycle, controller included).
    pub state_to_command: LatencyHistogram,
    /// Lock-step: clock toggled → the new state received (AMBF's share).
    pub round_trip: LatencyHistogram,
    /// The bridge's own share of a period: the command filled in, serialised and queued,
    /// and the new state decoded and copied into model order.
    pub bridge: LatencyHistogram,
    /// The first message of each kind of fault, with how often it occurred.
    pub faults: Vec<(String, u64)>,
}

impl LinkReport {
    pub(crate) fn fault(&mut self, kind: &str, message: impl FnOnce() -> String) {
        if let Some(f) = self.faults.iter_mut().find(|(m, _)| m.starts_with(kind)) {
            f.1 += 1;
        } else if self.faults.len() < 16 {
            self.faults.push((format!("{kind}: {}", message()), 1));
        }
    }
}

impl LinkReport {
    /// The summary's `plant link` lines: periods, missed and missing states, the latencies
    /// (with `round_trip`, lock-step's clock-to-state line), restarts and faults.
    pub(crate) fn describe(&self, round_trip: bool, restarts: &str) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "{} periods, {} without a new state, {} with the state missing (safe output)",
            self.cycles, self.missed, self.missing
        );
        let _ = write!(
            s,
            "\nstate received -> command sent: {}",
            self.state_to_command
        );
        if round_trip {
            let _ = write!(s, "\nclock toggled -> new state: {}", self.round_trip);
        }
        let _ = write!(s, "\nthe bridge's own share: {}", self.bridge);
        if self.restarts > 0 {
            let _ = write!(s, "\n{restarts} {} times", self.restarts);
        }
        for (m, count) in &self.faults {
            let _ = write!(s, "\nfault ({count}x): {m}");
        }
        s
    }
}

/// How current the latest state is: missing after a fault, before the first state and once
/// older than `timeout`; fresh when new since the last command; stale otherwise. A missing
/// state is counted in `report`.
pub(crate) fn freshness(
    received_at: Option<Instant>,
    fresh: bool,
    fault: bool,
    timeout: Duration,
    report: &mut LinkReport,
) -> Freshness {
    let f = match received_at {
        _ if fault => Freshness::Missing,
        None => Freshness::Missing,
        Some(_) if fresh => Freshness::Fresh,
        Some(at) if at.elapsed() > timeout => Freshness::Missing,
        Some(at) => Freshness::Stale {
            age: at.elapsed().as_secs_f64(),
        },
    };
    if f == Freshness::Missing {
        report.missing += 1;
    }
    f
}

/// Whether a peer's joint state fits the run's joint map: the same names (`peer` says who
/// lists them now, e.g. "AMBF lists", `hint` what a change may mean), one position and one
/// velocity per name, every value finite. What does not fit is counted as a fault (the first
/// message of each kind kept).
pub(crate) fn joint_state_fits<T: Copy + Into<f64>>(
    map: &JointMap,
    names: &[String],
    positions: &[T],
    velocities: &[T],
    report: &mut LinkReport,
    peer: &str,
    hint: &str,
) -> bool {
    if !map.matches(names) {
        let (now, was) = (names.join(", "), map.names().join(", "));
        report.fault("joint list", || {
            format!("{peer} [{now}], the run began with [{was}]{hint}")
        });
        return false;
    }
    let n = map.len();
    if positions.len() != n || velocities.len() != n {
        let (p, v) = (positions.len(), velocities.len());
        report.fault("joint count", || {
            format!("{n} joint names but {p} positions and {v} velocities")
        });
        return false;
    }
    let finite = |x: T| x.into().is_finite();
    if let Some(k) = (0..n).find(|&k| !(finite(positions[k]) && finite(velocities[k]))) {
        let name = &map.names()[k];
        report.fault("non-finite state", || format!("joint {name} is not finite"));
        return false;
    }
    true
}

/// The oldest state (s) a link's law acts on: `max_state_age` if given, else ten periods,
/// and never older than the state timeout.
pub(crate) fn max_state_age(given: Option<f64>, period: f64, timeout: Duration) -> f64 {
    given.unwrap_or(10.0 * period).min(timeout.as_secs_f64())
}

/// A free-running loop's schedule: each period ends one period after the previous one's end,
/// or one period from now when the loop has fallen more than a period behind.
#[derive(Default)]
pub(crate) struct Deadline(Option<Instant>);

impl Deadline {
    /// Sleeps until the end of this period.
    pub(crate) fn wait(&mut self, period: Duration) {
        let now = Instant::now();
        let next = self.0.map_or(now + period, |d| d + period);
        let next = if next + period < now {
            now + period
        } else {
            next
        };
        self.0 = Some(next);
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
}

/// Wall-clock time as a ROS stamp.
pub(crate) fn now_stamp() -> Time {
    let d = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .unwrap_or_default();
    Time {
        secs: d.as_secs() as i32,
        nsecs: d.subsec_nanos() as i32,
    }
}
