//! One `BODY` mapping → [`Body`], as `loadRigidBodyAttribs` + `afRigidBody::createFromAttribs`
//! build it (docs/adf.md §3).
use crate::inertia::{
    aabb, ambf_box_inertia, box_inertia, shift_inertia, vertex_mean, volume_properties,
};
use crate::mesh::{load_mesh, Mesh, MeshError};
use crate::paths::resolve_mesh_path;
use crate::yaml::{as_sequence, Ctx, Node};
use crate::{
    AdfError, Body, CollisionMeshType, ComSource, InertiaMode, InertiaSource, LoadOptions, Warning,
};
use ambf_spatial::{Mat3, Se3, Vec3};
use std::borrow::Cow;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// World gravity when nothing overrides it (the Bullet world default, also world.yaml's).
pub const WORLD_GRAVITY: Vec3 = Vec3::new(0.0, 0.0, -9.81);
/// Distance between the given COM and the mesh volume centroid above which we warn.
pub const COM_MISMATCH_WARN: f64 = 0.005;

/// What the loader shares between bodies of one file.
pub(crate) struct BodyEnv<'a> {
    pub file: &'a Path,
    pub model_low_path: Option<String>,
    pub model_gravity: Option<Vec3>,
    pub opts: &'a LoadOptions,
    /// Meshes already read in this load (a file used by several bodies is parsed once).
    pub meshes: HashMap<PathBuf, Rc<Mesh>>,
    pub warnings: Vec<Warning>,
}

impl BodyEnv<'_> {
    fn mesh(&mut self, ctx: &Ctx, path: &Path, at: &Node) -> Result<Rc<Mesh>, AdfError> {
        if let Some(m) = self.meshes.get(path) {
            return Ok(m.clone());
        }
        let m = load_mesh(path).map_err(|e| {
            let what = match e {
                MeshError::NotFound => "does not exist".to_string(),
                other => format!("cannot be used: {other}"),
            };
            ctx.err(at, format!("collision mesh '{}' {what}", path.display()))
        })?;
        let m = Rc::new(m);
        self.meshes.insert(path.to_path_buf(), m.clone());
        Ok(m)
    }
}

/// A collision primitive: its pose in the body frame and its AABB half extents in its own frame.
struct Primitive {
    offset: Se3,
    half: Vec3,
    plane: bool,
}

enum Geometry<'n, 'a> {
    Mesh { path: PathBuf, node: &'n Node<'a> },
    Primitives(Vec<Primitive>),
    None,
}

fn primitive<'a>(
    ctx: &Ctx,
    shape: &Node<'a>,
    geometry: Option<&Node<'a>>,
    offset: Se3,
    at: &Node<'a>,
) -> Result<Option<Primitive>, AdfError> {
    let kind = ctx.str_of(shape, "shape")?.to_ascii_lowercase();
    let g = match geometry {
        Some(g) => g,
        None => return Err(ctx.err(at, format!("collision shape '{kind}' has no geometry"))),
    };
    let axis_z = |h_axis: f64, r: f64, axis: &str| match axis {
        "x" | "X" => Vec3::new(h_axis, r, r),
        "y" | "Y" => Vec3::new(r, h_axis, r),
        _ => Vec3::new(r, r, h_axis),
    };
    let axis = ctx.opt_str(g, "axis")?.unwrap_or_else(|| "z".into());
    let num = |k: &str| -> Result<f64, AdfError> { ctx.f64_of(ctx.require(g, k, &ctx.loc(g))?, k) };
    let half = match kind.as_str() {
        "box" => Vec3::new(num("x")?, num("y")?, num("z")?) * 0.5,
        "sphere" => Vec3::repeat(num("radius")?),
        "cylinder" | "capsule" | "cone" => {
            let (r, h) = (num("radius")?, num("height")?);
            axis_z(h * 0.5, r, &axis)
        }
        "plane" => {
            return Ok(Some(Primitive {
                offset,
                half: Vec3::zeros(),
                plane: true,
            }))
        }
        _ => return Ok(None),
    };
    Ok(Some(Primitive {
        offset,
        half: half.abs(),
        plane: false,
    }))
}

fn collision_geometry<'n, 'a>(
    env: &BodyEnv,
    ctx: &Ctx,
    node: &'n Node<'a>,
    inertial_offset: Option<Se3>,
) -> Result<Geometry<'n, 'a>, AdfError> {
    if let Some(shape) = ctx.get(node, "collision shape") {
        // A missing `collision offset` defaults to the `inertial offset` (l.581–586).
        let offset = match ctx.get(node, "collision offset") {
            Some(o) => ctx.pose_of(o, "collision offset")?,
            None => inertial_offset.unwrap_or_default(),
        };
        let g = ctx.get(node, "collision geometry");
        let p = primitive(ctx, shape, g, offset, shape)?;
        return Ok(Geometry::Primitives(p.into_iter().collect()));
    }
    if let Some(list) = ctx.get(node, "compound collision shape") {
        let items = as_sequence(list)
            .ok_or_else(|| ctx.err(list, "`compound collision shape` must be a list"))?;
        let mut out = Vec::new();
        for it in items {
            let shape = ctx.require(it, "shape", &ctx.loc(it))?;
            let offset = match ctx.get(it, "offset") {
                Some(o) => ctx.pose_of(o, "offset")?,
                None => Se3::identity(),
            };
            out.extend(primitive(ctx, shape, ctx.get(it, "geometry"), offset, it)?);
        }
        return Ok(Geometry::Primitives(out));
    }
    let mesh_node = ctx
        .get(node, "collision mesh")
        .or_else(|| ctx.get(node, "mesh"));
    if let Some(m) = mesh_node {
        let file = ctx.str_of(m, "collision mesh")?;
        let body_dir = match ctx.opt_str(node, "low resolution path")? {
            Some(p) => Some(p),
            None => ctx.opt_str(node, "high resolution path")?,
        };
        let path = resolve_mesh_path(
            env.file,
            env.model_low_path.as_deref(),
            body_dir.as_deref(),
            &file,
        );
        return Ok(Geometry::Mesh { path, node: m });
    }
    Ok(Geometry::None)
}

fn mesh_type(
    ctx: &Ctx,
    node: &Node,
    warnings: &mut Vec<Warning>,
) -> Result<CollisionMeshType, AdfError> {
    let Some(n) = ctx.get(node, "collision mesh type") else {
        return Ok(CollisionMeshType::ConcaveMesh);
    };
    let s = ctx.str_of(n, "collision mesh type")?;
    Ok(match s.as_str() {
        "CONVEX_HULL" | "convex_hull" | "hull" => CollisionMeshType::ConvexHull,
        "CONVEX_MESH" | "convex_mesh" => CollisionMeshType::ConvexMesh,
        "TRIMESH" | "CONCAVE_MESH" | "trimesh" => CollisionMeshType::ConcaveMesh,
        "POINT_CLOUD" | "point_cloud" => CollisionMeshType::PointCloud,
        other => {
            warnings.push(ctx.warn(
                n,
                format!("collision mesh type '{other}' not understood; AMBF uses CONCAVE_MESH"),
            ));
            CollisionMeshType::ConcaveMesh
        }
    })
}

/// The AABB-box inertia of primitives in the COM frame (children at `T_ib⁻¹ · offset`).
fn primitives_box_inertia(prims: &[Primitive], t_ib: &Se3, mass: f64) -> Vec3 {
    if prims.len() == 1 && prims.first().is_some_and(|p| p.plane) {
        return Vec3::zeros(); // a bare btStaticPlaneShape
    }
    let mut corners = Vec::with_capacity(prims.len() * 2);
    for p in prims.iter().filter(|p| !p.plane) {
        let x = t_ib.inv_mul(&p.offset);
        let c = x.trans;
        let h = x.rot.abs() * p.half;
        corners.push(c - h);
        corners.push(c + h);
    }
    match aabb(&corners) {
        Some((lo, hi)) => box_inertia(mass, &(hi - lo)),
        None => Vec3::zeros(),
    }
}

pub(crate) fn parse_body(
    env: &mut BodyEnv,
    id: &str,
    key: &Node,
    node: &Node,
) -> Result<Body, AdfError> {
    let ctx = Ctx {
        file: env.file,
        object: id,
    };
    let at = ctx.loc(key);
    let name = match ctx.opt_str(node, "name")? {
        Some(n) => n.replace(' ', ""),
        None => {
            env.warnings
                .push(ctx.warn(key, "body has no `name`; using its identifier"));
            id.trim_start_matches("BODY ").replace(' ', "")
        }
    };
    let location = match ctx.get(node, "location") {
        Some(l) => ctx.pose_of(l, "location")?,
        None => Se3::identity(),
    };
    let scale = ctx.f64_or(node, "scale", 1.0)?;

    // getInertialAttrisFromNode: without `mass` it returns before reading inertia and offset.
    let (mass, inertia_given, offset_given) = match ctx.get(node, "mass") {
        None => {
            env.warnings.push(ctx.warn(
                key,
                "body has no `mass`: AMBF uses 1 kg and estimates the inertia and the inertial \
                 offset (ignoring `inertia` and `inertial offset`)",
            ));
            (1.0, None, None)
        }
        Some(m) => {
            let mass = ctx.f64_of(m, "mass")?;
            if mass < 0.0 {
                return Err(ctx.err(m, format!("`mass` must not be negative, got {mass}")));
            }
            let inertia = match ctx.get(node, "inertia") {
                Some(i) => Some(ctx.triple(i, "inertia", ["ix", "iy", "iz"])?),
                None => None,
            };
            let offset = match ctx.get(node, "inertial offset") {
                Some(o) => Some(ctx.pose_of(o, "inertial offset")?),
                None => None,
            };
            (mass, inertia, offset)
        }
    };
    let margin = ctx.f64_or(node, "collision margin", 0.001)?;
    let collision_mesh_type = mesh_type(&ctx, node, &mut env.warnings)?;
    let geometry = collision_geometry(env, &ctx, node, offset_given)?;

    let gravity = match env.opts.gravity {
        Some(g) => g,
        None => match ctx.get(node, "gravity") {
            Some(g) => ctx.vec3_of(g, "gravity")?,
            None => env.model_gravity.unwrap_or(WORLD_GRAVITY),
        },
    };
    let (mut damping_linear, mut damping_angular) = (0.04, 0.1);
    if let Some(d) = ctx.get(node, "damping") {
        damping_linear = ctx.f64_or(d, "linear", 0.04)?;
        damping_angular = ctx.f64_or(d, "angular", 0.1)?;
        if !(0.0..=1.0).contains(&damping_linear) || !(0.0..=1.0).contains(&damping_angular) {
            env.warnings
                .push(ctx.warn(d, "body damping outside [0, 1] is clamped by Bullet"));
        }
        damping_linear = damping_linear.clamp(0.0, 1.0);
        damping_angular = damping_angular.clamp(0.0, 1.0);
    }
    let passive = ctx.bool_or(node, "passive", false)?;

    // Load the mesh only if something depends on it.
    let is_static = mass == 0.0;
    let need_offset = offset_given.is_none();
    let need_inertia = !is_static && inertia_given.is_none();
    let mode = env.opts.inertia;
    let mesh_mode = mode == InertiaMode::Mesh && (need_inertia || need_offset);
    let (collision_mesh, mesh) = match &geometry {
        Geometry::Mesh { path, node: mnode } => {
            let m = if need_offset || need_inertia || mesh_mode {
                Some(env.mesh(&ctx, path, mnode)?)
            } else {
                None
            };
            (Some(path.clone()), m)
        }
        _ => (None, None),
    };
    let verts: Option<Cow<[Vec3]>> = mesh.as_ref().map(|m| {
        if scale == 1.0 {
            Cow::Borrowed(m.vertices.as_slice())
        } else {
            Cow::Owned(m.vertices.iter().map(|v| v * scale).collect())
        }
    });
    let volume = match (&mesh, &verts) {
        (Some(m), Some(v)) if mesh_mode => match volume_properties(v, &m.triangles) {
            Ok(p) => Some(p),
            Err(e) => {
                let at = match &geometry {
                    Geometry::Mesh { node, .. } => *node,
                    _ => key,
                };
                env.warnings.push(ctx.warn(
                    at,
                    format!("{e}; falling back to AMBF's inertia / offset estimate"),
                ));
                None
            }
        },
        _ => None,
    };
    if mode == InertiaMode::Mesh && need_inertia && !matches!(geometry, Geometry::Mesh { .. }) {
        env.warnings.push(ctx.warn(
            key,
            "InertiaMode::Mesh needs a collision mesh; using AMBF's estimate",
        ));
    }

    // The inertial (COM) frame.
    let (inertial_offset, com_source) = match (offset_given, &volume, &verts) {
        (Some(o), _, _) => (o, ComSource::Given),
        (None, Some(p), _) => (Se3::from_translation(p.centroid), ComSource::MeshVolume),
        (None, None, Some(v)) => match vertex_mean(v) {
            Some(c) => (Se3::from_translation(c), ComSource::VertexMean),
            None => (Se3::identity(), ComSource::Identity),
        },
        (None, None, None) => (Se3::identity(), ComSource::Identity),
    };
    if let (Some(o), Some(p)) = (offset_given, &volume) {
        let d = (o.trans - p.centroid).norm();
        if need_inertia && d > COM_MISMATCH_WARN {
            env.warnings.push(ctx.warn(
                key,
                format!(
                    "the mesh volume centroid is {:.1} mm from the given inertial offset; the \
                     inertia is shifted to the given COM",
                    d * 1e3
                ),
            ));
        }
    }

    // The inertia about the COM, in COM-frame axes.
    let (inertia, inertia_source) = if is_static {
        (
            Mat3::from_diagonal(&inertia_given.unwrap_or_default()),
            InertiaSource::Static,
        )
    } else if let Some(i) = inertia_given {
        (Mat3::from_diagonal(&i), InertiaSource::Given)
    } else if let Some(p) = &volume {
        let density = mass / p.volume;
        let i_c = p.inertia_about_centroid * density;
        let i_p = shift_inertia(&i_c, mass, &(inertial_offset.trans - p.centroid));
        let r = inertial_offset.rot;
        (r.transpose() * i_p * r, InertiaSource::MeshVolume)
    } else {
        let diag = match (&geometry, &verts) {
            (Geometry::Mesh { .. }, Some(v)) => {
                ambf_box_inertia(v, &inertial_offset.rot, mass, margin, collision_mesh_type)
            }
            (Geometry::Primitives(p), _) => primitives_box_inertia(p, &inertial_offset, mass),
            _ => {
                env.warnings.push(ctx.warn(
                    key,
                    "no inertia and no collision geometry: AMBF's empty shape gives zero \
                     inertia (infinite rotational inertia in Bullet)",
                ));
                Vec3::zeros()
            }
        };
        (Mat3::from_diagonal(&diag), InertiaSource::AmbfEstimate)
    };

    check_inertia(
        &ctx,
        node,
        key,
        env,
        is_static,
        mass,
        &inertia,
        &inertial_offset,
        scale,
    )?;

    Ok(Body {
        id: id.to_string(),
        name,
        loc: at,
        mass,
        location,
        inertial_offset,
        com_source,
        inertia,
        inertia_source,
        scale,
        gravity,
        damping_linear,
        damping_angular,
        collision_mesh,
        collision_mesh_type,
        collision_margin: margin,
        passive,
    })
}

/// What no rigid body can have: a non-finite mass, inertia or COM (e.g. a `scale` or `mass` so
/// large that the estimate overflows) and negative principal moments are errors; moments that
/// break the triangle inequality (I_x + I_y ≥ I_z and its permutations) are warned about,
/// since AMBF simulates them, but no mass distribution has them.
#[allow(clippy::too_many_arguments)]
fn check_inertia(
    ctx: &Ctx,
    node: &Node,
    key: &Node,
    env: &mut BodyEnv,
    is_static: bool,
    mass: f64,
    inertia: &Mat3,
    offset: &Se3,
    scale: f64,
) -> Result<(), AdfError> {
    if is_static {
        return Ok(());
    }
    let at = ctx.get(node, "inertia").unwrap_or(key);
    let finite = inertia.iter().all(|x| x.is_finite())
        && offset.trans.iter().all(|x| x.is_finite())
        && offset.rot.iter().all(|x| x.is_finite());
    if !finite {
        return Err(ctx.err(
            at,
            format!(
                "the inertia or inertial offset of this body is not finite (mass {mass} kg, \
                 scale {scale:e}): the numbers overflow"
            ),
        ));
    }
    match ambf_spatial::principal_moments(inertia, 1e-9) {
        ambf_spatial::PrincipalMoments::Negative(d) => {
            return Err(ctx.err(
                at,
                format!(
                    "principal moments of inertia must not be negative, got ({}, {}, {}) kg m²",
                    d.x, d.y, d.z
                ),
            ));
        }
        ambf_spatial::PrincipalMoments::BreaksTriangle(d) => {
            env.warnings.push(ctx.warn(
                at,
                format!(
                    "no rigid body has the principal moments ({}, {}, {}) kg m²: each must be at \
                     most the sum of the other two (AMBF simulates them anyway)",
                    d.x, d.y, d.z
                ),
            ));
        }
        ambf_spatial::PrincipalMoments::Physical(_) => {}
    }
    Ok(())
}
