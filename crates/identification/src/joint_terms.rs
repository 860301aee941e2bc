//! The per-joint terms of the identification model beyond the rigid bodies: the efforts a
//! joint's drive and transmission add, each linear in its parameter.
//!
//! `τ_k += f_v,k q̇_k + f_c,k sign(q̇_k) + τ_0,k + k_s,k q_k` (viscous friction, Coulomb
//! friction, an offset, a linear spring whose rest position the offset absorbs).

/// Which per-joint terms are identified.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct JointTerms {
    /// Viscous friction `f_v q̇` (N·m·s/rad or N·s/m).
    pub viscous: bool,
    /// Coulomb friction `f_c sign(q̇)` (N·m or N).
    pub coulomb: bool,
    /// A constant offset `τ_0` (N·m or N).
    pub offset: bool,
    /// A linear spring `k_s q` (N·m/rad or N/m).
    pub spring: bool,
}

impl JointTerms {
    /// No per-joint terms: the rigid bodies alone.
    pub const NONE: JointTerms = JointTerms {
        viscous: false,
        coulomb: false,
        offset: false,
        spring: false,
    };
    /// Every term.
    pub const ALL: JointTerms = JointTerms {
        viscous: true,
        coulomb: true,
        offset: true,
        spring: true,
    };

    /// The names of the chosen terms, in column order.
    pub fn names(&self) -> Vec<&'static str> {
        [
            (self.viscous, "fv"),
            (self.coulomb, "fc"),
            (self.offset, "tau0"),
            (self.spring, "ks"),
        ]
        .iter()
        .filter(|(on, _)| *on)
        .map(|(_, n)| *n)
        .collect()
    }

    /// The number of columns per joint.
    pub fn len(&self) -> usize {
        self.names().len()
    }

    /// Whether no term is chosen.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The columns of one joint at (q, q̇), in order, into `out` (length [`JointTerms::len`]).
    pub(crate) fn columns(&self, q: f64, qd: f64, out: &mut [f64]) {
        let mut c = 0;
        for (on, v) in [
            (self.viscous, qd),
            (self.coulomb, sign(qd)),
            (self.offset, 1.0),
            (self.spring, q),
        ] {
            if on {
                out[c] = v;
                c += 1;
            }
        }
    }
}

impl std::str::FromStr for JointTerms {
    type Err = String;
    /// `none`, `all`, or a comma list of `viscous`, `coulomb`, `offset`, `spring`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "none" => return Ok(Self::NONE),
            "all" => return Ok(Self::ALL),
            _ => {}
        }
        let mut t = Self::NONE;
        for part in s.split(',') {
            match part.trim() {
                "viscous" => t.viscous = true,
                "coulomb" => t.coulomb = true,
                "offset" => t.offset = true,
                "spring" => t.spring = true,
                other => {
                    return Err(format!(
                        "the joint terms: '{other}' is not one of none, all, viscous, coulomb, offset, spring"
                    ))
                }
            }
        }
        Ok(t)
    }
}

/// `sign(x)`, 0 at 0.
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Per-joint values of the terms (model order), as a plant's ground truth or an estimate.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointFriction {
    /// Viscous friction per joint.
    pub viscous: Vec<f64>,
    /// Coulomb friction per joint.
    pub coulomb: Vec<f64>,
    /// Offset per joint.
    pub offset: Vec<f64>,
    /// Spring stiffness per joint.
    pub spring: Vec<f64>,
}

impl JointFriction {
    /// The effort of joint k at (q, q̇).
    pub fn effort(&self, k: usize, q: f64, qd: f64) -> f64 {
        let at = |v: &Vec<f64>| v.get(k).copied().unwrap_or(0.0);
        at(&self.viscous) * qd
            + at(&self.coulomb) * sign(qd)
            + at(&self.offset)
            + at(&self.spring) * q
    }

    /// The values of joint k in the column order of `terms`.
    pub fn parameters(&self, terms: &JointTerms, k: usize) -> Vec<f64> {
        let at = |v: &Vec<f64>| v.get(k).copied().unwrap_or(0.0);
        [
            (terms.viscous, at(&self.viscous)),
            (terms.coulomb, at(&self.coulomb)),
            (terms.offset, at(&self.offset)),
            (terms.spring, at(&self.spring)),
        ]
        .iter()
        .filter(|(on, _)| *on)
        .map(|(_, v)| *v)
        .collect()
    }
}
