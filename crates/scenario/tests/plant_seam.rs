//! The plant seam is real: the runner drives a plant that is not the simulator — a replay of
//! recorded states — and gives the same commands, completes a partial measurement from the
//! loop closure, and answers stale or missing measurements with the flagged safe output.
use ambf_algorithms::{actuated_gravity, gravity, solve_closure, Data, LoopData};
use ambf_model::Model;
use ambf_scenario::{run_scenario, Prepared, RunOptions, RunResult, Scenario};
use ambf_simulation::{Freshness, Measurement, Plant, PlantError};
use std::path::{Path, PathBuf};

fn scenario(name: &str, duration: f64) -> Scenario {
    let p: PathBuf =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{name}.yaml"));
    let o = [("duration".to_string(), duration.to_string())];
    Scenario::load_with(&p, &o).unwrap_or_else(|e| panic!("{e}"))
}

/// A plant that replays recorded states, row by row, and keeps the commands it is sent.
struct Replay {
    model: Model,
    dt: f64,
    /// The command latency of the run it replays (the loop compensates it the same way).
    latency: usize,
    actuated: Vec<usize>,
    /// Recorded (t, q, q̇) per row.
    rows: Vec<(f64, Vec<f64>, Vec<f64>)>,
    /// The joints it does not report (their entries are NaN), and the rows it reports as
    /// stale or missing.
    hidden: Vec<usize>,
    stale: std::ops::Range<usize>,
    missing: std::ops::Range<usize>,
    k: usize,
    q: Vec<f64>,
    qd: Vec<f64>,
    held: Option<Vec<f64>>,
    sent: Vec<Vec<f64>>,
    /// The step at which the operator stops the plant (Ctrl-C), if any.
    interrupt_at: Option<usize>,
}

impl Replay {
    fn of(run: &RunResult, s: &Scenario) -> Replay {
        let (log, c) = (&run.log, &run.log.cols);
        let n = c.n;
        let rows = (0..log.rows())
            .map(|r| {
                let q = (0..n).map(|k| log.get(r, c.q(k))).collect();
                let qd = (0..n).map(|k| log.get(r, c.qd(k))).collect();
                (log.get(r, 0), q, qd)
            })
            .collect();
        let actuated = if s.sim.loops.is_closed() {
            LoopData::new(&s.model).actuated
        } else {
            (0..n).collect()
        };
        Replay {
            model: (*s.model).clone(),
            dt: s.sim.dt,
            latency: s.sim.latency_steps,
            actuated,
            rows,
            hidden: Vec::new(),
            stale: 0..0,
            missing: 0..0,
            k: 0,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            held: None,
            sent: Vec::new(),
            interrupt_at: None,
        }
    }
}

impl Plant for Replay {
    fn describe(&self) -> String {
        "replay of a recorded run".into()
    }
    fn model(&self) -> &Model {
        &self.model
    }
    fn period(&self) -> f64 {
        self.dt
    }
    fn latency_steps(&self) -> usize {
        self.latency
    }
    fn actuated(&self) -> &[usize] {
        &self.actuated
    }
    fn measure(&mut self) -> Result<Measurement<'_>, PlantError> {
        let (t, q, qd) = &self.rows[self.k];
        self.q.copy_from_slice(q);
        self.qd.copy_from_slice(qd);
        for &j in &self.hidden {
            (self.q[j], self.qd[j]) = (f64::NAN, f64::NAN);
        }
        let freshness = if self.missing.contains(&self.k) {
            Freshness::Missing
        } else if self.stale.contains(&self.k) {
            Freshness::Stale {
                age: 10.0 * self.dt,
            }
        } else {
            Freshness::Fresh
        };
        Ok(Measurement {
            t: *t,
            q: &self.q,
            qd: &self.qd,
            unmeasured: &self.hidden,
            freshness,
        })
    }
    fn hold(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        self.held = Some(tau.to_vec());
        Ok(())
    }
    fn step(&mut self, tau: &[f64]) -> Result<(), PlantError> {
        if self.interrupt_at == Some(self.k) {
            return Err(PlantError::Interrupted(format!("Ctrl-C at row {}", self.k)));
        }
        self.sent.push(tau.to_vec());
        self.k += 1;
        Ok(())
    }
}

/// |a − b|, with NaN as infinitely far (so that a max over differences cannot skip it).
fn dist(a: f64, b: f64) -> f64 {
    let d = (a - b).abs();
    if d.is_nan() {
        f64::INFINITY
    } else {
        d
    }
}

fn taus(r: &RunResult) -> Vec<Vec<f64>> {
    let c = &r.log.cols;
    (0..r.log.rows())
        .map(|row| (0..c.n).map(|k| r.log.get(row, c.tau(k))).collect())
        .collect()
}

/// The same measurements give the same commands, whichever plant delivers them: the KUKA's
/// Cartesian line and the closed MTM's line, replayed from the simulator's own run.
#[test]
fn a_replayed_run_gets_the_simulated_runs_commands() {
    for name in ["kuka_impedance_line", "mtm_full_line_compliant_z"] {
        let s = scenario(name, 1.5);
        let sim_run = run_scenario(s.clone(), &RunOptions::default()).unwrap();
        let replay = Replay::of(&sim_run, &s);
        let opts = RunOptions::default();
        let prepared = Prepared::with_plant(s, replay, &opts).unwrap();
        let replayed = prepared.run(&opts).unwrap();
        let (a, b) = (taus(&sim_run), taus(&replayed));
        assert_eq!(a.len(), 1500, "{name}");
        assert_eq!(a, b, "{name}: the commands differ");
        // The commands moved the robot: the line is tracked, not held.
        let peak = a.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
        assert!(peak > 0.05, "{name}: efforts {peak}");
        assert_eq!(replayed.summary.safe_steps, 0, "{name}");
    }
}

/// AMBF does not publish a closed arm's passive joints: the runner completes them from the
/// loop closure (warm-started at its last estimate), and the law's commands are those of the
/// fully measured run.
#[test]
fn unmeasured_passive_joints_are_closed_from_the_measured_ones() {
    let s = scenario("mtm_full_line_compliant_z", 1.2);
    let sim_run = run_scenario(s.clone(), &RunOptions::default()).unwrap();
    let mut replay = Replay::of(&sim_run, &s);
    replay.hidden = LoopData::new(&s.model).passive;
    assert!(!replay.hidden.is_empty());
    let hidden = replay.hidden.clone();
    let opts = RunOptions::default();
    let partial = Prepared::with_plant(s, replay, &opts)
        .unwrap()
        .run(&opts)
        .unwrap();
    assert_eq!(partial.summary.safe_steps, 0);
    let c = &sim_run.log.cols;
    let (mut dq, mut dtau) = (0.0_f64, 0.0_f64);
    for r in 0..sim_run.log.rows() {
        for &k in &hidden {
            dq = dq.max(dist(partial.log.get(r, c.q(k)), sim_run.log.get(r, c.q(k))));
            dq = dq.max(dist(
                partial.log.get(r, c.qd(k)),
                sim_run.log.get(r, c.qd(k)),
            ));
        }
        for k in 0..c.n {
            dtau = dtau.max(dist(
                partial.log.get(r, c.tau(k)),
                sim_run.log.get(r, c.tau(k)),
            ));
        }
    }
    println!("passive joints completed: max |Δq|, |Δq̇| {dq:.2e}, max |Δτ| {dtau:.2e}");
    assert!(dq < 1e-9, "{dq:e}");
    assert!(dtau < 1e-8, "{dtau:e}");
}

/// A stale or missing measurement gives the safe output — gravity compensation at the last
/// usable configuration, g(q) computed here by the algorithms layer — flagged in the log;
/// a fresh one gives the law again.
#[test]
fn stale_and_missing_measurements_give_the_flagged_safe_output() {
    for name in ["kuka_impedance_line", "mtm_full_line_compliant_z"] {
        let s = scenario(name, 0.5);
        let sim_run = run_scenario(s.clone(), &RunOptions::default()).unwrap();
        let mut replay = Replay::of(&sim_run, &s);
        replay.stale = 100..110;
        replay.missing = 200..205;
        let model = s.model.clone();
        let closed = s.sim.loops.is_closed();
        let opts = RunOptions::default();
        let r = Prepared::with_plant(s, replay, &opts)
            .unwrap()
            .run(&opts)
            .unwrap();
        let c = &r.log.cols;
        let safe = |row: usize| r.log.get(row, c.safe()) == 1.0;
        assert_eq!(r.summary.safe_steps, 15, "{name}");
        assert!((100..110).chain(200..205).all(safe), "{name}");
        assert!(
            !safe(99) && !safe(110) && !safe(199) && !safe(205),
            "{name}"
        );
        let mut data = Data::new(&model);
        let mut ld = LoopData::new(&model);
        for row in [100, 109, 200, 204] {
            // The configuration the safe output was computed at: the row's own while stale
            // (the values are old, not unknown), the last usable one while missing.
            let at = if row >= 200 { 199 } else { row };
            let mut q: Vec<f64> = (0..c.n).map(|k| r.log.get(at, c.q(k))).collect();
            let tau: Vec<f64> = (0..c.n).map(|k| r.log.get(row, c.tau(k))).collect();
            let expected: Vec<f64> = if closed {
                solve_closure(&model, &mut data, &mut ld, &mut q, 1e-12, 50).unwrap();
                let ga = actuated_gravity(&model, &mut data, &mut ld, &q)
                    .unwrap()
                    .clone();
                let mut full = vec![0.0; c.n];
                for (i, &k) in ld.actuated.iter().enumerate() {
                    full[k] = ga[i];
                }
                full
            } else {
                gravity(&model, &mut data, &q).unwrap().as_slice().to_vec()
            };
            let err = tau
                .iter()
                .zip(&expected)
                .fold(0.0_f64, |m, (a, b)| m.max(dist(*a, *b)));
            assert!(err < 1e-9, "{name} row {row}: |τ − g| = {err:e}");
            assert!(
                expected.iter().any(|g| g.abs() > 0.05),
                "{name}: gravity is on"
            );
        }
    }
}

/// A plant whose joints are not the scenario model's is refused, naming both.
#[test]
fn a_plant_of_another_robot_is_refused() {
    let kuka = scenario("kuka_impedance_line", 0.1);
    let mtm = scenario("mtm_full_line_compliant_z", 0.1);
    let mtm_run = run_scenario(mtm.clone(), &RunOptions::default()).unwrap();
    let replay = Replay::of(&mtm_run, &mtm);
    let e = Prepared::with_plant(kuka, replay, &RunOptions::default())
        .err()
        .expect("an MTM plant for a KUKA scenario");
    let m = e.to_string();
    assert!(
        m.contains("replay of a recorded run") && m.contains("link1-link2"),
        "{m}"
    );
}

/// An operator's stop ends the run where it is: the rows measured so far are kept (the last
/// one's command was not sent), and the summary says why the run is short.
#[test]
fn an_interrupted_plant_ends_the_run_and_keeps_its_rows() {
    let s = scenario("kuka_gravity_hold", 0.5);
    let reference = run_scenario(s.clone(), &RunOptions::default()).unwrap();
    let mut replay = Replay::of(&reference, &s);
    replay.interrupt_at = Some(100);
    let r = Prepared::with_plant(s, replay, &RunOptions::default())
        .unwrap()
        .run(&RunOptions::default())
        .unwrap();
    assert_eq!(
        r.log.rows(),
        101,
        "rows 0..=100: row 100 was measured, its step refused"
    );
    assert_eq!(r.summary.steps, 101);
    let why = r
        .summary
        .stopped_early
        .as_deref()
        .expect("the summary says it stopped");
    assert!(why.contains("Ctrl-C at row 100"), "{why}");
    assert!(r.summary.to_string().contains("stopped early"));
    // Up to the stop, the same commands as the uninterrupted run.
    assert_eq!(taus(&r)[..100], taus(&reference)[..100]);
}
