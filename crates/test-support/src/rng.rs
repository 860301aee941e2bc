//! A deterministic generator for the tests' random states: Knuth's MMIX linear congruential
//! generator, its top 53 bits as a uniform deviate in [0, 1).

/// The generator; the seed is its state.
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in [0, 1).
    pub fn u(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi): `lo + (hi − lo)·u`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.u()
    }
    /// Uniform in [−a, a): `a·(2u − 1)`.
    pub fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.u() - 1.0)
    }
    /// A standard normal deviate (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let (a, b) = (self.u().max(1e-300), self.u());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}
