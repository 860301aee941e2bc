//! The passivity layer's claim, tested over random one-axis teleoperators rather than the
//! shipped ones: a master (mass m_m) pulled by the operator's hand (a spring–damper to a
//! scripted motion) drives a slave (mass m_s) through a delayed PD coupling, the slave's
//! coupling force is reflected to the master, and the slave meets a stiff wall. Random masses,
//! gains, wall stiffness, hand motion, channel delays (0–5 periods each way) and plant latency
//! (0–2 periods: each plant applies a command that many periods after it is sent), the masses'
//! mobilities known to the tanks (as the teleoperation runner gives them). Without them the
//! tanks' bound is learned from the measured acceleration alone, and the same search finds
//! two-ports it does not keep passive (up to 2.5e-3 J out of 0.53 J exchanged), at plant
//! latency 0 as well as 1.
//!
//! The two-port's energy is summed here, independently of the tanks' books, as the work the
//! applied forces did under semi-implicit Euler, f (x_{k+1} − x_k). Checked: it never exceeds
//! the energy that went in, within round-off (1e-10 of the energy exchanged, and 1e-15 J).
//! `AMBF_FUZZ_CASES=N` sets the number of cases (64 in the suite).
use ambf_control::teleoperation::{DelayLine, EnergyTank};
use proptest::prelude::*;

const DT: f64 = 1e-3;

#[derive(Clone, Debug)]
struct Setup {
    m_master: f64,
    m_slave: f64,
    kp: f64,
    kd: f64,
    k_hand: f64,
    b_hand: f64,
    k_wall: f64,
    x_wall: f64,
    travel: f64,
    seconds_to_travel: f64,
    delays: (usize, usize),
    latency: usize,
    mobility: bool,
}

/// (worst net work of the two-port, energy exchanged), J.
fn run(s: &Setup) -> (f64, f64) {
    let steps = 3000;
    let mut m2s = DelayLine::new(s.delays.0, &[0.0, 0.0, 0.0]);
    let mut s2m = DelayLine::new(s.delays.1, &[0.0, 0.0]);
    // The plants apply each command `latency` periods after it is sent.
    let mut to_master = DelayLine::new(s.latency, &[0.0]);
    let mut to_slave = DelayLine::new(s.latency, &[0.0]);
    let mut port_m = EnergyTank::with_latency(0.05, 0.1, s.latency);
    let mut port_s = EnergyTank::with_latency(0.05, 0.1, s.latency);
    let mut packet_m = 0.0;
    let (mut xm, mut vm, mut xs, mut vs) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut work, mut worst, mut exchanged) = (0.0f64, 0.0f64, 0.0f64);
    let (w_m, w_s) = ([1.0 / s.m_master], [1.0 / s.m_slave]);
    for k in 0..steps {
        let t = k as f64 * DT;
        let at_slave = m2s.transmit(&[xm, vm, packet_m]).to_vec();
        let mut fs = [s.kp * (at_slave[0] - xs) + s.kd * (at_slave[1] - vs)];
        let packet_s = port_s
            .update(&mut fs, &[vs], s.mobility.then_some(&w_s), at_slave[2], DT)
            .0;
        let at_master = s2m.transmit(&[fs[0], packet_s]).to_vec();
        let mut fm = [-at_master[0]];
        packet_m = port_m
            .update(&mut fm, &[vm], s.mobility.then_some(&w_m), at_master[1], DT)
            .0;
        // The forces that act now.
        let (fm_now, fs_now) = (to_master.transmit(&fm)[0], to_slave.transmit(&fs)[0]);
        // The hand: a quintic to `travel` over `seconds_to_travel`, then held.
        let u = (t / s.seconds_to_travel).clamp(0.0, 1.0);
        let target = s.travel * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        let f_hand = s.k_hand * (target - xm) - s.b_hand * vm;
        let f_wall = if xs > s.x_wall {
            -s.k_wall * (xs - s.x_wall)
        } else {
            0.0
        };
        let (xm0, xs0) = (xm, xs);
        vm += DT * (f_hand + fm_now) / s.m_master;
        xm += DT * vm;
        vs += DT * (fs_now + f_wall) / s.m_slave;
        xs += DT * vs;
        let (wm, ws) = (fm_now * (xm - xm0), fs_now * (xs - xs0));
        work += wm + ws;
        exchanged += wm.abs() + ws.abs();
        worst = worst.max(work);
        if !xs.is_finite() || xs.abs() > 10.0 {
            break;
        }
    }
    (worst, exchanged)
}

fn setups() -> impl Strategy<Value = Setup> {
    (
        (0.2f64..2.0, 0.05f64..1.0, 300.0f64..5000.0, 0.5f64..30.0),
        (100.0f64..1000.0, 0.5f64..10.0, 0.05f64..0.5, 0.005f64..0.05),
        (
            0.02f64..0.15,
            0.3f64..1.5,
            0usize..=5,
            0usize..=5,
            0usize..=2,
        ),
    )
        .prop_map(
            |((mm, ms, kp, kd), (kh, bh, rw, xw), (tr, st, d1, d2, l))| Setup {
                m_master: mm,
                m_slave: ms,
                kp,
                kd,
                k_hand: kh,
                b_hand: bh,
                // The wall's frequency times the period, √(k/m_s) Δt = rw.
                k_wall: (rw / DT).powi(2) * ms,
                x_wall: xw,
                travel: tr,
                seconds_to_travel: st,
                delays: (d1, d2),
                latency: l,
                mobility: true,
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: ambf_test_support::mutate::fuzz_cases(64), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn a_random_delayed_teleoperator_with_the_tanks_never_gives_out_energy(s in setups()) {
        let (worst, exchanged) = run(&s);
        prop_assert!(exchanged > 0.0, "{s:?}: nothing exchanged");
        prop_assert!(
            worst <= 1e-10 * exchanged + 1e-15,
            "{s:?}: the two-port gave out {worst:.3e} J net of {exchanged:.3e} J"
        );
    }
}
