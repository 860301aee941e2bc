//! The solver-aware gravity compensation (`ambf_solver_iterations`) allocates nothing per
//! update once running, on the KUKA and on the closed MTM: the holding efforts reuse their
//! buffers and, while it converges, the last Newton factorisation.
use ambf_control::trajectory::{JointHold, Reference};
use ambf_control::{ControllerSpec, Loops, RobotState};
use ambf_test_support::alloc::{allocations, Counting};

#[global_allocator]
static A: Counting = Counting;

#[test]
fn the_solver_aware_gravity_compensation_does_not_allocate_per_update() {
    assert!(
        allocations(|| {
            std::hint::black_box(vec![0u8; 16]);
        }) >= 1
    );
    for (name, loops) in [("kuka", Loops::Cut), ("mtm", Loops::Closed)] {
        let m = ambf_test_support::models::shipped_arc(name);
        let n = m.nv;
        let spec = ControllerSpec::GravityCompensation {
            friction: None,
            ambf_solver_iterations: Some(10),
        };
        let hold = Reference::JointHold(JointHold { q: m.neutral() });
        let mut law = spec.build(m.clone(), loops, &hold, None).unwrap();
        let qd = vec![0.0; n];
        let mut tau = vec![0.0; n];
        let mut q = m.neutral();
        // The first calls build and factorise; then a slowly moving pose.
        for k in 0..5 {
            q[0] = 1e-5 * k as f64;
            let s = RobotState {
                t: 0.0,
                q: &q,
                qd: &qd,
                wrench_ext: None,
            };
            law.update(&s, &mut tau).unwrap();
        }
        let count = allocations(|| {
            for k in 5..50 {
                q[0] = 1e-5 * k as f64;
                let s = RobotState {
                    t: 1e-3 * k as f64,
                    q: &q,
                    qd: &qd,
                    wrench_ext: None,
                };
                law.update(&s, &mut tau).unwrap();
            }
        });
        assert_eq!(count, 0, "{name}: {count} allocations in 45 updates");
        assert!(
            tau.iter().any(|x| x.abs() > 1e-3),
            "{name}: efforts {tau:?}"
        );
    }
}
