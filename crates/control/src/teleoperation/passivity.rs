//! Time-domain passivity of a delayed bilateral channel: Hannaford & Ryu's (2002) passivity
//! observer and controller, with the energy of each side kept in a tank and exchanged over the
//! delayed channel in packets (the energy-tank form of Franken, Stramigioli, Misra, Secchi &
//! Macchelli 2011, "Bilateral telemanipulation with time delays: a two-layer approach").
//!
//! The channel (communication, coupling laws, force rendering) is a two-port between the
//! master and the slave. At each port it applies a force f to its robot, which moves at v; the
//! power P = f·v flowing out of the channel is booked as output energy when positive, as input
//! energy when negative (the sampled power f_k·v_k dt of the observer). The two-port
//! generates no energy when, at every step,
//!
//!   E_out,M + E_out,S ≤ E_in,M + E_in,S.
//!
//! Each side keeps a tank H: its port's input energy flows in, its output is drawn from it,
//! and each step it sends a share of its level to the other side, where the packet is added
//! on arrival; a tank above its cap discards the excess (dissipation). The energy in the two
//! tanks, in transit and discarded is then exactly Σ E_in − Σ E_out: while no tank is below
//! zero, the two-port is passive, for any delays. A port whose output this step would pass
//! its level, (f·v) dt > H, scales its force down, f' = β f with β = H / (f·v dt), which
//! leaves exactly the power H/dt (the passivity controller). Hannaford & Ryu's controller adds
//! a damping along the velocity instead, f' = f − α v; at a plant with command latency the
//! force acts a step or more after v was measured, and once the velocity has turned that
//! damping pushes energy in, while a scaled force does β times the work whatever the velocity
//! then is. Energy a side took in stays on that side until it is sent, so a spring that
//! returns what the operator put into it is not cut off (as it is when each side may spend
//! only what the other sent).
//!
//! The power is booked as the work the force did: the force that acted over the last step is
//! booked with the velocity the step produced, f·v_k dt, the exact work of a held force under
//! the built-in simulator's semi-implicit Euler (x_k − x_{k−1} = v_k dt). A plant with L steps
//! of command latency (AMBF's lock-step has one) applies the force commanded at step j over
//! step j + L, so the tank books the force commanded L + 1 updates ago, and reserves, before
//! it admits a new force, the work the L forces still in flight will do at the present
//! velocity. The controller limits f_k with the prediction that the velocity stays v_k; what
//! the prediction misses can take the level below zero, a debt: the controller then lets no
//! force through at all, whatever its predicted sign, until a packet has repaid it.

use super::delay::DelayLine;
use ambf_spatial::Vec6;

/// Input and output energy of one port (J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PortEnergy {
    /// Energy that flowed into the channel at this port (from its robot).
    pub input: f64,
    /// Energy that flowed out of the channel into its robot.
    pub output: f64,
}

impl PortEnergy {
    /// Books the power `p` (out of the channel) over `dt`.
    pub fn book(&mut self, p: f64, dt: f64) {
        if p > 0.0 {
            self.output += p * dt;
        } else {
            self.input -= p * dt;
        }
    }

    /// Output minus input: what this port gave away net (J).
    pub fn net_output(&self) -> f64 {
        self.output - self.input
    }
}

/// One side's passivity observer, energy tank and passivity controller.
#[derive(Clone, Debug)]
pub struct EnergyTank {
    /// The energies booked at this port.
    pub energy: PortEnergy,
    /// The tank's level (J; below zero only by what a one-step prediction missed).
    pub level: f64,
    /// The level above which energy is discarded (J).
    pub cap: f64,
    /// The share of the level sent to the other side each step (0–1).
    pub share: f64,
    /// The energy the controller has dissipated and the cap has discarded (J).
    pub dissipated: f64,
    /// The energy sent and received in packets (J).
    pub sent: f64,
    /// The energy received in packets (J).
    pub received: f64,
    /// The factor the controller scaled the last force by (1 when it was idle).
    pub scale: f64,
    /// The forces commanded in the last L + 1 updates, oldest first in ring order.
    held: Vec<[f64; 6]>,
    /// The ring's next slot (the oldest force).
    next: usize,
}

impl EnergyTank {
    /// An empty tank that discards above `cap` and sends `share` of its level each step, at a
    /// port whose plant applies each command at once.
    pub fn new(cap: f64, share: f64) -> EnergyTank {
        EnergyTank::with_latency(cap, share, 0)
    }

    /// The same at a plant that applies each command `latency` steps late.
    pub fn with_latency(cap: f64, share: f64, latency: usize) -> EnergyTank {
        EnergyTank {
            energy: PortEnergy::default(),
            level: 0.0,
            cap,
            share: share.clamp(0.0, 1.0),
            dissipated: 0.0,
            sent: 0.0,
            received: 0.0,
            scale: 1.0,
            held: vec![[0.0; 6]; latency + 1],
            next: 0,
        }
    }

    /// One step: adds the packet that `arrived` from the other side, books the work of the
    /// force that acted over the last step at the velocity `v` it produced, limits the new
    /// force `f` (in place; at most 6 components) to what the tank holds, and returns the
    /// packet to send the other side and the factor β the force was scaled by: (packet, β).
    pub fn update(&mut self, f: &mut [f64], v: &[f64], arrived: f64, dt: f64) -> (f64, f64) {
        if arrived.is_finite() && arrived > 0.0 {
            self.level += arrived;
            self.received += arrived;
        }
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        // The work of the force that acted over the last step, with the velocity it produced.
        let p_held = dot(&self.held[self.next], v);
        self.energy.book(p_held, dt);
        self.level -= p_held * dt;
        // What the forces still in flight will take at the present velocity.
        let in_flight: f64 = (1..self.held.len())
            .map(|i| dot(&self.held[(self.next + i) % self.held.len()], v).max(0.0) * dt)
            .sum();
        let p = dot(f, v);
        let allowed = (self.level - in_flight).max(0.0) / dt;
        self.scale = 1.0;
        // Round-off of the books is not a debt.
        let round_off = 1e-12 * (self.energy.input + self.received) + 1e-18;
        if self.level - in_flight < -round_off {
            // In debt (a force did more work than predicted): nothing passes until the debt
            // is repaid, whatever the force's predicted sign.
            self.scale = 0.0;
            self.dissipated += p.max(0.0) * dt;
            f.iter_mut().for_each(|x| *x = 0.0);
        } else if p > allowed && p.is_finite() {
            // Scale the force down to the allowed power: whatever the velocity turns out to
            // be when it acts, a force scaled by β does β times the work.
            self.scale = allowed / p;
            for fi in f.iter_mut() {
                *fi *= self.scale;
            }
            self.dissipated += (p - allowed) * dt;
        }
        let slot = &mut self.held[self.next];
        *slot = [0.0; 6];
        slot[..f.len()].copy_from_slice(f);
        self.next = (self.next + 1) % self.held.len();
        if self.level > self.cap {
            self.dissipated += self.level - self.cap;
            self.level = self.cap;
        }
        let packet = self.share * self.level.max(0.0);
        self.level -= packet;
        self.sent += packet;
        (packet, self.scale)
    }
}

/// The passivity observer of a two-port alone (no controller): books, at each port, the work
/// the wrench that acted over a period did with the twist that period produced. A plant that
/// applies each command `latency` periods late applies the one commanded that many periods
/// before; the master's port is booked in the slave's units (its power times `to_slave`,
/// s / k_f). For logs and checks of any architecture.
#[derive(Clone, Debug)]
pub struct PortEnergyMeter {
    /// The master's and the slave's books.
    pub ports: (PortEnergy, PortEnergy),
    /// The commands on their way to the two plants.
    lines: (DelayLine, DelayLine),
    to_slave: f64,
    worst: f64,
    exchanged: f64,
}

impl PortEnergyMeter {
    /// A meter for plants of `latency` (master, slave) periods.
    pub fn new(latency: (usize, usize), to_slave: f64) -> PortEnergyMeter {
        PortEnergyMeter {
            ports: (PortEnergy::default(), PortEnergy::default()),
            lines: (
                DelayLine::new(latency.0, &[0.0; 6]),
                DelayLine::new(latency.1, &[0.0; 6]),
            ),
            to_slave,
            worst: 0.0,
            exchanged: 0.0,
        }
    }

    /// One period: the wrenches commanded now, and the twists at the end of the period.
    pub fn record(
        &mut self,
        master: &Vec6,
        master_twist: &Vec6,
        slave: &Vec6,
        slave_twist: &Vec6,
        dt: f64,
    ) {
        // The commands that act now were sent `latency` periods ago.
        let fm = Vec6::from_column_slice(self.lines.0.transmit(master.as_slice()));
        let fs = Vec6::from_column_slice(self.lines.1.transmit(slave.as_slice()));
        let pm = fm.dot(master_twist) * self.to_slave;
        let ps = fs.dot(slave_twist);
        self.ports.0.book(pm, dt);
        self.ports.1.book(ps, dt);
        self.exchanged += (pm.abs() + ps.abs()) * dt;
        self.worst = self.worst.max(self.net_output());
    }

    /// The net energy the two-port has given out so far (J).
    pub fn net_output(&self) -> f64 {
        self.ports.0.net_output() + self.ports.1.net_output()
    }

    /// The largest net output so far (J).
    pub fn worst_net_output(&self) -> f64 {
        self.worst
    }

    /// The energy through the two ports so far (J).
    pub fn exchanged(&self) -> f64 {
        self.exchanged
    }

    /// The two ports' books.
    pub fn energy(&self) -> (PortEnergy, PortEnergy) {
        self.ports
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A port asked to give more than its tank holds gives exactly the level, its force
    /// scaled; the force's work is booked at the next update.
    #[test]
    fn the_controller_leaves_exactly_what_the_tank_holds() {
        let dt = 1e-3;
        let mut tank = EnergyTank::new(1.0, 0.0);
        let v = [0.2, -0.1, 0.05];
        let f0 = [3.0, 1.0, -2.0];
        let mut f = f0;
        let p: f64 = f.iter().zip(&v).map(|(a, b)| a * b).sum();
        assert!(p > 0.0);
        let arrived = 0.1 * p * dt;
        let (_, beta) = tank.update(&mut f, &v, arrived, dt);
        assert!((beta - 0.1).abs() < 1e-12, "{beta}");
        for (a, b) in f.iter().zip(&f0) {
            assert!((a - 0.1 * b).abs() < 1e-15);
        }
        assert_eq!(tank.energy.output, 0.0);
        let (_, beta) = tank.update(&mut [0.0; 3], &v, 0.0, dt);
        assert_eq!(beta, 1.0);
        assert!(tank.level.abs() < 1e-15);
        assert!((tank.energy.output - arrived).abs() < 1e-15);
    }

    /// Input work fills the tank, a share of it is sent, the cap discards, and an allowed
    /// force passes unchanged; the books balance: in − out = level + sent + discarded − received.
    #[test]
    fn input_fills_the_tank_and_the_books_balance() {
        let dt = 1e-3;
        let mut tank = EnergyTank::new(2e-3, 0.25);
        let mut f = [-2.0];
        let (_, beta) = tank.update(&mut f, &[0.5], 0.0, dt);
        assert_eq!((f, beta), ([-2.0], 1.0));
        let (packet, _) = tank.update(&mut [-2.0], &[0.5], 0.0, dt);
        assert!((tank.energy.input - 1e-3).abs() < 1e-15);
        assert!((packet - 0.25e-3).abs() < 1e-15);
        assert!((tank.level - 0.75e-3).abs() < 1e-15);
        for _ in 0..10 {
            tank.update(&mut [-2.0], &[0.5], 1e-4, dt);
        }
        assert!(tank.level <= 2e-3);
        let mut f = [1.0];
        let (_, beta) = tank.update(&mut f, &[0.5], 0.0, dt);
        assert_eq!((f, beta), ([1.0], 1.0));
        let books = tank.energy.input - tank.energy.output;
        let held = tank.level + tank.sent + tank.dissipated - tank.received;
        assert!((books - held).abs() < 1e-15, "{books} vs {held}");
    }

    /// At a plant with one step of latency the force is booked when it has acted, and the
    /// forces in flight are reserved before a new one is admitted.
    #[test]
    fn with_latency_the_force_in_flight_is_reserved() {
        let dt = 1e-3;
        let mut tank = EnergyTank::with_latency(1.0, 0.0, 1);
        let v = [1.0];
        // 1 mJ arrives; the first force would take 1 mJ at this velocity.
        let mut f = [1.0];
        let (_, beta) = tank.update(&mut f, &v, 1e-3, dt);
        assert_eq!(beta, 1.0);
        // The second must wait: the first is still in flight and takes the whole level.
        let mut f = [1.0];
        let (_, beta) = tank.update(&mut f, &v, 0.0, dt);
        assert_eq!((f, beta), ([0.0], 0.0));
        assert_eq!(tank.energy.output, 0.0);
        // The first acted over the step just ended.
        tank.update(&mut [0.0], &v, 0.0, dt);
        assert!((tank.energy.output - 1e-3).abs() < 1e-15);
        assert!(tank.level.abs() < 1e-15);
    }

    /// The meter books the wrench that acted: at a plant of one period's latency, the one
    /// commanded the period before, with the twist at the end of the period; the master's in
    /// slave units.
    #[test]
    fn the_meter_books_the_command_that_acted() {
        let dt = 1e-3;
        let mut meter = PortEnergyMeter::new((1, 0), 0.5);
        let v = Vec6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let f = |x: f64| Vec6::new(x, 0.0, 0.0, 0.0, 0.0, 0.0);
        // Period 1: the master's first command has not acted yet; the slave's acts at once.
        meter.record(&f(2.0), &v, &f(-3.0), &v, dt);
        assert_eq!(meter.ports.0, PortEnergy::default());
        assert!((meter.ports.1.input - 3e-3).abs() < 1e-15);
        // Period 2: the master's first command (2 N) acts, booked × 0.5.
        meter.record(&f(5.0), &v, &f(0.0), &v, dt);
        assert!((meter.ports.0.output - 1e-3).abs() < 1e-15);
        assert!((meter.net_output() - (1e-3 - 3e-3)).abs() < 1e-15);
        assert!((meter.exchanged() - 4e-3).abs() < 1e-15);
        assert_eq!(meter.worst_net_output(), 0.0);
    }
}
