//! `step` allocates nothing: a counting global allocator around every configuration
//! (both integrators, general damping, latency, limits, disturbances, obstacles).
mod common;
use ambf_simulation::{
    Disturbance, Integrator, LoopMode, Obstacle, SimOptions, Simulator, SoftClosure,
};
use ambf_spatial::{Se3, Vec3};
use ambf_test_support::alloc::{allocations, Counting};

#[global_allocator]
static A: Counting = Counting;

#[test]
fn step_does_not_allocate() {
    // The counter works.
    assert!(
        allocations(|| {
            std::hint::black_box(vec![0u8; 16]);
        }) >= 1
    );
    for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
        let mut model = common::kuka();
        model.bodies[3].damping_angular = 0.5; // general damping path
        let mut sim = Simulator::new(
            model,
            SimOptions {
                integrator,
                latency_steps: 2,
                ..SimOptions::default()
            },
        );
        sim.add_disturbance(Disturbance::force(7, Vec3::zeros(), Vec3::x(), 0.0, 1.0))
            .unwrap();
        sim.add_obstacle(
            Obstacle::plane(Vec3::new(0.0, 0.0, -0.5), Vec3::z(), 1e4, 10.0)
                .with_probe(7, Vec3::zeros())
                .with_friction(1.0),
        )
        .unwrap();
        sim.add_obstacle(
            Obstacle::cuboid(Se3::identity(), Vec3::new(0.3, 0.3, 0.3), 1e4, 10.0)
                .with_probe(5, Vec3::zeros()),
        )
        .unwrap();
        let tau = [0.1; 7];
        sim.step(&tau).unwrap();
        let n = allocations(|| {
            for _ in 0..200 {
                let r = sim.step(&tau).unwrap();
                std::hint::black_box(r.contacts);
            }
            std::hint::black_box(sim.energy());
            std::hint::black_box(sim.sensor_wrench(7, &Se3::identity()).unwrap());
        });
        assert_eq!(n, 0, "{integrator:?}: {n} allocations in 200 steps");
    }
}

/// The loop modes too: the exact closure (solve, G, constrained dynamics, the damping
/// projection with unequal factors) and the soft closure's impulse, on the full MTM and PSM.
#[test]
fn closed_loop_steps_do_not_allocate() {
    for name in ["mtm", "psm"] {
        for loops in [LoopMode::Exact, LoopMode::Soft(SoftClosure::default())] {
            for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
                let mut model = common::arm(name);
                model.bodies[3].damping_angular = 0.5; // general damping path
                let n = model.nv;
                let mut sim = Simulator::new(
                    model,
                    SimOptions {
                        integrator,
                        loops,
                        ..SimOptions::default()
                    },
                );
                sim.add_disturbance(Disturbance::force(3, Vec3::zeros(), Vec3::x(), 0.0, 1.0))
                    .unwrap();
                let tau = vec![0.01; n];
                sim.step(&tau).unwrap();
                let count = allocations(|| {
                    for _ in 0..50 {
                        std::hint::black_box(sim.step(&tau).unwrap().t);
                    }
                    std::hint::black_box(sim.closure_residual());
                });
                assert_eq!(
                    count, 0,
                    "{name} {loops:?} {integrator:?}: {count} allocations"
                );
            }
        }
    }
}
