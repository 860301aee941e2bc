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
//! step j + L, so the tank books the force commanded L + 1 updates ago.
//!
//! Before it admits a new force, the tank reserves the most work the L forces still in flight
//! can do, and limits the new one to what is left, each at the velocity it will meet j
//! periods on:
//!
//!   v̂_j = v_k + j (v_k − v_{k−1}) + Δt W Σ_{p=1..j} (f_p − f_0),
//!
//! the measured acceleration held, plus the velocity change of the port's own forces acting
//! until then (f_p) relative to the one that just acted (f_0), with the port's mobility
//! W = Λ⁻¹ = J M⁻¹ Jᵀ when known. The new force's own push is part of it, so its work under a
//! scale β is a β + b β², b = Δt² fᵀ W f ≥ 0, and the controller solves for β exactly. Each
//! force's work is bounded above by f·v̂_j + κ Σ_c |f_c| m_{j,c}, where m_j is the largest recent
//! error of the j-period prediction, per component (it decays by half in [`MISS_HALF_LIFE`]
//! updates; κ = [`MISS_FACTOR`]), the robust form of a tank's lower bound ε (Franken et al.).
//! A miss beyond the bound can still take the level below zero, a debt: the controller then
//! lets no force through at all, whatever its predicted sign, until a packet has repaid it.

use super::delay::DelayLine;
use ambf_spatial::Vec6;

/// The periods in which the tank's memory of a velocity misprediction decays by half.
pub const MISS_HALF_LIFE: f64 = 1000.0;

/// How many times the largest recent misprediction the tank reserves against (κ).
pub const MISS_FACTOR: f64 = 3.0;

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
    /// The tank's level (J; below zero only by what a prediction missed beyond its bound).
    pub level: f64,
    /// The level above which energy is discarded (J).
    pub cap: f64,
    /// The share of the level sent to the other side each step (0–1).
    pub share: f64,
    /// The energy the cap has discarded (J).
    pub dissipated: f64,
    /// The work the controller did not let through: the predicted bound of the forces asked
    /// for less that of the forces admitted (J).
    pub withheld: f64,
    /// The energy sent and received in packets (J).
    pub sent: f64,
    /// The energy received in packets (J).
    pub received: f64,
    /// The factor the controller scaled the last force by (1 when it was idle).
    pub scale: f64,
    /// The largest recent error of the velocity predicted j periods ahead (row j − 1, per
    /// component, in the port's velocity units).
    pub velocity_miss: Vec<[f64; 6]>,
    /// The forces commanded in the last L + 1 updates, oldest first in ring order.
    held: Vec<[f64; 6]>,
    /// The ring's next slot (the oldest force).
    next: usize,
    /// The velocity at the last update (`None` before the first).
    last_velocity: Option<[f64; 6]>,
    /// What each of the last L + 1 updates predicted for the periods ahead: entry
    /// `u (L + 1) + j − 1` holds what update u (mod L + 1) predicted j periods on.
    predicted: Vec<[f64; 6]>,
    /// Updates so far.
    updates: usize,
}

impl EnergyTank {
    /// An empty tank that discards above `cap` and sends `share` of its level each step, at a
    /// port whose plant applies each command at once.
    pub fn new(cap: f64, share: f64) -> EnergyTank {
        EnergyTank::with_latency(cap, share, 0)
    }

    /// The same at a plant that applies each command `latency` steps late.
    pub fn with_latency(cap: f64, share: f64, latency: usize) -> EnergyTank {
        let n = latency + 1;
        EnergyTank {
            energy: PortEnergy::default(),
            level: 0.0,
            cap,
            share: share.clamp(0.0, 1.0),
            dissipated: 0.0,
            withheld: 0.0,
            sent: 0.0,
            received: 0.0,
            scale: 1.0,
            velocity_miss: vec![[0.0; 6]; n],
            held: vec![[0.0; 6]; n],
            next: 0,
            last_velocity: None,
            predicted: vec![[0.0; 6]; n * n],
            updates: 0,
        }
    }

    /// One step: adds the packet that `arrived` from the other side, books the work of the
    /// force that acted over the last step at the velocity `v` it produced, limits the new
    /// force `f` (in place; at most 6 components) to what the tank holds, and returns the
    /// packet to send the other side and the factor β the force was scaled by: (packet, β).
    ///
    /// `mobility`, when known, is the port's inverse inertia W (Λ⁻¹ = J M⁻¹ Jᵀ at a tool;
    /// `f.len()`² numbers, column-major): a force f changes the velocity by Δt W f over a
    /// period. Without it the prediction follows the measured acceleration alone.
    pub fn update(
        &mut self,
        f: &mut [f64],
        v: &[f64],
        mobility: Option<&[f64]>,
        arrived: f64,
        dt: f64,
    ) -> (f64, f64) {
        if arrived.is_finite() && arrived > 0.0 {
            self.level += arrived;
            self.received += arrived;
        }
        let dim = f.len().min(v.len()).min(6);
        let mobility = mobility.filter(|w| w.len() == dim * dim);
        let dot = |a: &[f64; 6], b: &[f64; 6]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        // W x (zero when the mobility is not known).
        let push = |x: &[f64; 6]| {
            let mut out = [0.0; 6];
            if let Some(w) = mobility {
                for c in 0..dim {
                    for r in 0..dim {
                        out[r] += w[r + c * dim] * x[c];
                    }
                }
            }
            out
        };
        let n = self.held.len();
        let mut vel = [0.0; 6];
        vel[..dim].copy_from_slice(&v[..dim]);
        // The measured acceleration, times Δt.
        let mut dv = [0.0; 6];
        if let Some(last) = &self.last_velocity {
            for c in 0..6 {
                dv[c] = vel[c] - last[c];
            }
        }
        self.last_velocity = Some(vel);
        // The work of the force that acted over the last step, with the velocity it produced.
        let acted = self.held[self.next];
        let p_held = dot(&acted, &vel);
        self.energy.book(p_held, dt);
        self.level -= p_held * dt;
        // How far the velocities the last updates predicted for now were from the measured one
        // (update k − j predicted it j periods ahead).
        let decay = 0.5f64.powf(1.0 / MISS_HALF_LIFE);
        for j in 1..=n.min(self.updates) {
            let pred = self.predicted[((self.updates - j) % n) * n + j - 1];
            let miss = &mut self.velocity_miss[j - 1];
            for c in 0..6 {
                miss[c] = (miss[c] * decay).max((pred[c] - vel[c]).abs());
            }
        }
        let slot = (self.updates % n) * n;
        self.updates += 1;
        // A force's work beyond its prediction j periods ahead is at most κ Σ |f_c| m_{j,c}.
        let spread = |f: &[f64; 6], j: usize| {
            let m = &self.velocity_miss[j - 1];
            MISS_FACTOR * f.iter().zip(m).map(|(fc, mc)| fc.abs() * mc).sum::<f64>()
        };
        // v̂_j, from the change Σ_{p ≤ j} (f_p − f_0) of the port's own force.
        let meets = |changed: &[f64; 6], j: usize| {
            let w = push(changed);
            let mut out = [0.0; 6];
            for c in 0..6 {
                out[c] = vel[c] + j as f64 * dv[c] + dt * w[c];
            }
            out
        };
        // The most the forces still in flight can take.
        let mut changed = [0.0; 6];
        let (mut in_flight, mut in_flight_predicted) = (0.0, 0.0);
        for j in 1..n {
            let fj = self.held[(self.next + j) % n];
            for c in 0..6 {
                changed[c] += fj[c] - acted[c];
            }
            let v_j = meets(&changed, j);
            self.predicted[slot + j - 1] = v_j;
            in_flight += ((dot(&fj, &v_j) + spread(&fj, j)) * dt).max(0.0);
            in_flight_predicted += (dot(&fj, &v_j) * dt).max(0.0);
        }
        // The new force's most work under a scale β, a β + b β²: a at the predicted velocity
        // with its spread, b = Δt² fᵀ W f its own push.
        let mut f_new = [0.0; 6];
        f_new[..dim].copy_from_slice(&f[..dim]);
        for c in 0..6 {
            changed[c] -= acted[c];
        }
        let v_n = meets(&changed, n);
        let a_predicted = dot(&f_new, &v_n) * dt;
        let a = a_predicted + spread(&f_new, n) * dt;
        let b = (dt * dt * dot(&f_new, &push(&f_new))).max(0.0);
        // Round-off of the books is not a debt, and may be spent: a force starting from rest
        // does work (b) before any energy can have come in.
        let round_off = 1e-12 * (self.energy.input + self.received) + 1e-18;
        let allowed = self.level - in_flight + round_off;
        self.scale = 1.0;
        let nonzero = f_new.iter().any(|x| *x != 0.0);
        if nonzero && (allowed < 0.0 || !(a + b + allowed).is_finite()) {
            // In debt, or the forces in flight may take more than the level, or no prediction
            // can be made (a non-finite velocity or mobility): nothing passes, whatever the
            // new force's predicted sign.
            self.scale = 0.0;
        } else if a + b > allowed.max(0.0) {
            // The scale that leaves exactly the allowed work: a β + b β² = allowed, β in [0, 1)
            // (a + b > allowed ≥ 0, so a > 0 when b = 0).
            let allowed = allowed.max(0.0);
            let beta = if b > 1e-300 {
                (-a + (a * a + 4.0 * b * allowed).sqrt()) / (2.0 * b)
            } else {
                allowed / a
            };
            self.scale = beta.clamp(0.0, 1.0);
        }
        let beta = self.scale;
        if beta < 1.0 {
            self.withheld += (a + b - (a * beta + b * beta * beta)).max(0.0);
            f.iter_mut().for_each(|x| *x *= beta);
            f_new.iter_mut().for_each(|x| *x *= beta);
        }
        // What this update predicts for the period the new force acts over, its push included.
        let own = push(&f_new);
        for c in 0..6 {
            self.predicted[slot + n - 1][c] = v_n[c] + dt * own[c];
        }
        self.held[self.next] = f_new;
        self.next = (self.next + 1) % n;
        // What the admitted wrenches are predicted to take stays in the tank: the cap
        // discards, and the packet shares, only the level above it (the bound's margin may be
        // shared: the other side may need it to repay a debt).
        let committed = in_flight_predicted + (a_predicted * beta + b * beta * beta).max(0.0);
        let keep = self.cap.max(committed);
        if self.level > keep {
            self.dissipated += self.level - keep;
            self.level = keep;
        }
        let packet = self.share * (self.level - committed).max(0.0);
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

    /// A port asked to give more than its tank holds gives exactly the level (within the
    /// round-off the tank may spend, 1e-12 of its books), its force scaled; the force's work
    /// is booked at the next update.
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
        let (_, beta) = tank.update(&mut f, &v, None, arrived, dt);
        assert!((beta - 0.1).abs() < 1e-11, "{beta}");
        for (a, b) in f.iter().zip(&f0) {
            assert!((a - 0.1 * b).abs() < 1e-11 * b.abs());
        }
        assert_eq!(tank.energy.output, 0.0);
        let (_, beta) = tank.update(&mut [0.0; 3], &v, None, 0.0, dt);
        assert_eq!(beta, 1.0);
        assert!(tank.level.abs() < 1e-15, "{}", tank.level);
        assert!((tank.energy.output - arrived).abs() < 1e-15);
    }

    /// With the port's mobility known, a force pushing a mass from rest is scaled so that its
    /// own push, Δt² f² / m, is exactly what the tank holds: the work it then does under
    /// semi-implicit Euler (v₁ = Δt f / m, booked f v₁ Δt) empties the tank and no more.
    #[test]
    fn with_the_mobility_a_push_from_rest_takes_exactly_the_level() {
        let (dt, m) = (1e-3, 0.2);
        let mut tank = EnergyTank::new(1.0, 0.0);
        let level = 1e-6;
        let mut f = [50.0];
        let (_, beta) = tank.update(&mut f, &[0.0], Some(&[1.0 / m]), level, dt);
        // Unscaled: Δt² f² / m = 1.25e-2 J; the level allows β f = sqrt(level m) / Δt.
        let expected = (level * m).sqrt() / dt;
        assert!(
            (f[0] - expected).abs() < 1e-9 * expected,
            "{} vs {expected}",
            f[0]
        );
        assert!((beta - expected / 50.0).abs() < 1e-12);
        let v1 = dt * f[0] / m;
        tank.update(&mut [0.0], &[v1], Some(&[1.0 / m]), 0.0, dt);
        assert!((tank.energy.output - level).abs() < 1e-9 * level);
        assert!(tank.level.abs() < 1e-9 * level, "{}", tank.level);
    }

    /// What an admitted force may still take is neither shared nor discarded: a tank that
    /// admits a force taking its whole level sends no packet, and the force's work then
    /// leaves it empty, not in debt.
    #[test]
    fn the_energy_of_an_admitted_force_stays_in_the_tank() {
        let dt = 1e-3;
        let mut tank = EnergyTank::with_latency(1.0, 0.5, 1);
        let v = [1.0];
        let mut f = [1.0];
        let (packet, beta) = tank.update(&mut f, &v, None, 1e-3, dt);
        assert_eq!(beta, 1.0);
        assert!(packet.abs() < 1e-15, "{packet}");
        tank.update(&mut [0.0], &v, None, 0.0, dt);
        tank.update(&mut [0.0], &v, None, 0.0, dt);
        assert!((tank.energy.output - 1e-3).abs() < 1e-15);
        assert!(tank.level.abs() < 1e-15, "{}", tank.level);
    }

    /// A prediction that cannot be made (a non-finite velocity) lets nothing through.
    #[test]
    fn a_non_finite_velocity_lets_nothing_through() {
        let dt = 1e-3;
        let mut tank = EnergyTank::new(1.0, 0.0);
        let mut f = [1.0, 2.0];
        let (_, beta) = tank.update(&mut f, &[f64::NAN, 0.0], None, 1e-3, dt);
        assert_eq!((f, beta), ([0.0, 0.0], 0.0));
        let mut f = [1.0];
        let (_, beta) = tank.update(&mut f, &[0.0], Some(&[f64::INFINITY]), 0.0, dt);
        assert_eq!((f, beta), ([0.0], 0.0));
    }

    /// Input work fills the tank, a share of it is sent, the cap discards, and an allowed
    /// force passes unchanged; the books balance: in − out = level + sent + discarded − received.
    #[test]
    fn input_fills_the_tank_and_the_books_balance() {
        let dt = 1e-3;
        let mut tank = EnergyTank::new(2e-3, 0.25);
        let mut f = [-2.0];
        let (_, beta) = tank.update(&mut f, &[0.5], None, 0.0, dt);
        assert_eq!((f, beta), ([-2.0], 1.0));
        let (packet, _) = tank.update(&mut [-2.0], &[0.5], None, 0.0, dt);
        assert!((tank.energy.input - 1e-3).abs() < 1e-15);
        assert!((packet - 0.25e-3).abs() < 1e-15);
        assert!((tank.level - 0.75e-3).abs() < 1e-15);
        for _ in 0..10 {
            tank.update(&mut [-2.0], &[0.5], None, 1e-4, dt);
        }
        assert!(tank.level <= 2e-3);
        let mut f = [1.0];
        let (_, beta) = tank.update(&mut f, &[0.5], None, 0.0, dt);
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
        let (_, beta) = tank.update(&mut f, &v, None, 1e-3, dt);
        assert_eq!(beta, 1.0);
        // The second must wait: the first is still in flight and takes the whole level (what
        // passes is the round-off, 1e-12 of the books).
        let mut f = [1.0];
        let (_, beta) = tank.update(&mut f, &v, None, 0.0, dt);
        assert!(beta < 1e-11 && f[0] < 1e-11, "{beta}");
        assert_eq!(tank.energy.output, 0.0);
        // The first acted over the step just ended.
        tank.update(&mut [0.0], &v, None, 0.0, dt);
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
