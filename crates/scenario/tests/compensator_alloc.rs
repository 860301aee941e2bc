//! The compensated control step allocates nothing: the latency compensator (prediction over
//! the commands in flight, observer, the law on the prediction) and the gain-scaled law,
//! on the KUKA and the full MTM, under a counting global allocator.
use ambf_control::{Controller, FeedbackScaled, RobotState};
use ambf_scenario::{build_controller, Scenario};
use ambf_simulation::{LatencyCompensator, PredictorOptions, Simulator, DEFAULT_OBSERVER_HZ};
use ambf_test_support::alloc::{allocations, Counting};
use std::path::Path;

#[global_allocator]
static A: Counting = Counting;

fn scenario(file: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(file);
    Scenario::load(&path).expect("the shipped scenario loads")
}

#[test]
fn compensated_steps_do_not_allocate() {
    assert!(
        allocations(|| {
            std::hint::black_box(vec![0u8; 16]);
        }) >= 1,
        "the counter counts"
    );
    for file in [
        "kuka_impedance_push_latency.yaml",
        "mtm_full_line_compliant_z.yaml",
    ] {
        let s = scenario(file);
        let n = s.model.nv;
        for latency in [1, 5] {
            let mut stepping = s.sim;
            stepping.latency_steps = latency;
            let mut plant = Simulator::new((*s.model).clone(), stepping);
            plant.reset(&s.q0, &s.qd0).unwrap();
            let mut law = LatencyCompensator::new(
                build_controller(&s).unwrap(),
                (*s.controller_model).clone(),
                PredictorOptions {
                    latency_steps: latency,
                    stepping,
                    observer_hz: DEFAULT_OBSERVER_HZ,
                },
            )
            .unwrap();
            let (mut q, mut qd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let mut step = |law: &mut LatencyCompensator, plant: &mut Simulator| {
                q.copy_from_slice(plant.q());
                qd.copy_from_slice(plant.qd());
                let st = RobotState {
                    t: plant.t(),
                    q: &q,
                    qd: &qd,
                    wrench_ext: None,
                };
                law.update(&st, &mut tau).unwrap();
                plant.step(&tau).unwrap();
            };
            step(&mut law, &mut plant);
            let count = allocations(|| {
                for _ in 0..200 {
                    step(&mut law, &mut plant);
                }
            });
            assert_eq!(
                count, 0,
                "{file}, L = {latency}: {count} allocations in 200 steps"
            );
            assert_eq!(law.fallbacks(), 0, "{file}: the predictor never failed");
        }
        // The gain-scaled law.
        let mut scaled = FeedbackScaled::new(
            build_controller(&s).unwrap(),
            s.gravity_law().unwrap(),
            0.5,
            n,
        )
        .unwrap();
        let mut tau = vec![0.0; n];
        let st = RobotState {
            t: 0.1,
            q: &s.q0,
            qd: &s.qd0,
            wrench_ext: None,
        };
        scaled.update(&st, &mut tau).unwrap();
        let count = allocations(|| {
            for _ in 0..200 {
                scaled.update(&st, &mut tau).unwrap();
            }
        });
        assert_eq!(count, 0, "{file}: gain scaling: {count} allocations");
    }
}
