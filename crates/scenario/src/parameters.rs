//! A parameter file on top of a model: the link inertias that `ambf-force identify --out`
//! writes (per link `mass`, `com` and `inertia` about the COM, in the model's link frames)
//! replace the file's. Links the file does not list keep theirs; its `joints` (friction,
//! offset, spring) and `base_parameters` sections are the identification's record and are not
//! part of the rigid-body model. Every error names the file, line and key. A link whose
//! inertia no rigid body can have (mass not positive, inertia about the COM not positive
//! semidefinite or breaking the triangle inequality) is refused: the dynamics need a positive
//! definite M.
use crate::error::ScenarioError;
use crate::tree::{parse, Ctx};
use ambf_model::Model;
use ambf_spatial::{principal_moments, Inertia, Mat3, PrincipalMoments, Vec3};
use std::path::Path;

/// `model` with the link inertias of the parameter file at `path` (see the module docs).
pub fn apply_parameter_file(model: &Model, path: &Path) -> Result<Model, ScenarioError> {
    let text = ambf_description::input_file::read_input_text(path)
        .map_err(|e| ScenarioError::file(path, format!("cannot read the parameter file: {e}")))?;
    let root = parse(&text, path)?;
    let c = Ctx {
        file: path,
        object: "parameters",
    };
    c.map(
        &root,
        "the parameter file",
        &["model", "loops", "links", "joints", "base_parameters"],
    )?;
    let mut out = model.clone();
    let Some(links) = root.get("links") else {
        return Err(c.err(&root, "the parameter file has no `links`"));
    };
    let entries = links.entries().ok_or_else(|| {
        c.err(
            links,
            "`links` must be a mapping from link name to {mass, com, inertia}",
        )
    })?;
    for (name, origin, v) in entries {
        let Some(link) = model.link_index(name).filter(|&l| l > 0) else {
            return Err(c.err_at(
                origin,
                format!(
                    "`{name}` is not a moving link of {} (links: {})",
                    model.source.display(),
                    model.link_names[1..].join(", ")
                ),
            ));
        };
        let what = format!("links.{name}");
        c.map(v, &what, &["mass", "com", "inertia"])?;
        let mass = c.f64(c.require(v, "mass", &what)?, &format!("{what}.mass"))?;
        let com = c.numbers(c.require(v, "com", &what)?, &format!("{what}.com"), 3)?;
        let inode = c.require(v, "inertia", &what)?;
        let iwhat = format!("{what}.inertia");
        c.map(inode, &iwhat, &["ixx", "iyy", "izz", "ixy", "ixz", "iyz"])?;
        let get = |k: &str| -> Result<f64, ScenarioError> {
            c.f64(c.require(inode, k, &iwhat)?, &format!("{iwhat}.{k}"))
        };
        let (ixx, iyy, izz) = (get("ixx")?, get("iyy")?, get("izz")?);
        let (ixy, ixz, iyz) = (get("ixy")?, get("ixz")?, get("iyz")?);
        if mass <= 0.0 {
            return Err(c.err(v, format!("{what}: mass {mass} kg must be positive")));
        }
        let ic = Mat3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        if let PrincipalMoments::Negative(m) | PrincipalMoments::BreaksTriangle(m) =
            principal_moments(&ic, 1e-12)
        {
            let (a, b, d) = (m.x, m.y, m.z);
            return Err(c.err(
                inode,
                format!(
                    "{what}: principal moments {a:.6e}, {b:.6e}, {d:.6e} kg·m² are not those of a rigid body (nonnegative, triangle inequality)"
                ),
            ));
        }
        out.inertias[link] = Inertia::from_com(mass, Vec3::new(com[0], com[1], com[2]), ic);
    }
    Ok(out)
}
