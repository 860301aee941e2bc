//! A line of fixed delay: what is sent at step k arrives at step k + d — a teleoperation
//! channel, a plant's command latency (the simulator's), the commands a meter books when they
//! act. Preallocated; sending and receiving allocate nothing.

/// A delay line of `d` steps carrying fixed-length messages of f64.
#[derive(Clone, Debug)]
pub struct DelayLine {
    slots: Vec<f64>,
    width: usize,
    delay: usize,
    head: usize,
}

impl DelayLine {
    /// A line of `delay` steps for messages of `width` values, filled with `initial` (what
    /// the receiver sees before the first message arrives).
    pub fn new(delay: usize, initial: &[f64]) -> DelayLine {
        let width = initial.len();
        let mut slots = Vec::with_capacity((delay + 1) * width);
        for _ in 0..=delay {
            slots.extend_from_slice(initial);
        }
        DelayLine {
            slots,
            width,
            delay,
            head: 0,
        }
    }

    /// Fills the line with `message`: what has been sent at every step before (a command
    /// that was acting all along, or zeros for a fresh start).
    pub fn fill(&mut self, message: &[f64]) {
        for slot in self.slots.chunks_exact_mut(self.width) {
            slot.copy_from_slice(message);
        }
    }

    /// The delay (steps).
    pub fn delay(&self) -> usize {
        self.delay
    }

    /// Sends `message` at this step and returns what arrives at this step (sent `delay`
    /// steps ago; with no delay, `message` itself).
    pub fn transmit(&mut self, message: &[f64]) -> &[f64] {
        let w = self.width;
        let n = self.delay + 1;
        self.slots[self.head * w..(self.head + 1) * w].copy_from_slice(message);
        // The slot written `delay` steps ago is the next one round the ring of delay + 1.
        let arriving = (self.head + 1) % n;
        self.head = arriving;
        &self.slots[arriving * w..(arriving + 1) * w]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_filled_line_delivers_the_fill_until_the_first_message_arrives() {
        let mut line = DelayLine::new(2, &[0.0]);
        line.fill(&[7.0]);
        assert_eq!(line.transmit(&[1.0]), &[7.0]);
        assert_eq!(line.transmit(&[2.0]), &[7.0]);
        assert_eq!(line.transmit(&[3.0]), &[1.0]);
    }

    #[test]
    fn a_message_arrives_after_the_delay() {
        for d in 0..6 {
            let mut line = DelayLine::new(d, &[-1.0, -2.0]);
            for k in 0..20 {
                let got = line.transmit(&[k as f64, 10.0 * k as f64]).to_vec();
                let expected = if k >= d {
                    vec![(k - d) as f64, 10.0 * (k - d) as f64]
                } else {
                    vec![-1.0, -2.0]
                };
                assert_eq!(got, expected, "delay {d}, step {k}");
            }
        }
    }
}
