//! One control step of the Cartesian impedance law on the KUKA (target < 3 µs), one
//! simulated second of the KUKA under Cartesian impedance at 1 kHz (target < 5 ms), and one
//! step of the latency compensator around the law (KUKA and full MTM, L = 1 and 5; the
//! 1 kHz budget is 1 ms), and one simulated second of teleoperation (the closed MTM driving the
//! closed PSM).
use ambf_control::{Controller, RobotState};
use ambf_scenario::{build_controller, Scenario};
use ambf_simulation::{LatencyCompensator, PredictorOptions, Simulator, DEFAULT_OBSERVER_HZ};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;

fn scenario() -> Scenario {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/kuka_impedance_line.yaml");
    Scenario::load(&path).expect("the shipped scenario loads")
}

fn benches(c: &mut Criterion) {
    // criterion's plots draw text through the plotters font backend this crate selects.
    ambf_scenario::plot::register_fonts();
    let s = scenario();
    let n = s.model.nv;
    let mut ctrl = build_controller(&s).unwrap();
    let mut q = s.q0.clone();
    q[1] += 0.01;
    let qd = vec![0.1; n];
    let mut tau = vec![0.0; n];
    c.bench_function("kuka cartesian impedance: one control step", |b| {
        b.iter(|| {
            let st = RobotState {
                t: black_box(0.6),
                q: black_box(&q),
                qd: black_box(&qd),
                wrench_ext: None,
            };
            ctrl.update(&st, &mut tau).unwrap();
            black_box(&tau);
        })
    });

    // The bare loop (controller + simulator step, latency 1 in the simulator), no logging.
    let mut group = c.benchmark_group("kuka cartesian impedance closed loop");
    group.sample_size(20);
    group.bench_function("one simulated second at 1 kHz", |b| {
        let mut sim = Simulator::new((*s.model).clone(), s.sim);
        let mut ctrl = build_controller(&s).unwrap();
        let mut tau = vec![0.0; n];
        let mut qv = vec![0.0; n];
        let mut qdv = vec![0.0; n];
        b.iter(|| {
            sim.reset(&s.q0, &s.qd0).unwrap();
            for _ in 0..1000 {
                qv.copy_from_slice(sim.q());
                qdv.copy_from_slice(sim.qd());
                let st = RobotState {
                    t: sim.t(),
                    q: &qv,
                    qd: &qdv,
                    wrench_ext: None,
                };
                ctrl.update(&st, &mut tau).unwrap();
                sim.step(&tau).unwrap();
            }
            black_box(sim.q());
        })
    });
    // The same second through the scenario runner (with its per-step logging).
    group.bench_function("one simulated second at 1 kHz, runner with log", |b| {
        b.iter(|| {
            let r = ambf_scenario::run_scenario(
                s.clone(),
                &ambf_scenario::RunOptions {
                    duration: Some(1.0),
                    ..Default::default()
                },
            )
            .unwrap();
            black_box(r.summary.cartesian_rms);
        })
    });
    group.finish();

    // The latency compensator around the law (predict L steps, then the law), KUKA and the
    // full MTM, against the bare law on the same state.
    let mut group = c.benchmark_group("latency compensator: one control step");
    for file in [
        "kuka_impedance_push_latency.yaml",
        "mtm_full_line_compliant_z.yaml",
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(file);
        let s = Scenario::load(&path).expect("the shipped scenario loads");
        let arm = if file.starts_with("kuka") {
            "kuka"
        } else {
            "full mtm"
        };
        let n = s.model.nv;
        let mut sim = Simulator::new((*s.model).clone(), s.sim);
        sim.reset(&s.q0, &s.qd0).unwrap();
        let (q, qd) = (sim.q().to_vec(), sim.qd().to_vec());
        let mut tau = vec![0.0; n];
        let st = RobotState {
            t: 0.6,
            q: &q,
            qd: &qd,
            wrench_ext: None,
        };
        let mut bare = build_controller(&s).unwrap();
        group.bench_function(format!("{arm}: the law alone"), |b| {
            b.iter(|| {
                bare.update(black_box(&st), &mut tau).unwrap();
                black_box(&tau);
            })
        });
        for latency in [1, 5] {
            let mut stepping = s.sim;
            stepping.latency_steps = latency;
            let mut comp = LatencyCompensator::new(
                build_controller(&s).unwrap(),
                (*s.controller_model).clone(),
                PredictorOptions {
                    latency_steps: latency,
                    stepping,
                    observer_hz: DEFAULT_OBSERVER_HZ,
                },
            )
            .unwrap();
            comp.update(&st, &mut tau).unwrap();
            group.bench_function(format!("{arm}: predictor, L = {latency}"), |b| {
                b.iter(|| {
                    comp.update(black_box(&st), &mut tau).unwrap();
                    black_box(&tau);
                })
            });
        }
    }
    group.finish();

    // Teleoperation: the closed MTM driving the closed PSM (both arms' exact loops, servos,
    // the channel with its passivity tanks, the hand, and the logs), one simulated second;
    // the 1 kHz real-time budget is 1 s, the target 20 ms (50x real time).
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/teleoperation/free_motion.yaml");
    let tele = ambf_scenario::TeleopScenario::load_with(&path, &[]).expect("it loads");
    let opts = ambf_scenario::RunOptions {
        duration: Some(1.0),
        ..ambf_scenario::RunOptions::default()
    };
    let mut group = c.benchmark_group("teleoperation");
    group.sample_size(10);
    group.bench_function(
        "closed MTM + closed PSM: one simulated second at 1 kHz",
        |b| {
            b.iter(|| {
                black_box(
                    ambf_scenario::run_teleoperation(&tele, &opts)
                        .unwrap()
                        .summary
                        .steps,
                )
            })
        },
    );
    group.finish();
}

criterion_group!(loop_benches, benches);
criterion_main!(loop_benches);
