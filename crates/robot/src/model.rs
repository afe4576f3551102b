//! The typed robot description: a URDF checked once (a tree, limits, axes, meshes found), so
//! that writing the MJCF never has to check again. All conversion from `urdf_rs` is here.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::mesh::{MeshContent, MeshFile, MeshResolver};
use crate::{RobotError, Warning};

/// The most links a URDF may have: 1 000, ten times a large humanoid's. The conversion walks
/// the kinematic tree recursively, a stack frame per level, so that a generated chain of 10⁵
/// links would overflow a thread's stack (an abort, not an error), and the tree checks are
/// quadratic in the links. Tested by `a_robot_of_too_many_links_is_an_error`.
pub const MAX_LINKS: usize = 1000;

/// A rigid transform as URDF writes it: translation (m) and fixed-axis roll, pitch, yaw (rad).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Translation (m).
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (rad): R = Rz(yaw) Ry(pitch) Rx(roll).
    pub rpy: [f64; 3],
}

/// A link's mass properties in the link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// The inertia frame (its origin is the centre of mass).
    pub origin: Pose,
    /// Mass (kg), positive.
    pub mass: f64,
    /// The inertia tensor in the inertia frame (kg m²): ixx, iyy, izz, ixy, ixz, iyz.
    pub inertia: [f64; 6],
}

/// A shape of a link (visual or collision).
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Full edge lengths (m).
    Box([f64; 3]),
    /// Along the shape frame's z axis.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// Along z; `length` is the cylinder part, between the two hemispheres.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A mesh file, scaled.
    Mesh {
        /// The file.
        file: MeshFile,
        /// Scale per axis.
        scale: [f64; 3],
    },
}

/// One visual or collision element.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// Pose in the link frame.
    pub origin: Pose,
    /// The shape.
    pub geometry: Geometry,
    /// Colour of a visual (its material's), if any.
    pub rgba: Option<[f64; 4]>,
}

/// A link.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Name.
    pub name: String,
    /// Mass properties; `None` when the URDF gives none (or a zero mass).
    pub inertial: Option<Inertial>,
    /// Visual elements.
    pub visuals: Vec<Shape>,
    /// Collision elements.
    pub collisions: Vec<Shape>,
}

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// A hinge with limits.
    Revolute,
    /// A hinge without limits.
    Continuous,
    /// A slide with limits.
    Prismatic,
    /// Rigid. Also what `floating` and `planar` joints become: the imitator is mounted, so
    /// they are fixed at their origin (with a [`Warning::JointFixed`]).
    Fixed,
}

impl JointKind {
    /// Whether the joint has a degree of freedom.
    pub fn is_movable(self) -> bool {
        !matches!(self, JointKind::Fixed)
    }

    /// The URDF type name.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        }
    }
}

/// A mimic joint's relation: q = multiplier · q_leader + offset.
#[derive(Debug, Clone, PartialEq)]
pub struct Mimic {
    /// The joint followed.
    pub joint: String,
    /// Multiplier (URDF default 1).
    pub multiplier: f64,
    /// Offset (URDF default 0).
    pub offset: f64,
}

/// A joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name.
    pub name: String,
    /// Type.
    pub kind: JointKind,
    /// Parent link.
    pub parent: String,
    /// Child link.
    pub child: String,
    /// The child link's frame in the parent's at zero displacement.
    pub origin: Pose,
    /// Unit axis in the child frame (movable joints).
    pub axis: [f64; 3],
    /// Position limits (revolute, prismatic).
    pub range: Option<[f64; 2]>,
    /// Effort limit (N m or N), if the URDF gives a positive one.
    pub effort: Option<f64>,
    /// Viscous damping (`<dynamics damping>`).
    pub damping: f64,
    /// Dry friction (`<dynamics friction>`).
    pub friction: f64,
    /// Set for a mimic joint, which has no motor of its own.
    pub mimic: Option<Mimic>,
}

/// A checked robot: one tree of links rooted at [`RobotModel::root`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    /// The `<robot name>`.
    pub name: String,
    /// Links, in file order.
    pub links: Vec<Link>,
    /// Joints, in file order.
    pub joints: Vec<Joint>,
    /// Index of the root link.
    pub root: usize,
    /// What was changed on the way in (meshes, floating joints, missing inertials).
    pub warnings: Vec<Warning>,
}

impl RobotModel {
    /// Reads and checks a URDF file; meshes resolve against its directory and `packages`
    /// (then `ROS_PACKAGE_PATH`), and those MuJoCo cannot load are converted into
    /// `mesh_cache` (default [`crate::default_mesh_cache`]).
    pub fn from_file(
        path: impl AsRef<Path>,
        packages: &[PathBuf],
        mesh_cache: Option<&Path>,
    ) -> Result<Self, RobotError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| RobotError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let base = path.parent().map(|p| p.to_path_buf()).unwrap_or_default();
        let file = path.display().to_string();
        let mut meshes = MeshResolver::new(base, packages);
        if let Some(dir) = mesh_cache {
            meshes = meshes.with_cache(dir);
        }
        Self::parse(&text, &file, &meshes)
    }

    /// Parses and checks URDF text; `file` names it in errors.
    pub fn parse(text: &str, file: &str, meshes: &MeshResolver) -> Result<Self, RobotError> {
        let checked = crate::preflight::check(text, file)?;
        let urdf = urdf_rs::read_from_string(&checked.text).map_err(|e| RobotError::Parse {
            file: file.into(),
            message: e.to_string(),
        })?;
        let mut model = Self::from_urdf(&urdf, meshes)?;
        let mut warnings = checked.warnings;
        warnings.append(&mut model.warnings);
        model.warnings = warnings;
        Ok(model)
    }

    /// The conversion from urdf-rs' structs, with every check.
    pub fn from_urdf(urdf: &urdf_rs::Robot, meshes: &MeshResolver) -> Result<Self, RobotError> {
        let mut warnings = Vec::new();
        if urdf.links.is_empty() {
            return Err(RobotError::NoLinks);
        }
        if urdf.links.len() > MAX_LINKS {
            return Err(RobotError::TooManyLinks {
                links: urdf.links.len(),
                max: MAX_LINKS,
            });
        }
        let mut link_index = HashMap::new();
        for (i, l) in urdf.links.iter().enumerate() {
            if link_index.insert(l.name.clone(), i).is_some() {
                return Err(RobotError::DuplicateName {
                    kind: "link",
                    name: l.name.clone(),
                });
            }
        }
        let mut joint_names = HashMap::new();
        for j in &urdf.joints {
            if joint_names.insert(j.name.clone(), ()).is_some() {
                return Err(RobotError::DuplicateName {
                    kind: "joint",
                    name: j.name.clone(),
                });
            }
        }
        let links = urdf
            .links
            .iter()
            .map(|l| link(l, meshes, &mut warnings))
            .collect::<Result<Vec<_>, _>>()?;
        let joints: Vec<Joint> = urdf
            .joints
            .iter()
            .map(|j| joint(j, &mut warnings))
            .collect::<Result<Vec<_>, _>>()?;
        // The tree: every link but one is the child of exactly one joint.
        let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
        for (k, j) in joints.iter().enumerate() {
            for (role, name) in [("parent", &j.parent), ("child", &j.child)] {
                if !link_index.contains_key(name) {
                    return Err(RobotError::MissingLink {
                        joint: j.name.clone(),
                        role,
                        link: name.clone(),
                    });
                }
            }
            let c = link_index[&j.child];
            if let Some(first) = parent_joint[c] {
                return Err(RobotError::TwoParents {
                    link: j.child.clone(),
                    first: joints[first].name.clone(),
                    second: j.name.clone(),
                });
            }
            parent_joint[c] = Some(k);
        }
        let roots: Vec<usize> = (0..links.len())
            .filter(|&i| parent_joint[i].is_none())
            .collect();
        let root = match roots.as_slice() {
            [] => {
                return Err(RobotError::Cycle {
                    link: links[0].name.clone(),
                });
            }
            [r] => *r,
            many => {
                // A parentless link beside a cycle is still two components: report the cycle
                // when a link cannot be reached from the first root.
                return Err(RobotError::TwoRoots {
                    roots: many.iter().map(|&i| links[i].name.clone()).collect(),
                });
            }
        };
        // With one root and one parent per link, a link unreachable from the root is on a cycle.
        let mut reached = vec![false; links.len()];
        let mut stack = vec![root];
        while let Some(l) = stack.pop() {
            reached[l] = true;
            for j in joints.iter().filter(|j| j.parent == links[l].name) {
                let c = link_index[&j.child];
                if !reached[c] {
                    stack.push(c);
                }
            }
        }
        if let Some(l) = reached.iter().position(|r| !r) {
            return Err(RobotError::Cycle {
                link: links[l].name.clone(),
            });
        }
        let joints = resolve_mimics(joints, &mut warnings)?;
        Ok(RobotModel {
            name: urdf.name.clone(),
            links,
            joints,
            root,
            warnings,
        })
    }

    /// The link named `name`.
    pub fn link(&self, name: &str) -> Option<&Link> {
        self.links.iter().find(|l| l.name == name)
    }

    /// The joint whose child is `link`, if any (none for the root).
    pub fn parent_joint(&self, link: &str) -> Option<&Joint> {
        self.joints.iter().find(|j| j.child == link)
    }

    /// The joints whose parent is `link`, in file order.
    pub fn child_joints<'a>(&'a self, link: &'a str) -> impl Iterator<Item = &'a Joint> + 'a {
        self.joints.iter().filter(move |j| j.parent == link)
    }

    /// The joints from the root down to `link`, root first.
    pub fn path_to(&self, link: &str) -> Vec<&Joint> {
        let mut path = Vec::new();
        let mut at = link;
        while let Some(j) = self.parent_joint(at) {
            path.push(j);
            at = &j.parent;
        }
        path.reverse();
        path
    }

    /// The movable joints that a motor drives (movable and not mimic), in file order.
    pub fn actuated(&self) -> impl Iterator<Item = &Joint> {
        self.joints
            .iter()
            .filter(|j| j.kind.is_movable() && j.mimic.is_none())
    }
}

/// Each mimic joint made to follow the joint that drives it: a chain of mimics (a follower
/// of a follower) is composed into one relation to its first joint that is not a mimic. A
/// `<mimic>` on a fixed joint is dropped (nothing moves), and so is one whose chain ends at a
/// joint that does not exist or is fixed (merged away): the joint then gets its own motor.
/// Both are warned of. A chain that comes back to itself is an error.
fn resolve_mimics(
    mut joints: Vec<Joint>,
    warnings: &mut Vec<Warning>,
) -> Result<Vec<Joint>, RobotError> {
    let index: HashMap<&str, usize> = joints
        .iter()
        .enumerate()
        .map(|(i, j)| (j.name.as_str(), i))
        .collect();
    // The leader of a usable mimic relation, by joint (None: no mimic, or one to drop).
    let leader_of = |k: usize| -> Option<usize> {
        let j = &joints[k];
        let m = j.mimic.as_ref()?;
        if !j.kind.is_movable() {
            return None;
        }
        index
            .get(m.joint.as_str())
            .copied()
            .filter(|&l| joints[l].kind.is_movable())
    };
    let mut resolved: Vec<Option<Mimic>> = Vec::with_capacity(joints.len());
    for (i, j) in joints.iter().enumerate() {
        let Some(m) = &j.mimic else {
            resolved.push(None);
            continue;
        };
        if leader_of(i).is_none() {
            warnings.push(Warning::Ignored {
                element: format!("<mimic joint=\"{}\"> of joint \"{}\"", m.joint, j.name),
                reason: if !j.kind.is_movable() {
                    "the joint is fixed"
                } else if index.contains_key(m.joint.as_str()) {
                    "it names a fixed joint, merged away; the joint gets its own motor"
                } else {
                    "it names no joint of the robot; the joint gets its own motor"
                },
            });
            resolved.push(None);
            continue;
        }
        let (mut multiplier, mut offset) = (1.0, 0.0);
        let mut at = i;
        let mut seen = vec![i];
        while let Some(l) = leader_of(at) {
            let m = joints[at].mimic.as_ref().expect("leader_of needs a mimic");
            // q_at = m · q_l + o, so q_i = multiplier · q_at + offset composes to q_l.
            offset += multiplier * m.offset;
            multiplier *= m.multiplier;
            if seen.contains(&l) {
                return Err(RobotError::BadMimic {
                    joint: j.name.clone(),
                    leader: m.joint.clone(),
                    reason: "closes a cycle of mimic joints",
                });
            }
            seen.push(l);
            at = l;
        }
        resolved.push(Some(Mimic {
            joint: joints[at].name.clone(),
            multiplier,
            offset,
        }));
    }
    for (j, m) in joints.iter_mut().zip(resolved) {
        j.mimic = m;
    }
    Ok(joints)
}

fn pose(p: &urdf_rs::Pose, element: &'static str, name: &str) -> Result<Pose, RobotError> {
    let out = Pose {
        xyz: p.xyz.0,
        rpy: p.rpy.0,
    };
    for (field, v) in [("origin xyz", out.xyz), ("origin rpy", out.rpy)] {
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(RobotError::BadNumber {
                element,
                name: name.into(),
                field,
                value: *x,
                expected: "finite",
            });
        }
    }
    Ok(out)
}

fn positive(
    element: &'static str,
    name: &str,
    field: &'static str,
    v: f64,
) -> Result<f64, RobotError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(RobotError::BadNumber {
            element,
            name: name.into(),
            field,
            value: v,
            expected: "finite and positive",
        })
    }
}

/// The shape of `g`; `None` for a mesh without a triangle (with a warning).
fn geometry(
    g: &urdf_rs::Geometry,
    link: &str,
    meshes: &MeshResolver,
    warnings: &mut Vec<Warning>,
) -> Result<Option<Geometry>, RobotError> {
    let p = |field, v| positive("link", link, field, v);
    Ok(Some(match g {
        urdf_rs::Geometry::Box { size } => Geometry::Box([
            p("box size", size.0[0])?,
            p("box size", size.0[1])?,
            p("box size", size.0[2])?,
        ]),
        urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
            radius: p("cylinder radius", *radius)?,
            length: p("cylinder length", *length)?,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
            radius: p("capsule radius", *radius)?,
            length: p("capsule length", *length)?,
        },
        urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere {
            radius: p("sphere radius", *radius)?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.map_or([1.0; 3], |s| s.0);
            // A negative factor mirrors the mesh (published robots mirror one side's meshes
            // for the other); MuJoCo accepts it. Zero flattens it.
            for s in scale {
                if !s.is_finite() || s == 0.0 {
                    return Err(RobotError::BadNumber {
                        element: "link",
                        name: link.into(),
                        field: "mesh scale",
                        value: s,
                        expected: "finite and not zero",
                    });
                }
            }
            let file = meshes.resolve(link, filename)?;
            if file.content == MeshContent::Empty {
                warnings.push(Warning::Ignored {
                    element: format!("link \"{link}\": mesh \"{filename}\""),
                    reason: "it has no triangle",
                });
                return Ok(None);
            }
            Geometry::Mesh { file, scale }
        }
    }))
}

fn link(
    l: &urdf_rs::Link,
    meshes: &MeshResolver,
    warnings: &mut Vec<Warning>,
) -> Result<Link, RobotError> {
    let i = &l.inertial;
    let inertial = if i.mass.value > 0.0 {
        let t = &i.inertia;
        let inertia = [t.ixx, t.iyy, t.izz, t.ixy, t.ixz, t.iyz];
        if let Some(x) = inertia.iter().find(|x| !x.is_finite()) {
            return Err(RobotError::BadNumber {
                element: "link",
                name: l.name.clone(),
                field: "inertia",
                value: *x,
                expected: "finite",
            });
        }
        Some(Inertial {
            origin: pose(&i.origin, "link", &l.name)?,
            mass: positive("link", &l.name, "mass", i.mass.value)?,
            inertia,
        })
    } else if i.mass.value.is_finite() && i.mass.value == 0.0 {
        None
    } else {
        return Err(RobotError::BadNumber {
            element: "link",
            name: l.name.clone(),
            field: "mass",
            value: i.mass.value,
            expected: "finite and not negative",
        });
    };
    let mut shape = |origin: &urdf_rs::Pose, g: &urdf_rs::Geometry, rgba| {
        let origin = pose(origin, "link", &l.name)?;
        Ok::<_, RobotError>(
            geometry(g, &l.name, meshes, warnings)?.map(|geometry| Shape {
                origin,
                geometry,
                rgba,
            }),
        )
    };
    let mut visuals = Vec::new();
    for v in &l.visual {
        let rgba = v
            .material
            .as_ref()
            .and_then(|m| m.color.as_ref())
            .map(|c| c.rgba.0);
        visuals.extend(shape(&v.origin, &v.geometry, rgba)?);
    }
    let mut collisions = Vec::new();
    for c in &l.collision {
        collisions.extend(shape(&c.origin, &c.geometry, None)?);
    }
    Ok(Link {
        name: l.name.clone(),
        inertial,
        visuals,
        collisions,
    })
}

fn joint(j: &urdf_rs::Joint, warnings: &mut Vec<Warning>) -> Result<Joint, RobotError> {
    use urdf_rs::JointType as T;
    let kind = match j.joint_type {
        T::Revolute => JointKind::Revolute,
        T::Continuous => JointKind::Continuous,
        T::Prismatic => JointKind::Prismatic,
        T::Fixed => JointKind::Fixed,
        T::Floating | T::Planar => {
            warnings.push(Warning::JointFixed {
                joint: j.name.clone(),
                kind: if matches!(j.joint_type, T::Floating) {
                    "floating"
                } else {
                    "planar"
                },
            });
            JointKind::Fixed
        }
        T::Spherical => {
            return Err(RobotError::Unsupported {
                joint: j.name.clone(),
                kind: "spherical",
                reason: "not a URDF joint type; use three revolute joints",
            });
        }
    };
    let origin = pose(&j.origin, "joint", &j.name)?;
    let a = j.axis.xyz.0;
    let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let axis = if kind.is_movable() {
        if !norm.is_finite() || norm < 1e-9 {
            return Err(RobotError::BadAxis {
                joint: j.name.clone(),
                axis: a,
            });
        }
        [a[0] / norm, a[1] / norm, a[2] / norm]
    } else {
        [1.0, 0.0, 0.0]
    };
    let lim = &j.limit;
    let range = match kind {
        JointKind::Revolute | JointKind::Prismatic => {
            let bad = |reason: String| RobotError::BadLimit {
                joint: j.name.clone(),
                kind: kind.name(),
                reason,
            };
            if !lim.lower.is_finite() || !lim.upper.is_finite() {
                return Err(bad(format!(
                    "<limit lower upper> must be finite, got {} and {}",
                    lim.lower, lim.upper
                )));
            }
            if lim.lower == 0.0 && lim.upper == 0.0 {
                return Err(bad(
                    "needs <limit lower=... upper=...> with lower < upper (none given, or both 0)"
                        .into(),
                ));
            }
            if lim.lower >= lim.upper {
                return Err(bad(format!(
                    "<limit lower=\"{}\" upper=\"{}\">: lower must be below upper",
                    lim.lower, lim.upper
                )));
            }
            Some([lim.lower, lim.upper])
        }
        _ => None,
    };
    let effort = (lim.effort.is_finite() && lim.effort > 0.0).then_some(lim.effort);
    let (damping, friction) = j
        .dynamics
        .as_ref()
        .map_or((0.0, 0.0), |d| (d.damping, d.friction));
    for (field, v) in [
        ("dynamics damping", damping),
        ("dynamics friction", friction),
    ] {
        if !v.is_finite() || v < 0.0 {
            return Err(RobotError::BadNumber {
                element: "joint",
                name: j.name.clone(),
                field,
                value: v,
                expected: "finite and not negative",
            });
        }
    }
    let mimic = j.mimic.as_ref().map(|m| Mimic {
        joint: m.joint.clone(),
        multiplier: m.multiplier.unwrap_or(1.0),
        offset: m.offset.unwrap_or(0.0),
    });
    if let Some(m) = &mimic {
        for (field, v) in [
            ("mimic multiplier", m.multiplier),
            ("mimic offset", m.offset),
        ] {
            if !v.is_finite() {
                return Err(RobotError::BadNumber {
                    element: "joint",
                    name: j.name.clone(),
                    field,
                    value: v,
                    expected: "finite",
                });
            }
        }
    }
    Ok(Joint {
        name: j.name.clone(),
        kind,
        parent: j.parent.link.clone(),
        child: j.child.link.clone(),
        origin,
        axis,
        range,
        effort,
        damping,
        friction,
        mimic,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of `n` links joined by revolute joints.
    fn chain(n: usize) -> String {
        let mut urdf = String::from("<robot name=\"chain\">\n");
        for i in 0..n {
            urdf += &format!("<link name=\"l{i}\"/>\n");
        }
        for i in 1..n {
            urdf += &format!(
                "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/>\
                 <child link=\"l{i}\"/><axis xyz=\"0 0 1\"/>\
                 <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n",
                i - 1
            );
        }
        urdf + "</robot>\n"
    }

    #[test]
    fn a_robot_of_too_many_links_is_an_error() {
        let meshes = MeshResolver::new(".", &[]);
        let err = RobotModel::parse(&chain(MAX_LINKS + 1), "chain.urdf", &meshes).unwrap_err();
        assert!(
            matches!(err, RobotError::TooManyLinks { links, max } if links == MAX_LINKS + 1 && max == MAX_LINKS),
            "{err}"
        );
        assert!(err.to_string().contains("1001 <link>s"), "{err}");
        // The bound itself is converted.
        let model = RobotModel::parse(&chain(MAX_LINKS), "chain.urdf", &meshes).unwrap();
        assert_eq!(model.links.len(), MAX_LINKS);
    }
}
