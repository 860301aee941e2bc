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
//! its level, (f·v) dt > H, adds a damping along its robot's velocity, f' = f − α v with
//! α = (f·v − H/dt)/|v|², which leaves exactly the power H/dt (the passivity controller); its
//! magnitude is at most that of f's component along v. Energy a side took in stays on that
//! side until it is sent, so a spring that returns what the operator put into it is not cut
//! off (as it is when each side may spend only what the other sent).
//!
//! The power is booked as the work the force did: the force held over a step is booked at the
//! next update with the velocity the step produced, f_{k−1}·v_k dt, the exact work of a held
//! force under the built-in simulator's semi-implicit Euler (x_k − x_{k−1} = v_k dt). The
//! controller limits f_k with the prediction v_{k+1} ≈ v_k; what the prediction misses can
//! take the level below zero, and the controller then lets no output through until input or
//! a packet has refilled it.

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
    /// The damping of the last update (0 when the controller was idle).
    pub damping: f64,
    held: [f64; 6],
}

impl EnergyTank {
    /// An empty tank that discards above `cap` and sends `share` of its level each step.
    pub fn new(cap: f64, share: f64) -> EnergyTank {
        EnergyTank {
            energy: PortEnergy::default(),
            level: 0.0,
            cap,
            share: share.clamp(0.0, 1.0),
            dissipated: 0.0,
            sent: 0.0,
            received: 0.0,
            damping: 0.0,
            held: [0.0; 6],
        }
    }

    /// One step: adds the packet that `arrived` from the other side, books the work of the
    /// force held since the last update at the velocity `v` it produced, limits the new force
    /// `f` (in place; at most 6 components) to what the tank holds, and returns the packet to
    /// send the other side and the damping α added: (packet, α).
    pub fn update(&mut self, f: &mut [f64], v: &[f64], arrived: f64, dt: f64) -> (f64, f64) {
        if arrived.is_finite() && arrived > 0.0 {
            self.level += arrived;
            self.received += arrived;
        }
        // The work of the force held over the last step, with the velocity it produced.
        let p_held: f64 = self.held.iter().zip(v).map(|(a, b)| a * b).sum();
        self.energy.book(p_held, dt);
        self.level -= p_held * dt;
        let p: f64 = f.iter().zip(v).map(|(a, b)| a * b).sum();
        let allowed = self.level.max(0.0) / dt;
        let vv: f64 = v.iter().map(|x| x * x).sum();
        self.damping = 0.0;
        if p > allowed && vv > 0.0 && p.is_finite() && vv.is_finite() {
            let alpha = (p - allowed) / vv;
            for (fi, vi) in f.iter_mut().zip(v) {
                *fi -= alpha * vi;
            }
            self.damping = alpha;
            self.dissipated += alpha * vv * dt;
        }
        self.held[..f.len()].copy_from_slice(f);
        if self.level > self.cap {
            self.dissipated += self.level - self.cap;
            self.level = self.cap;
        }
        let packet = self.share * self.level.max(0.0);
        self.level -= packet;
        self.sent += packet;
        (packet, self.damping)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A port asked to give more than its tank holds gives exactly the level, and the damping
    /// it adds acts along the velocity only; the force's work is booked at the next update.
    #[test]
    fn the_controller_leaves_exactly_what_the_tank_holds() {
        let dt = 1e-3;
        let mut tank = EnergyTank::new(1.0, 0.0);
        let v = [0.2, -0.1, 0.05];
        let mut f = [3.0, 1.0, -2.0];
        let p: f64 = f.iter().zip(&v).map(|(a, b)| a * b).sum();
        assert!(p > 0.0);
        let arrived = 0.1 * p * dt;
        let (_, alpha) = tank.update(&mut f, &v, arrived, dt);
        assert!(alpha > 0.0);
        let p2: f64 = f.iter().zip(&v).map(|(a, b)| a * b).sum();
        assert!((p2 * dt - arrived).abs() < 1e-15, "{p2}");
        let d = [3.0 - f[0], 1.0 - f[1], -2.0 - f[2]];
        let cross = [
            d[1] * v[2] - d[2] * v[1],
            d[2] * v[0] - d[0] * v[2],
            d[0] * v[1] - d[1] * v[0],
        ];
        assert!(cross.iter().all(|c| c.abs() < 1e-14), "{cross:?}");
        assert_eq!(tank.energy.output, 0.0);
        let (_, alpha) = tank.update(&mut [0.0; 3], &v, 0.0, dt);
        assert_eq!(alpha, 0.0);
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
        let (_, alpha) = tank.update(&mut f, &[0.5], 0.0, dt);
        assert_eq!((f, alpha), ([-2.0], 0.0));
        let (packet, _) = tank.update(&mut [-2.0], &[0.5], 0.0, dt);
        assert!((tank.energy.input - 1e-3).abs() < 1e-15);
        assert!((packet - 0.25e-3).abs() < 1e-15);
        assert!((tank.level - 0.75e-3).abs() < 1e-15);
        for _ in 0..10 {
            tank.update(&mut [-2.0], &[0.5], 1e-4, dt);
        }
        assert!(tank.level <= 2e-3);
        let mut f = [1.0];
        let (_, alpha) = tank.update(&mut f, &[0.5], 0.0, dt);
        assert_eq!((f, alpha), ([1.0], 0.0));
        let books = tank.energy.input - tank.energy.output;
        let held = tank.level + tank.sent + tank.dissipated - tank.received;
        assert!((books - held).abs() < 1e-15, "{books} vs {held}");
    }
}
