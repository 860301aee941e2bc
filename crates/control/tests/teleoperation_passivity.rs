//! The time-domain passivity layer on the classic test of a delayed force-reflecting
//! teleoperator: a one-axis master held by the operator's hand (a spring and damper to a
//! scripted motion) drives a one-axis slave through a PD coupling; the slave meets a stiff
//! wall; the slave's coupling force is reflected to the master. Both links are delayed.
//!
//! The two-port's energy is summed here, independently of the passivity layer's own books, as
//! the work the held forces did under the integrator, f_k (x_{k+1} − x_k), and as the sampled
//! power f_k·v_k dt of Hannaford & Ryu's observer. Checked:
//! - with the passivity layer, the two-port (channel, coupling, force reflection) never gives
//!   out more energy than it took in, at any step, for 0–5 steps of delay on each link; the
//!   contact settles, and the force felt at the master is the wall's;
//! - without it, the same contact at 5 steps goes unstable (the negative control), while at
//!   0 steps it is stable.
use ambf_control::teleoperation::{DelayLine, EnergyTank};

const DT: f64 = 1e-3;
/// Master (with the hand's mass), slave (kg).
const M_MASTER: f64 = 0.8;
const M_SLAVE: f64 = 0.2;
/// The coupling PD (N/m, N·s/m).
const KP: f64 = 2000.0;
const KD: f64 = 5.0;
/// The hand's grip: stiffness and damping to the scripted motion.
const K_HAND: f64 = 300.0;
const B_HAND: f64 = 2.0;
/// The energy tanks: cap (J) and the share of the level sent each step.
const TANK_CAP: f64 = 0.05;
const TANK_SHARE: f64 = 0.1;
/// The wall: position (m) and stiffness (N/m).
const X_WALL: f64 = 0.05;
const K_WALL: f64 = 20_000.0;

/// The scripted hand motion: a quintic from 0 to 0.08 m (past the wall) over 1 s, then held.
fn hand(t: f64) -> (f64, f64) {
    let s = (t / 1.0).clamp(0.0, 1.0);
    let p = 10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5);
    let dp = if t < 1.0 {
        30.0 * s.powi(2) - 60.0 * s.powi(3) + 30.0 * s.powi(4)
    } else {
        0.0
    };
    (0.08 * p, 0.08 * dp)
}

struct Outcome {
    /// The largest net energy the two-port gave out, over the run (J, sampled power).
    worst_net_output: f64,
    /// The same as the work of the held forces under the integrator (J).
    worst_net_work: f64,
    /// The net energy of the passivity layer's own booking at the end (J).
    booked_net_output: f64,
    /// The energy exchanged through the ports (sum of |work|, J).
    exchanged: f64,
    /// The largest |x_s − x_s,final| over the last second (m).
    late_motion: f64,
    /// The largest |x_s| over the run (m).
    peak: f64,
    /// The energy the passivity controllers dissipated (J).
    dissipated: f64,
    /// The wall's force on the slave and the force felt at the master, averaged over the last
    /// half second (N).
    wall_force: f64,
    master_force: f64,
}

/// `mobility`: whether the tanks know the two masses' mobilities (1/m).
fn run(delay_ms: usize, delay_sm: usize, passivity: bool, mobility: bool, seconds: f64) -> Outcome {
    let steps = (seconds / DT).round() as usize;
    // Master → slave: x_m, v_m, the master's input energy. Slave → master: f_s, its input energy.
    let mut m2s = DelayLine::new(delay_ms, &[0.0, 0.0, 0.0]);
    let mut s2m = DelayLine::new(delay_sm, &[0.0, 0.0]);
    let mut port_m = EnergyTank::new(TANK_CAP, TANK_SHARE);
    let mut port_s = EnergyTank::new(TANK_CAP, TANK_SHARE);
    let (mut packet_m, mut packet_s) = (0.0, 0.0);
    let (mut xm, mut vm, mut xs, mut vs) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut energy, mut exchanged, mut worst) = (0.0f64, 0.0f64, 0.0f64);
    let (mut work, mut worst_work) = (0.0f64, 0.0f64);
    let mut felt = Vec::with_capacity(steps);
    let mut history = Vec::with_capacity(steps);
    let mut peak = 0.0f64;
    let mut f_wall;
    for k in 0..steps {
        let t = k as f64 * DT;
        // Each side sends its last energy packet with its message.
        let at_slave = m2s.transmit(&[xm, vm, packet_m]).to_vec();
        let mut fs = [KP * (at_slave[0] - xs) + KD * (at_slave[1] - vs)];
        if passivity {
            packet_s = port_s
                .update(
                    &mut fs,
                    &[vs],
                    mobility.then_some(&[1.0 / M_SLAVE]),
                    at_slave[2],
                    DT,
                )
                .0;
        }
        let at_master = s2m.transmit(&[fs[0], packet_s]).to_vec();
        let mut fm = [-at_master[0]];
        if passivity {
            packet_m = port_m
                .update(
                    &mut fm,
                    &[vm],
                    mobility.then_some(&[1.0 / M_MASTER]),
                    at_master[1],
                    DT,
                )
                .0;
        }
        // The plants: the hand on the master, the wall on the slave (semi-implicit Euler).
        let (xa, va) = hand(t);
        let f_hand = K_HAND * (xa - xm) + B_HAND * (va - vm);
        f_wall = if xs > X_WALL {
            -K_WALL * (xs - X_WALL)
        } else {
            0.0
        };
        let (xm0, xs0) = (xm, xs);
        energy += DT * (fm[0] * vm + fs[0] * vs);
        exchanged += DT * ((fm[0] * vm).abs() + (fs[0] * vs).abs());
        worst = worst.max(energy);
        vm += DT * (f_hand + fm[0]) / M_MASTER;
        xm += DT * vm;
        vs += DT * (fs[0] + f_wall) / M_SLAVE;
        xs += DT * vs;
        work += fm[0] * (xm - xm0) + fs[0] * (xs - xs0);
        worst_work = worst_work.max(work);
        felt.push((fm[0], f_wall));
        peak = peak.max(xs.abs());
        history.push(xs);
        if !xs.is_finite() || xs.abs() > 10.0 {
            break;
        }
    }
    let last = *history.last().unwrap();
    let late = history.len().saturating_sub(1000);
    Outcome {
        worst_net_output: worst,
        worst_net_work: worst_work,
        booked_net_output: port_m.energy.net_output() + port_s.energy.net_output(),
        exchanged,
        late_motion: history[late..]
            .iter()
            .map(|x| (x - last).abs())
            .fold(0.0, f64::max),
        peak,
        dissipated: port_m.dissipated + port_s.dissipated,
        wall_force: mean(&felt, |p| p.1),
        master_force: mean(&felt, |p| p.0),
    }
}

fn mean(felt: &[(f64, f64)], pick: impl Fn(&(f64, f64)) -> f64) -> f64 {
    let tail = &felt[felt.len().saturating_sub(500)..];
    tail.iter().map(pick).sum::<f64>() / tail.len() as f64
}

#[test]
fn without_the_passivity_layer_five_steps_of_delay_destabilise_the_wall_contact() {
    let stable = run(0, 0, false, false, 4.0);
    assert!(stable.late_motion < 1e-4, "0 steps: {}", stable.late_motion);
    let delayed = run(5, 5, false, false, 4.0);
    eprintln!(
        "no passivity layer, 5 + 5 steps: peak |x_s| {:.3e} m, late motion {:.3e} m, net output \
         {:.3e} J",
        delayed.peak, delayed.late_motion, delayed.worst_net_output
    );
    assert!(
        delayed.late_motion > 1e-2 || delayed.peak > 1.0,
        "expected the negative control to go unstable: late motion {:.3e} m",
        delayed.late_motion
    );
    assert!(
        delayed.worst_net_output > 1e-2,
        "{}",
        delayed.worst_net_output
    );
}

#[test]
fn with_the_passivity_layer_the_two_port_generates_no_energy_and_the_contact_settles() {
    for (d, mobility) in (0..=5).flat_map(|d| [(d, false), (d, true)]) {
        for (dms, dsm) in [(d, d), (d, 0), (0, d)] {
            let o = run(dms, dsm, true, mobility, 4.0);
            eprintln!(
                "delay {dms}/{dsm}, mobility known {mobility}: worst net output {:+.3e} J of {:.3e} J exchanged \
                 (booked {:+.3e}; work under the integrator {:+.3e}), dissipated {:.3e} J, late \
                 motion {:.3e} m, wall {:.3} N, master {:.3} N",
                o.worst_net_output,
                o.exchanged,
                o.booked_net_output,
                o.worst_net_work,
                o.dissipated,
                o.late_motion,
                o.wall_force,
                o.master_force
            );
            // Round-off: 1e-10 of the energy exchanged (measured: below 1e-12 of it).
            let round_off = 1e-10 * o.exchanged;
            assert!(
                o.worst_net_work <= round_off && o.worst_net_output <= round_off,
                "delay {dms}/{dsm}: the two-port gave out {:.3e} J net ({:.3e} J sampled)",
                o.worst_net_work,
                o.worst_net_output
            );
            assert!(o.booked_net_output <= round_off, "{}", o.booked_net_output);
            assert!(
                o.late_motion < 1e-3,
                "delay {dms}/{dsm}: {:.3e} m",
                o.late_motion
            );
            assert!(o.wall_force < -5.0, "in contact: {}", o.wall_force);
            assert!(
                (o.master_force - o.wall_force).abs() < 0.02 * o.wall_force.abs(),
                "delay {dms}/{dsm}: felt {:.3} N for the wall's {:.3} N",
                o.master_force,
                o.wall_force
            );
        }
    }
}
