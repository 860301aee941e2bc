//! The closed-loop laws allocate nothing per update: a counting global allocator around
//! updates at a moving state of the full MTM.
use ambf_control::trajectory::{CartesianHold, JointQuintic};
use ambf_control::*;
use ambf_spatial::{Se3, Vec6};
use ambf_test_support::alloc::{allocations, Counting};

#[global_allocator]
static A: Counting = Counting;

#[test]
fn closed_laws_do_not_allocate_per_update() {
    assert!(
        allocations(|| {
            std::hint::black_box(vec![0u8; 16]);
        }) >= 1
    );
    let m = ambf_test_support::models::shipped_arc("mtm");
    let n = m.nv;
    let view = ClosedView::new(m.clone()).unwrap();
    let act = view.actuated().to_vec();
    let q1: Vec<f64> = (0..n).map(|k| 0.1 * (k as f64).sin()).collect();
    let quintic = || {
        Box::new(JointQuintic {
            q0: m.neutral(),
            q1: q1.clone(),
            t0: 0.0,
            duration: 1.0,
        })
    };
    let tool = ToolFrame {
        link: n,
        placement: Se3::identity(),
    };
    let mut gains = CartesianImpedanceGains::new(&m, Vec6::repeat(100.0));
    gains.posture = Some(m.neutral());
    gains.posture_stiffness = vec![0.1; n];
    gains.posture_damping = vec![0.01; n];
    let mut controllers: Vec<Box<dyn Controller>> = vec![
        // The tree laws (loops cut) too.
        Box::new(GravityCompensation::new(m.clone())),
        Box::new(JointPd::new(m.clone(), quintic(), vec![1.0; n], vec![0.1; n]).unwrap()),
        Box::new(ComputedTorque::new(m.clone(), quintic(), vec![1.0; n], vec![0.1; n]).unwrap()),
        Box::new(
            CartesianImpedance::new(
                m.clone(),
                tool,
                TaskMode::Pose,
                Box::new(CartesianHold {
                    pose: Se3::identity(),
                }),
                gains.clone(),
            )
            .unwrap(),
        ),
        Box::new(GravityCompensation::closed(m.clone()).unwrap()),
        Box::new(ClosedGravityCompensation::new(m.clone())),
        Box::new(JointPd::closed(m.clone(), quintic(), vec![1.0; n], vec![0.1; n]).unwrap()),
        Box::new(JointImpedance::closed(m.clone(), quintic(), vec![1.0; n], vec![0.1; n]).unwrap()),
        Box::new(ComputedTorque::closed(m.clone(), quintic(), vec![1.0; n], vec![0.1; n]).unwrap()),
        Box::new(
            CartesianImpedance::closed(
                m.clone(),
                tool,
                TaskMode::Pose,
                Box::new(CartesianHold {
                    pose: Se3::identity(),
                }),
                gains,
            )
            .unwrap(),
        ),
    ];
    let mut q = m.neutral();
    let mut qd = vec![0.0; n];
    let mut tau = vec![0.0; n];
    for c in controllers.iter_mut() {
        let mut run = |steps: usize| {
            for s in 0..steps {
                let t = s as f64 * 1e-3;
                for (i, &k) in act.iter().enumerate() {
                    q[k] = 0.2 * (t + i as f64).sin();
                    qd[k] = 0.2 * (t + i as f64).cos();
                }
                let st = c
                    .update(
                        &RobotState {
                            t,
                            q: &q,
                            qd: &qd,
                            wrench_ext: None,
                        },
                        &mut tau,
                    )
                    .unwrap();
                assert_eq!(st.safe, None);
            }
        };
        run(2);
        let count = allocations(|| run(100));
        assert_eq!(count, 0, "{}: {count} allocations in 100 updates", c.name());
    }
}
