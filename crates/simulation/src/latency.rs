//! Command latency: a fixed-length FIFO of joint-effort commands.
//!
//! With L steps of latency the effort acting during step k is the command given to step
//! k − L (zero before the first L commands): `τ_applied(k) = τ_cmd(k − L)`.

#[derive(Clone, Debug)]
pub(crate) struct CommandQueue {
    slots: Vec<Vec<f64>>,
    head: usize,
}

impl CommandQueue {
    pub fn new(latency: usize, nv: usize) -> Self {
        Self {
            slots: vec![vec![0.0; nv]; latency],
            head: 0,
        }
    }
    /// Pushes `cmd` and writes the command that acts now into `applied`.
    pub fn push(&mut self, cmd: &[f64], applied: &mut [f64]) {
        if self.slots.is_empty() {
            applied.copy_from_slice(cmd);
            return;
        }
        let slot = &mut self.slots[self.head];
        applied.copy_from_slice(slot);
        slot.copy_from_slice(cmd);
        self.head = (self.head + 1) % self.slots.len();
    }
    /// Fills every slot with `cmd`: the command that was acting before the first step.
    pub fn fill(&mut self, cmd: &[f64]) {
        for s in &mut self.slots {
            s.copy_from_slice(cmd);
        }
    }
    pub fn clear(&mut self) {
        for s in &mut self.slots {
            s.fill(0.0);
        }
        self.head = 0;
    }
}
