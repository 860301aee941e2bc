//! A peer's joint order and the model's: AMBF publishes and commands the active joints of a
//! root body in its own order (not the kinematic one), a CRTK arm in its `measured_js.name`
//! order. A [`JointMap`] matches the peer's names to model coordinates once; copying through it
//! is then a gather or a scatter with no lookup and no allocation.
use crate::Model;

/// Peer slot ↔ model coordinate, built by name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JointMap {
    /// Per peer slot, the model coordinate it carries (`None`: a joint the model has no
    /// coordinate for, e.g. an AMBF active joint that closes a loop).
    slots: Vec<Option<usize>>,
    /// The peer's names, as given.
    names: Vec<String>,
    /// Model coordinates no slot carries (a closed arm's passive joints).
    unmapped: Vec<usize>,
}

/// Names a peer lists that do not match the model the way the caller needs.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}", self.describe())]
pub struct JointMapError {
    /// Peer names that are no joint of the model.
    pub unknown: Vec<String>,
    /// Peer names listed more than once.
    pub repeated: Vec<String>,
    /// Model joints the caller needs and the peer does not list.
    pub missing: Vec<String>,
}

impl JointMapError {
    fn describe(&self) -> String {
        let mut parts = Vec::new();
        if !self.unknown.is_empty() {
            parts.push(format!(
                "it lists joints the model does not have: {}",
                self.unknown.join(", ")
            ));
        }
        if !self.repeated.is_empty() {
            parts.push(format!("it lists twice: {}", self.repeated.join(", ")));
        }
        if !self.missing.is_empty() {
            parts.push(format!(
                "it does not list the model's joints {}",
                self.missing.join(", ")
            ));
        }
        parts.join("; ")
    }
}

impl JointMap {
    /// Matches `names` (a peer's joint list) to `model`'s coordinates by name (the spellings
    /// [`Model::joint_index`] accepts). A name the model does not know is an error unless it
    /// is one of the model's loop-closing joints (AMBF lists active closures); `required`
    /// model coordinates must all be listed.
    pub fn new<S: AsRef<str>>(
        model: &Model,
        names: &[S],
        required: &[usize],
    ) -> Result<JointMap, JointMapError> {
        let mut err = JointMapError {
            unknown: Vec::new(),
            repeated: Vec::new(),
            missing: Vec::new(),
        };
        let mut slots = Vec::with_capacity(names.len());
        let mut seen = vec![false; model.nv];
        for name in names {
            let name = name.as_ref();
            match model.joint_index(name) {
                Some(k) if seen[k] => err.repeated.push(name.to_string()),
                Some(k) => {
                    seen[k] = true;
                    slots.push(Some(k));
                    continue;
                }
                None if model.loops.iter().any(|l| l.name == name) => {}
                None => err.unknown.push(name.to_string()),
            }
            slots.push(None);
        }
        let names_of = |k: usize| model.joints[k + 1].name.clone();
        err.missing = required
            .iter()
            .filter(|&&k| !seen.get(k).copied().unwrap_or(false))
            .map(|&k| names_of(k))
            .collect();
        if !(err.unknown.is_empty() && err.repeated.is_empty() && err.missing.is_empty()) {
            return Err(err);
        }
        Ok(JointMap {
            slots,
            names: names.iter().map(|n| n.as_ref().to_string()).collect(),
            unmapped: (0..model.nv).filter(|&k| !seen[k]).collect(),
        })
    }

    /// AMBF's active-joint order of the model's root (what AMBF publishes and reads).
    pub fn ambf(model: &Model) -> Result<JointMap, JointMapError> {
        JointMap::new(model, &model.ambf_active_joints, &[])
    }

    /// The number of peer slots.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// `true` when the peer lists no joint.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// The peer's names, in its order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Model coordinates no peer slot carries.
    pub fn unmapped(&self) -> &[usize] {
        &self.unmapped
    }

    /// Per peer slot, the model coordinate (`None` for a loop-closing joint).
    pub fn slots(&self) -> &[Option<usize>] {
        &self.slots
    }

    /// `true` when `names` is the list this map was built from (a peer that restarted with
    /// another file lists other names).
    pub fn matches<S: AsRef<str>>(&self, names: &[S]) -> bool {
        names.len() == self.names.len()
            && names.iter().zip(&self.names).all(|(a, b)| a.as_ref() == b)
    }

    /// Scatters peer-order values into model order: `model[k] = peer[slot]` for every mapped
    /// slot; model entries no slot carries are left as they are. `peer` must have
    /// [`JointMap::len`] entries.
    pub fn to_model<T: Copy + Into<f64>>(&self, peer: &[T], model: &mut [f64]) {
        for (slot, v) in self.slots.iter().zip(peer) {
            if let Some(k) = slot {
                model[*k] = (*v).into();
            }
        }
    }

    /// Gathers model-order values in peer order: per slot, `Some(model[k])`, or `None` for a
    /// slot with no model coordinate.
    pub fn gather<'a>(&'a self, model: &'a [f64]) -> impl Iterator<Item = Option<f64>> + 'a {
        self.slots.iter().map(move |s| s.map(|k| model[k]))
    }
}
