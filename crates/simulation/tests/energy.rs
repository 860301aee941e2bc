//! Energy conservation of the undamped KUKA with RK4 at 1 ms.
mod common;
use ambf_simulation::{Integrator, SimOptions, Simulator};

/// Free, undamped KUKA (gravity −9.81 z, no limits, no latency), RK4 at 1 ms for 10 s from a
/// non-trivial pose with velocity (the arm swinging about its hanging configuration, joint
/// speeds up to ~30 rad/s): T + V stays within 1e-6 of its initial value, relative. Measured:
/// 3.4e-10. The error is RK4's O(h⁴): started upright instead (q₂ = −0.7) the light wrist
/// spins up to 180 rad/s and the drift reaches 2.2e-6, falling 16× per halving of dt.
#[test]
fn rk4_conserves_energy_of_the_free_kuka() {
    let model = common::kuka();
    let mut sim = Simulator::new(model, SimOptions::ideal(Integrator::Rk4));
    let q0 = [0.4, 2.9, 0.3, 0.4, -0.5, 0.3, 0.2];
    let qd0 = [0.3, -0.2, 0.4, 0.1, -0.3, 0.2, 0.5];
    sim.reset(&q0, &qd0).unwrap();
    let e0 = sim.energy();
    let zero = [0.0; 7];
    let mut worst = 0.0f64;
    for k in 0..10_000 {
        sim.step(&zero).unwrap();
        if k % 100 == 99 {
            worst = worst.max((sim.energy() - e0).abs());
        }
    }
    assert!((sim.t() - 10.0).abs() < 1e-9);
    let rel = worst / e0.abs();
    println!("E0 = {e0:.6} J, max |E − E0| over 10 s = {worst:.3e} J, relative {rel:.3e}");
    assert!(rel < 1e-6, "relative drift {rel}");
}

/// The same case with semi-implicit Euler drifts far more (the reason for RK4 in this check).
#[test]
fn semi_implicit_euler_energy_error_is_bounded_but_larger() {
    let model = common::kuka();
    let mut sim = Simulator::new(model, SimOptions::ideal(Integrator::SemiImplicitEuler));
    sim.reset(
        &[0.4, 2.9, 0.3, 0.4, -0.5, 0.3, 0.2],
        &[0.3, -0.2, 0.4, 0.1, -0.3, 0.2, 0.5],
    )
    .unwrap();
    let e0 = sim.energy();
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        sim.step(&[0.0; 7]).unwrap();
        worst = worst.max((sim.energy() - e0).abs());
    }
    let rel = worst / e0.abs();
    println!("semi-implicit Euler, 1 s: relative energy error {rel:.3e}");
    assert!(rel < 1e-2 && rel > 1e-6);
}
