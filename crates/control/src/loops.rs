//! How a control law treats the kinematic loops of a model (the MTM's parallelogram, the PSM's
//! and ECM's): one definition, parsed the same way by scenario files, the CLI and Python.
use ambf_algorithms::LoopData;
use ambf_model::Model;
use std::fmt;
use std::str::FromStr;

/// The dynamics a control law is written in on a model with loop closures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum Loops {
    /// `cut`: the spanning tree, the loops' closing joints cut; every tree joint is a
    /// coordinate and receives an effort (the "serial" arm of earlier dVRK code).
    #[default]
    Cut,
    /// `closed`: the closed mechanism in actuated coordinates (the ADF's non-passive tree
    /// joints; `M_a = GᵀMG`, `J_a = JG`, Featherstone 2008 §8.3); the passive joints receive
    /// zero effort. On a model without loop closures G = I: the tree law.
    Closed,
}

impl Loops {
    /// Every spelling [`Loops::from_str`] accepts.
    pub const NAMES: [&'static str; 2] = ["cut", "closed"];

    /// The keyword (`cut`, `closed`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Cut => "cut",
            Self::Closed => "closed",
        }
    }

    /// The model indices of the joints that receive efforts: every joint, or the actuated ones.
    pub fn coordinates(self, model: &Model) -> Vec<usize> {
        match self {
            Self::Cut => (0..model.nv).collect(),
            Self::Closed => LoopData::new(model).actuated,
        }
    }

    /// A note for the user when `closed` asks for nothing: the model has no loop closures, so
    /// the closed law is the tree law.
    pub fn note(self, model: &Model) -> Option<String> {
        (self == Self::Closed && model.loops.is_empty()).then(|| {
            "loops = closed: the model has no loop closures, so the closed law is the tree law"
                .to_string()
        })
    }
}

impl fmt::Display for Loops {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Loops {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "cut" => Ok(Self::Cut),
            "closed" => Ok(Self::Closed),
            _ => Err(format!("loops must be 'cut' or 'closed', got {s:?}")),
        }
    }
}
