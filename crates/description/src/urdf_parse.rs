//! URDF reader: the links (inertials) and joints of a `<robot>` element, read with `roxmltree`
//! and checked to form one tree. Only the dynamics is kept: visual, collision, material,
//! transmission and Gazebo elements are ignored.
//!
//! URDF conventions, kept as written here (the model layer applies them): a joint frame is
//! `parent link frame · origin`; the child link frame is the joint frame; the axis is in the
//! joint frame; `rpy` is fixed-axis X-Y-Z, `R = Rz(y) · Ry(p) · Rx(r)`; the inertia tensor is
//! about the COM in the axes of the inertial frame `link frame · inertial origin`.
use crate::joint::edit_distance;
use crate::{AdfError, SourceLoc, Warning};
use ambf_spatial::{rpy_to_matrix, Mat3, Se3, Vec3};
use roxmltree::{Document, Node, ParsingOptions};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// URDF errors carry the file, line, column and object (`link x` / `joint y`) like ADF errors.
pub type UrdfError = AdfError;

/// An `<origin xyz rpy>` (metres, radians); absent means identity.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct UrdfOrigin {
    /// Translation (m) in the parent frame.
    pub xyz: Vec3,
    /// Fixed-axis roll, pitch, yaw: `R = Rz(y) · Ry(p) · Rx(r)`.
    pub rpy: Vec3,
}

impl UrdfOrigin {
    /// The pose `(R(rpy), xyz)` of the frame it defines in its parent frame.
    pub fn pose(&self) -> Se3 {
        Se3::new(rpy_to_matrix(self.rpy.x, self.rpy.y, self.rpy.z), self.xyz)
    }
}

/// A link's `<inertial>`: mass (kg) and inertia (kg m²) about the COM, in the axes of the
/// inertial frame `origin` (given in the link frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UrdfInertial {
    /// The inertial (COM) frame in the link frame.
    pub origin: UrdfOrigin,
    /// Mass (kg).
    pub mass: f64,
    /// Moment of inertia about the inertial frame's x axis (kg m²).
    pub ixx: f64,
    /// Product of inertia xy (kg m²; the tensor's entry, not its negative).
    pub ixy: f64,
    /// Product of inertia xz (kg m²).
    pub ixz: f64,
    /// Moment of inertia about y (kg m²).
    pub iyy: f64,
    /// Product of inertia yz (kg m²).
    pub iyz: f64,
    /// Moment of inertia about z (kg m²).
    pub izz: f64,
}

impl UrdfInertial {
    /// The symmetric inertia tensor `[[ixx ixy ixz] [ixy iyy iyz] [ixz iyz izz]]`.
    pub fn tensor(&self) -> Mat3 {
        Mat3::new(
            self.ixx, self.ixy, self.ixz, self.ixy, self.iyy, self.iyz, self.ixz, self.iyz,
            self.izz,
        )
    }
}

/// A `<link>`.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfLink {
    /// The `name` attribute.
    pub name: String,
    /// Where the element starts in the file.
    pub loc: SourceLoc,
    /// `None`: a massless link (a frame).
    pub inertial: Option<UrdfInertial>,
}

/// The joint types this project supports (`floating` and `planar` are rejected as
/// "not supported yet").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UrdfJointType {
    /// Rotation about the axis, within `limit`.
    Revolute,
    /// Rotation about the axis without limits.
    Continuous,
    /// Translation along the axis, within `limit`.
    Prismatic,
    /// No motion: the child is welded to the parent.
    Fixed,
}

impl UrdfJointType {
    /// The URDF `type` attribute's spelling.
    pub fn name(self) -> &'static str {
        match self {
            Self::Revolute => "revolute",
            Self::Continuous => "continuous",
            Self::Prismatic => "prismatic",
            Self::Fixed => "fixed",
        }
    }
}

/// `<limit lower upper effort velocity>` (rad or m, N m or N, rad/s or m/s); the position
/// limits default to 0 as the URDF specification says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UrdfLimit {
    /// Lower position limit (rad or m; default 0).
    pub lower: f64,
    /// Upper position limit (rad or m; default 0).
    pub upper: f64,
    /// Effort bound (N m or N; default 0).
    pub effort: f64,
    /// Velocity bound (rad/s or m/s; default 0).
    pub velocity: f64,
}

/// `<dynamics damping friction>` (N m s/rad or N s/m; N m or N).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct UrdfDynamics {
    /// Viscous damping (N m s/rad or N s/m).
    pub damping: f64,
    /// Coulomb friction (N m or N).
    pub friction: f64,
}

/// `<mimic joint multiplier offset>`: `q = multiplier · q_joint + offset` (noted, not enforced).
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfMimic {
    /// The joint mimicked.
    pub joint: String,
    /// `multiplier` (default 1).
    pub multiplier: f64,
    /// `offset` (rad or m; default 0).
    pub offset: f64,
}

/// A `<joint>`.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfJoint {
    /// The `name` attribute.
    pub name: String,
    /// Where the element starts in the file.
    pub loc: SourceLoc,
    /// The `type` attribute.
    pub joint_type: UrdfJointType,
    /// The parent link: an index into [`UrdfRobot::links`].
    pub parent: usize,
    /// The child link: an index into [`UrdfRobot::links`].
    pub child: usize,
    /// The joint frame in the parent link frame (= the child link frame at q = 0).
    pub origin: UrdfOrigin,
    /// Unit axis in the joint frame (default x); meaningless for fixed joints.
    pub axis: Vec3,
    /// `<limit>`, if given.
    pub limit: Option<UrdfLimit>,
    /// `<dynamics>`, if given.
    pub dynamics: Option<UrdfDynamics>,
    /// `<mimic>`, if given.
    pub mimic: Option<UrdfMimic>,
}

/// A loaded URDF file: one tree of links joined by joints.
#[derive(Clone, Debug)]
pub struct UrdfRobot {
    /// The file it was loaded from.
    pub path: PathBuf,
    /// The `<robot name>`.
    pub name: String,
    /// Links in file order.
    pub links: Vec<UrdfLink>,
    /// Joints in file order.
    pub joints: Vec<UrdfJoint>,
    /// Index of the root link (the one link that is no joint's child).
    pub root: usize,
    /// What the reader found off in the file (it loaded anyway).
    pub warnings: Vec<Warning>,
}

impl UrdfRobot {
    /// The joints whose parent is `link`, in file order.
    pub fn child_joints(&self, link: usize) -> impl Iterator<Item = &UrdfJoint> {
        self.joints.iter().filter(move |j| j.parent == link)
    }
}

/// Reads and loads a URDF file (see [`load_urdf_str`]).
pub fn load_urdf(path: &Path) -> Result<UrdfRobot, UrdfError> {
    let source = crate::input_file::read_input_text(path).map_err(|message| AdfError {
        loc: SourceLoc {
            file: path.to_path_buf(),
            line: 0,
            column: 0,
        },
        object: String::new(),
        message: format!("cannot read the file: {message}"),
    })?;
    load_urdf_str(&source, path)
}

/// Loads a URDF robot from `source`; `path` names the file in messages.
pub fn load_urdf_str(source: &str, path: &Path) -> Result<UrdfRobot, UrdfError> {
    let opts = ParsingOptions {
        allow_dtd: true,
        ..ParsingOptions::default()
    };
    let doc = Document::parse_with_options(source, opts).map_err(|e| {
        let p = e.pos();
        AdfError {
            loc: SourceLoc {
                file: path.to_path_buf(),
                line: p.row as usize,
                column: p.col as usize,
            },
            object: String::new(),
            message: format!("not a valid XML file: {e}"),
        }
    })?;
    let r = Reader {
        doc: &doc,
        file: path,
    };
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(r.err(
            robot.range().start,
            "",
            format!(
                "not a URDF file: the top element is <{}>, expected <robot>",
                robot.tag_name().name()
            ),
        ));
    }
    let name = robot.attribute("name").unwrap_or_default().to_string();
    let mut warnings = Vec::new();

    let mut links: Vec<UrdfLink> = Vec::new();
    let mut link_index: HashMap<String, usize> = HashMap::new();
    let mut raw_joints = Vec::new();
    let mut joint_names: HashMap<String, SourceLoc> = HashMap::new();
    for e in robot.children().filter(|n| n.is_element()) {
        match e.tag_name().name() {
            "link" => {
                let link = r.link(e)?;
                if let Some(&i) = link_index.get(&link.name) {
                    return Err(r.err(
                        e.range().start,
                        &format!("link {}", link.name),
                        format!(
                            "a second link named '{}' (the first is at {})",
                            link.name, links[i].loc
                        ),
                    ));
                }
                link_index.insert(link.name.clone(), links.len());
                links.push(link);
            }
            "joint" => {
                let j = r.joint(e, &mut warnings)?;
                if let Some(first) = joint_names.get(&j.name) {
                    return Err(r.err(
                        e.range().start,
                        &j.object(),
                        format!(
                            "a second joint named '{}' (the first is at {first})",
                            j.name
                        ),
                    ));
                }
                joint_names.insert(j.name.clone(), j.loc.clone());
                raw_joints.push(j);
            }
            _ => {}
        }
    }
    if links.is_empty() {
        return Err(r.err(robot.range().start, "", "<robot> has no <link>"));
    }

    let mut joints = Vec::with_capacity(raw_joints.len());
    for j in raw_joints {
        let parent = r.resolve_link(&link_index, &links, &j, &j.parent, "parent")?;
        let child = r.resolve_link(&link_index, &links, &j, &j.child, "child")?;
        if parent == child {
            return Err(r.err(
                j.child.pos,
                &j.object(),
                format!("the joint connects link '{}' to itself", j.child.name),
            ));
        }
        joints.push(UrdfJoint {
            name: j.name,
            loc: j.loc,
            joint_type: j.joint_type,
            parent,
            child,
            origin: j.origin,
            axis: j.axis,
            limit: j.limit,
            dynamics: j.dynamics,
            mimic: j.mimic,
        });
    }
    let root = check_tree(&links, &joints)?;
    Ok(UrdfRobot {
        path: path.to_path_buf(),
        name,
        links,
        joints,
        root,
        warnings,
    })
}

/// One tree: no link with two parents, exactly one root, every link reached from it (a link
/// not reached while every link but the root has a parent lies on a cycle).
fn check_tree(links: &[UrdfLink], joints: &[UrdfJoint]) -> Result<usize, UrdfError> {
    let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
    for (ji, j) in joints.iter().enumerate() {
        if let Some(first) = parent_joint[j.child] {
            let f = &joints[first];
            return Err(err_at(
                &j.loc,
                &format!("joint {}", j.name),
                format!(
                    "link '{}' has two parents: it is the child of joint '{}' ({}) and of this joint; a URDF is a tree (loops are not supported)",
                    links[j.child].name, f.name, f.loc
                ),
            ));
        }
        parent_joint[j.child] = Some(ji);
    }
    let roots: Vec<usize> = (0..links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    let root = match roots.as_slice() {
        [] => {
            let j = &joints[0];
            return Err(err_at(
                &j.loc,
                &format!("joint {}", j.name),
                "the joints form a cycle: every link is the child of a joint, so there is no root link",
            ));
        }
        [r] => *r,
        [a, b, ..] => {
            let (a, b) = (&links[*a], &links[*b]);
            return Err(err_at(
                &b.loc,
                &format!("link {}", b.name),
                format!(
                    "two root links (links that are no joint's child): '{}' ({}) and '{}'; a URDF must be one tree connected by joints",
                    a.name, a.loc, b.name
                ),
            ));
        }
    };
    let mut reached = vec![false; links.len()];
    reached[root] = true;
    let mut stack = vec![root];
    while let Some(l) = stack.pop() {
        for j in joints.iter().filter(|j| j.parent == l) {
            if !reached[j.child] {
                reached[j.child] = true;
                stack.push(j.child);
            }
        }
    }
    if let Some(l) = (0..links.len()).find(|&l| !reached[l]) {
        let j = parent_joint[l].map(|ji| &joints[ji]);
        let (loc, object) = match j {
            Some(j) => (&j.loc, format!("joint {}", j.name)),
            None => (&links[l].loc, format!("link {}", links[l].name)),
        };
        return Err(err_at(
            loc,
            &object,
            format!(
                "the joints form a cycle through link '{}': it is not reached from the root link '{}'",
                links[l].name, links[root].name
            ),
        ));
    }
    Ok(root)
}

fn err_at(loc: &SourceLoc, object: &str, message: impl Into<String>) -> UrdfError {
    AdfError {
        loc: loc.clone(),
        object: object.to_string(),
        message: message.into(),
    }
}

/// A link name as written in a joint's `<parent>` / `<child>`, with its text position.
struct LinkRef {
    name: String,
    pos: usize,
}

/// A joint before its link names are resolved.
struct RawJoint {
    name: String,
    loc: SourceLoc,
    joint_type: UrdfJointType,
    parent: LinkRef,
    child: LinkRef,
    origin: UrdfOrigin,
    axis: Vec3,
    limit: Option<UrdfLimit>,
    dynamics: Option<UrdfDynamics>,
    mimic: Option<UrdfMimic>,
}

impl RawJoint {
    fn object(&self) -> String {
        format!("joint {}", self.name)
    }
}

/// Typed, position-aware access to the parsed document.
struct Reader<'d, 'input> {
    doc: &'d Document<'input>,
    file: &'d Path,
}

impl Reader<'_, '_> {
    fn loc(&self, pos: usize) -> SourceLoc {
        let p = self.doc.text_pos_at(pos);
        SourceLoc {
            file: self.file.to_path_buf(),
            line: p.row as usize,
            column: p.col as usize,
        }
    }

    fn err(&self, pos: usize, object: &str, message: impl Into<String>) -> UrdfError {
        err_at(&self.loc(pos), object, message)
    }

    /// A required attribute, with the position of its value.
    fn required<'a>(
        &self,
        e: Node<'a, '_>,
        attr: &str,
        object: &str,
    ) -> Result<(&'a str, usize), UrdfError> {
        match e.attribute_node(attr) {
            Some(a) => Ok((a.value(), a.range_value().start)),
            None => Err(self.err(
                e.range().start,
                object,
                format!(
                    "<{}> is missing its `{attr}` attribute",
                    e.tag_name().name()
                ),
            )),
        }
    }

    /// An optional finite number attribute.
    fn number(&self, e: Node, attr: &str, object: &str) -> Result<Option<f64>, UrdfError> {
        let Some(a) = e.attribute_node(attr) else {
            return Ok(None);
        };
        let what = format!("<{} {attr}>", e.tag_name().name());
        let pos = a.range_value().start;
        match a.value().trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(Some(x)),
            Ok(x) => Err(self.err(
                pos,
                object,
                format!("{what} must be a finite number, got {x}"),
            )),
            Err(_) => Err(self.err(
                pos,
                object,
                format!("{what} must be a number, got '{}'", a.value()),
            )),
        }
    }

    fn number_or(&self, e: Node, attr: &str, object: &str, default: f64) -> Result<f64, UrdfError> {
        Ok(self.number(e, attr, object)?.unwrap_or(default))
    }

    fn required_number(&self, e: Node, attr: &str, object: &str) -> Result<f64, UrdfError> {
        self.required(e, attr, object)?;
        self.number_or(e, attr, object, 0.0)
    }

    /// An optional attribute of three finite numbers separated by spaces.
    fn triple(&self, e: Node, attr: &str, object: &str) -> Result<Option<Vec3>, UrdfError> {
        let Some(a) = e.attribute_node(attr) else {
            return Ok(None);
        };
        let what = format!("<{} {attr}>", e.tag_name().name());
        let pos = a.range_value().start;
        let parts: Vec<&str> = a.value().split_whitespace().collect();
        if parts.len() != 3 {
            return Err(self.err(
                pos,
                object,
                format!("{what} must be three numbers, got '{}'", a.value()),
            ));
        }
        let mut v = [0.0; 3];
        for (o, p) in v.iter_mut().zip(&parts) {
            *o = match p.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                Ok(_) => {
                    return Err(self.err(
                        pos,
                        object,
                        format!("{what} must be finite numbers, got '{}'", a.value()),
                    ))
                }
                Err(_) => {
                    return Err(self.err(
                        pos,
                        object,
                        format!("{what} must be three numbers, got '{}'", a.value()),
                    ))
                }
            };
        }
        Ok(Some(Vec3::new(v[0], v[1], v[2])))
    }

    /// The first child element named `tag`.
    fn child<'a, 'i>(&self, e: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
        e.children()
            .find(|c| c.is_element() && c.tag_name().name() == tag)
    }

    fn origin(&self, parent: Node, object: &str) -> Result<UrdfOrigin, UrdfError> {
        match self.child(parent, "origin") {
            Some(o) => Ok(UrdfOrigin {
                xyz: self.triple(o, "xyz", object)?.unwrap_or_else(Vec3::zeros),
                rpy: self.triple(o, "rpy", object)?.unwrap_or_else(Vec3::zeros),
            }),
            None => Ok(UrdfOrigin::default()),
        }
    }

    /// The element's `name`, required.
    fn name(&self, e: Node) -> Result<String, UrdfError> {
        let (n, _) = self.required(e, "name", "")?;
        Ok(n.to_string())
    }

    fn link(&self, e: Node) -> Result<UrdfLink, UrdfError> {
        let name = self.name(e)?;
        let object = format!("link {name}");
        let inertial = match self.child(e, "inertial") {
            Some(i) => Some(self.inertial(i, &object)?),
            None => None,
        };
        Ok(UrdfLink {
            name,
            loc: self.loc(e.range().start),
            inertial,
        })
    }

    fn inertial(&self, e: Node, object: &str) -> Result<UrdfInertial, UrdfError> {
        let origin = self.origin(e, object)?;
        let missing = |tag: &str| {
            self.err(
                e.range().start,
                object,
                format!("<inertial> has no <{tag}>"),
            )
        };
        let m = self.child(e, "mass").ok_or_else(|| missing("mass"))?;
        let mass = self.required_number(m, "value", object)?;
        if mass < 0.0 {
            return Err(self.err(m.range().start, object, format!("negative mass {mass} kg")));
        }
        let i = self.child(e, "inertia").ok_or_else(|| missing("inertia"))?;
        let mut c = [0.0; 6];
        for (v, k) in c.iter_mut().zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]) {
            *v = self.required_number(i, k, object)?;
        }
        Ok(UrdfInertial {
            origin,
            mass,
            ixx: c[0],
            ixy: c[1],
            ixz: c[2],
            iyy: c[3],
            iyz: c[4],
            izz: c[5],
        })
    }

    fn joint_type(&self, e: Node, object: &str) -> Result<UrdfJointType, UrdfError> {
        let (t, pos) = self.required(e, "type", object)?;
        match t {
            "revolute" => Ok(UrdfJointType::Revolute),
            "continuous" => Ok(UrdfJointType::Continuous),
            "prismatic" => Ok(UrdfJointType::Prismatic),
            "fixed" => Ok(UrdfJointType::Fixed),
            "floating" | "planar" => Err(self.err(
                pos,
                object,
                format!("joint type '{t}' is not supported yet (1-DOF joints on a fixed base only)"),
            )),
            _ => Err(self.err(
                pos,
                object,
                format!("unknown joint type '{t}' (URDF types: revolute, continuous, prismatic, fixed, floating, planar)"),
            )),
        }
    }

    fn link_ref(&self, e: Node, tag: &str, object: &str) -> Result<LinkRef, UrdfError> {
        let c = self.child(e, tag).ok_or_else(|| {
            self.err(e.range().start, object, format!("the joint has no <{tag}>"))
        })?;
        let (name, pos) = self.required(c, "link", object)?;
        Ok(LinkRef {
            name: name.to_string(),
            pos,
        })
    }

    fn joint(&self, e: Node, warnings: &mut Vec<Warning>) -> Result<RawJoint, UrdfError> {
        let name = self.name(e)?;
        let object = format!("joint {name}");
        let loc = self.loc(e.range().start);
        let joint_type = self.joint_type(e, &object)?;
        let parent = self.link_ref(e, "parent", &object)?;
        let child = self.link_ref(e, "child", &object)?;
        let origin = self.origin(e, &object)?;
        let moving = joint_type != UrdfJointType::Fixed;
        let axis = match self.child(e, "axis") {
            Some(a) if moving => {
                let v = self.triple(a, "xyz", &object)?.unwrap_or_else(Vec3::x);
                let n = v.norm();
                if !(n > 1e-12 && n.is_finite()) {
                    return Err(self.err(
                        a.range().start,
                        &object,
                        format!(
                            "the axis ({} {} {}) must be a non-zero vector",
                            v.x, v.y, v.z
                        ),
                    ));
                }
                v / n
            }
            _ => Vec3::x(),
        };
        let limit = match self.child(e, "limit") {
            Some(l) => {
                let lim = UrdfLimit {
                    lower: self.number_or(l, "lower", &object, 0.0)?,
                    upper: self.number_or(l, "upper", &object, 0.0)?,
                    effort: self.number_or(l, "effort", &object, 0.0)?,
                    velocity: self.number_or(l, "velocity", &object, 0.0)?,
                };
                let bounded = matches!(
                    joint_type,
                    UrdfJointType::Revolute | UrdfJointType::Prismatic
                );
                if bounded && lim.lower > lim.upper {
                    return Err(self.err(
                        l.range().start,
                        &object,
                        format!(
                            "lower limit {} is above upper limit {}",
                            lim.lower, lim.upper
                        ),
                    ));
                }
                Some(lim)
            }
            None => {
                if matches!(
                    joint_type,
                    UrdfJointType::Revolute | UrdfJointType::Prismatic
                ) {
                    warnings.push(Warning {
                        loc: loc.clone(),
                        object: object.clone(),
                        message: format!(
                            "{} joint without <limit> (URDF requires one): treated as unlimited",
                            joint_type.name()
                        ),
                    });
                }
                None
            }
        };
        let dynamics = match self.child(e, "dynamics") {
            Some(d) => Some(UrdfDynamics {
                damping: self.number_or(d, "damping", &object, 0.0)?,
                friction: self.number_or(d, "friction", &object, 0.0)?,
            }),
            None => None,
        };
        let mimic = match self.child(e, "mimic") {
            Some(m) => {
                let (j, _) = self.required(m, "joint", &object)?;
                let mimic = UrdfMimic {
                    joint: j.to_string(),
                    multiplier: self.number_or(m, "multiplier", &object, 1.0)?,
                    offset: self.number_or(m, "offset", &object, 0.0)?,
                };
                warnings.push(Warning {
                    loc: self.loc(m.range().start),
                    object: object.clone(),
                    message: format!(
                        "<mimic joint=\"{}\"> is not enforced: the joint is an independent coordinate",
                        mimic.joint
                    ),
                });
                Some(mimic)
            }
            None => None,
        };
        Ok(RawJoint {
            name,
            loc,
            joint_type,
            parent,
            child,
            origin,
            axis,
            limit,
            dynamics,
            mimic,
        })
    }

    /// The index of a joint's parent or child link; unknown names suggest the nearest link.
    fn resolve_link(
        &self,
        index: &HashMap<String, usize>,
        links: &[UrdfLink],
        j: &RawJoint,
        r: &LinkRef,
        which: &str,
    ) -> Result<usize, UrdfError> {
        if let Some(&i) = index.get(&r.name) {
            return Ok(i);
        }
        let nearest = links
            .iter()
            .min_by_key(|l| edit_distance(&r.name, &l.name))
            .map(|l| format!(" (did you mean '{}'?)", l.name))
            .unwrap_or_default();
        Err(self.err(
            r.pos,
            &j.object(),
            format!("{which} link '{}' not found{nearest}", r.name),
        ))
    }
}
