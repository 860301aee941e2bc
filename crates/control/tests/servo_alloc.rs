//! The CRTK arm allocates nothing per control step, in every servo mode and while homing, on
//! the tree (KUKA) and on the closed full MTM: a counting global allocator around updates at
//! a moving state, with the setpoint commands of a client in between.
use ambf_control::*;
use ambf_spatial::{Se3, Vec6};
use ambf_test_support::alloc::{allocations, Counting};

#[global_allocator]
static A: Counting = Counting;

#[test]
fn the_servo_arm_does_not_allocate_per_step() {
    assert!(
        allocations(|| {
            std::hint::black_box(vec![0u8; 16]);
        }) >= 1
    );
    for (name, loops) in [("kuka", Loops::Cut), ("mtm", Loops::Closed)] {
        let m = ambf_test_support::models::shipped_arc(name);
        let n = m.nv;
        let b = &m.bodies[m.default_tool_body()];
        let tool = ToolFrame {
            link: b.link,
            placement: b.body_placement,
        };
        let home = m.neutral();
        let gains = ServoGains::for_loops(&m, loops, &tool, &home, 5.0).unwrap();
        let mut arm = ServoArm::new(m.clone(), loops, tool, gains, home.clone()).unwrap();
        arm.set_gravity_compensation(true);
        let q: Vec<f64> = (0..n).map(|k| home[k] + 0.01 * (k as f64).sin()).collect();
        let qd = vec![0.05; n];
        let mut tau = vec![0.0; n];
        let effort = vec![0.1; n];
        let pose = Se3::from_translation(ambf_spatial::Vec3::new(0.1, 0.0, 0.2));
        arm.command(StateCommand::Home, &q);
        let mut t = 0.0;
        let mut step = |arm: &mut ServoArm, t: &mut f64| {
            let s = RobotState {
                t: *t,
                q: &q,
                qd: &qd,
                wrench_ext: None,
            };
            arm.update(&s, &mut tau).unwrap();
            *t += 1e-3;
        };
        // The first update of each mode may size nothing either: count from the start.
        let count = allocations(|| {
            for _ in 0..50 {
                step(&mut arm, &mut t); // homing (busy)
            }
            let _ = arm.servo_jf(&effort); // refused while homing: no allocation either
        });
        assert_eq!(count, 0, "{name}: {count} allocations homing");
        // Finish homing at home, at rest.
        let s = RobotState {
            t: 100.0,
            q: &home,
            qd: &vec![0.0; n],
            wrench_ext: None,
        };
        let mut tau_home = vec![0.0; n];
        arm.update(&s, &mut tau_home).unwrap();
        assert!(arm.is_homed(), "{name}");
        let count = allocations(|| {
            arm.command(StateCommand::Pause, &q);
            arm.command(StateCommand::Resume, &q);
            arm.servo_jf(&effort).unwrap();
            for _ in 0..20 {
                step(&mut arm, &mut t);
            }
            arm.servo_jp(&home, None).unwrap();
            for _ in 0..20 {
                step(&mut arm, &mut t);
            }
            arm.servo_cp(pose).unwrap();
            for _ in 0..20 {
                step(&mut arm, &mut t);
            }
            for frame in [WrenchFrame::Spatial, WrenchFrame::Body] {
                arm.servo_cf(Vec6::repeat(0.5), frame, &q).unwrap();
                for _ in 0..20 {
                    step(&mut arm, &mut t);
                }
            }
        });
        assert_eq!(count, 0, "{name}: {count} allocations in the servo modes");
    }
}
