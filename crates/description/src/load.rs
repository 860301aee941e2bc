//! The model file: top-level keys, the `bodies` and `joints` lists, and the entry points.
use crate::body::{parse_body, BodyEnv};
use crate::joint::parse_joint;
use crate::yaml::{as_mapping_node, as_sequence, loc_of, parse, scalar_string, Ctx, Node};
use crate::{AdfError, AdfModel, LoadOptions, SourceLoc};
use std::collections::HashMap;
use std::path::Path;

/// Reads and loads an ADF model file (see [`load_adf_str`]).
pub fn load_adf(path: &Path, opts: &LoadOptions) -> Result<AdfModel, AdfError> {
    let source = crate::input_file::read_input_text(path).map_err(|message| AdfError {
        loc: SourceLoc {
            file: path.to_path_buf(),
            line: 0,
            column: 0,
        },
        object: String::new(),
        message: format!("cannot read the file: {message}"),
    })?;
    load_adf_str(&source, path, opts)
}

/// The identifiers of a top-level list (`bodies` / `joints`), with their nodes.
fn id_list<'n, 'a>(
    ctx: &Ctx,
    root: &'n Node<'a>,
    key: &str,
    at: &SourceLoc,
) -> Result<Vec<(String, &'n Node<'a>)>, AdfError> {
    let list = ctx.require(root, key, at)?;
    let items = as_sequence(list)
        .ok_or_else(|| ctx.err(list, format!("`{key}` must be a list of identifiers")))?;
    items
        .iter()
        .map(|it| {
            scalar_string(it)
                .map(|s| (s, it))
                .ok_or_else(|| ctx.err(it, format!("an entry of `{key}` must be an identifier")))
        })
        .collect()
}

/// Loads an ADF model from `source`; `path` names the file in messages and is the base for
/// relative mesh paths.
pub fn load_adf_str(source: &str, path: &Path, opts: &LoadOptions) -> Result<AdfModel, AdfError> {
    let file_ctx = Ctx {
        file: path,
        object: "",
    };
    let top = SourceLoc {
        file: path.to_path_buf(),
        line: 1,
        column: 1,
    };
    let doc = parse(source, path)?;
    let root = match doc.as_ref().and_then(as_mapping_node) {
        Some(r) => r,
        None => {
            let loc = doc
                .as_ref()
                .map_or(top.clone(), |d| loc_of(path, &d.span.start));
            return Err(file_ctx.err_at(
                SourceLoc {
                    line: loc.line.max(1),
                    column: loc.column.max(1),
                    ..loc
                },
                "the top level of an ADF file must be a mapping (with `bodies` and `joints`)",
            ));
        }
    };
    // Top-level objects by identifier, with the key node (for its line).
    let mut objects: HashMap<String, (&Node, &Node)> = HashMap::new();
    if let Some(m) = root.data.as_mapping() {
        for (k, v) in m {
            if let Some(s) = scalar_string(k) {
                objects.entry(s).or_insert((k, v));
            }
        }
    }
    let body_ids = id_list(&file_ctx, root, "bodies", &top)?;
    let joint_ids = id_list(&file_ctx, root, "joints", &top)?;
    let namespace = file_ctx.opt_str(root, "namespace")?.unwrap_or_default();
    let model_gravity = match file_ctx.get(root, "gravity") {
        Some(g) => Some(file_ctx.vec3_of(g, "gravity")?),
        None => None,
    };
    let mut env = BodyEnv {
        file: path,
        model_low_path: file_ctx.opt_str(root, "low resolution path")?,
        model_gravity,
        opts,
        meshes: HashMap::new(),
        warnings: Vec::new(),
    };

    let lookup = |id: &str, entry: &Node, kind: &str| -> Result<(&Node, &Node), AdfError> {
        let ctx = Ctx {
            file: path,
            object: id,
        };
        match objects.get(id) {
            Some((k, v)) if as_mapping_node(v).is_some() => Ok((*k, *v)),
            Some((k, _)) => Err(ctx.err(k, format!("{kind} '{id}' is not a mapping"))),
            None => Err(ctx.err(
                entry,
                format!("{kind} '{id}' is listed but has no mapping in the file"),
            )),
        }
    };

    let mut bodies = Vec::with_capacity(body_ids.len());
    let mut body_names = HashMap::new();
    for (id, entry) in &body_ids {
        let (k, v) = lookup(id, entry, "body")?;
        let body = parse_body(&mut env, id, k, v)?;
        let earlier = body_names.insert(body.name.clone(), bodies.len());
        if let Some(i) = earlier {
            let b: &crate::Body = &bodies[i];
            return Err(duplicate(
                path, "body", &body.id, &body.name, &body.loc, &b.id, &b.loc,
            ));
        }
        bodies.push(body);
    }
    let mut warnings = env.warnings;
    // Bodies the file defines but does not list: a joint naming one gets a precise message.
    let ids: HashMap<String, usize> = bodies
        .iter()
        .enumerate()
        .map(|(i, b)| (b.id.clone(), i))
        .collect();
    let unlisted = objects
        .keys()
        .filter(|k| k.starts_with("BODY") && !ids.contains_key(k.as_str()))
        .cloned()
        .collect();
    let body_lookup = crate::joint::BodyLookup {
        bodies: &bodies,
        ids,
        unlisted,
    };
    let mut joints = Vec::with_capacity(joint_ids.len());
    let mut joint_names = HashMap::new();
    for (id, entry) in &joint_ids {
        let (k, v) = lookup(id, entry, "joint")?;
        let joint = parse_joint(path, &namespace, &body_lookup, id, k, v, &mut warnings)?;
        let earlier = joint_names.insert(joint.name.clone(), joints.len());
        if let Some(i) = earlier {
            let j: &crate::Joint = &joints[i];
            return Err(duplicate(
                path,
                "joint",
                &joint.id,
                &joint.name,
                &joint.loc,
                &j.id,
                &j.loc,
            ));
        }
        joints.push(joint);
    }
    Ok(AdfModel {
        path: path.to_path_buf(),
        namespace,
        bodies,
        joints,
        warnings,
    })
}

/// A body's or joint's AMBF name (spaces removed) must be its own: AMBF would rename a
/// duplicate with a numeric suffix, so its topics and joint names would not be the file's.
fn duplicate(
    path: &Path,
    kind: &str,
    id: &str,
    name: &str,
    loc: &SourceLoc,
    other_id: &str,
    other_loc: &SourceLoc,
) -> AdfError {
    let ctx = Ctx {
        file: path,
        object: id,
    };
    ctx.err_at(
        loc.clone(),
        format!(
            "{kind} name '{name}' is also the name of {other_id} (line {}); AMBF renames a \
             duplicate with a numeric suffix, so give each {kind} its own name",
            other_loc.line
        ),
    )
}
