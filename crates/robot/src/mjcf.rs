//! Writing the imitator as an MJCF robot: one body per group of links that move together.
//!
//! - A link joined to its parent by a fixed joint is merged into the parent's body (its
//!   shapes and sites carried over, its mass properties added by the parallel-axis theorem).
//! - A link with nothing of its own (no mass, no shape, not a hand) whose single child joint
//!   sits at its origin is folded into one body with several joints: MuJoCo composes a body's
//!   joints in order, as the URDF chain does, so a humanoid's three-joint shoulder stays one
//!   body (the DB humanoid's URDF round trip relies on it).
//! - Visual shapes draw only (group 1); collision shapes collide with the table and the boxes
//!   and never with the robot itself (contype 2, conaffinity 0, as the DB humanoid's contact
//!   geoms), and are hidden (group 3).

use std::fmt::Write;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use crate::mesh::MeshContent;
use crate::model::{Geometry, Inertial, Joint, JointKind, Pose, RobotModel, Shape};
use crate::{
    ARMATURE, DEFAULT_EFFORT, DEFAULT_INERTIA, DEFAULT_MASS, HandChain, MIN_SPREAD, Warning,
};

/// The frame of a URDF pose.
pub(crate) fn iso(p: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]),
        UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]),
    )
}

fn is_identity(p: &Pose) -> bool {
    p.xyz.iter().chain(&p.rpy).all(|x| x.abs() < 1e-12)
}

/// Mass properties gathered into one body.
#[derive(Debug, Default, Clone)]
struct Mass {
    mass: f64,
    first_moment: Vector3<f64>,
    /// Σ (R I Rᵀ + m (|c|² E − c cᵀ)) about the body origin.
    inertia_origin: Matrix3<f64>,
}

impl Mass {
    fn add(&mut self, at: &Isometry3<f64>, i: &Inertial) {
        let frame = at * iso(&i.origin);
        let [xx, yy, zz, xy, xz, yz] = i.inertia;
        let local = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        let r = frame.rotation.to_rotation_matrix();
        let c = frame.translation.vector;
        let about_com = r.matrix() * local * r.matrix().transpose();
        self.mass += i.mass;
        self.first_moment += i.mass * c;
        self.inertia_origin +=
            about_com + i.mass * (Matrix3::identity() * c.norm_squared() - c * c.transpose());
    }

    /// (centre of mass, inertia about it).
    fn at_com(&self) -> (Vector3<f64>, Matrix3<f64>) {
        let com = self.first_moment / self.mass;
        let shift = self.mass * (Matrix3::identity() * com.norm_squared() - com * com.transpose());
        (com, self.inertia_origin - shift)
    }
}

struct Site {
    name: &'static str,
    at: Isometry3<f64>,
}

struct Geom<'a> {
    at: Isometry3<f64>,
    shape: &'a Shape,
    collision: bool,
}

/// A box standing in for a shape MuJoCo cannot load.
struct StandIn {
    at: Isometry3<f64>,
    half: [f64; 3],
    collision: bool,
}

struct Body<'a> {
    name: String,
    at: Isometry3<f64>,
    joints: Vec<&'a Joint>,
    mass: Mass,
    geoms: Vec<Geom<'a>>,
    stand_ins: Vec<StandIn>,
    sites: Vec<Site>,
    children: Vec<Body<'a>>,
}

impl<'a> Body<'a> {
    fn new(name: String, at: Isometry3<f64>) -> Self {
        Body {
            name,
            at,
            joints: Vec::new(),
            mass: Mass::default(),
            geoms: Vec::new(),
            stand_ins: Vec::new(),
            sites: Vec::new(),
            children: Vec::new(),
        }
    }
}

struct Builder<'a> {
    model: &'a RobotModel,
    hands: &'a [HandChain],
    /// Every body's weight carried outside the motors ([`crate::ImitatorOptions`]).
    counterbalanced: bool,
    warnings: Vec<Warning>,
}

impl<'a> Builder<'a> {
    fn is_hand(&self, link: &str) -> bool {
        self.hands.iter().any(|h| h.link == link)
    }

    /// The single movable child joint at the origin of an otherwise empty link, if any.
    fn folds_into(&self, link: &'a str) -> Option<&'a Joint> {
        let l = self.model.link(link)?;
        if l.inertial.is_some()
            || !l.visuals.is_empty()
            || !l.collisions.is_empty()
            || self.is_hand(link)
        {
            return None;
        }
        let mut children = self.model.child_joints(link);
        let only = children.next()?;
        (children.next().is_none() && only.kind.is_movable() && is_identity(&only.origin))
            .then_some(only)
    }

    /// Adds `link` (whose frame is `at` in `body`'s) and what hangs from it to `body`.
    fn add(&mut self, body: &mut Body<'a>, link: &'a str, at: Isometry3<f64>) {
        let model = self.model;
        let l = model.link(link).expect("links were checked");
        if let Some(i) = &l.inertial {
            body.mass.add(&at, i);
        }
        for (shapes, collision) in [(&l.visuals, false), (&l.collisions, true)] {
            for s in shapes {
                match &s.geometry {
                    Geometry::Mesh { file, .. } if !file.loadable() => {
                        self.stand_in(body, link, &at, file.path.clone(), collision)
                    }
                    _ => body.geoms.push(Geom {
                        at: at * iso(&s.origin),
                        shape: s,
                        collision,
                    }),
                }
            }
        }
        for h in self.hands.iter().filter(|h| h.link == link) {
            let o = h.offset;
            body.sites.push(Site {
                name: h.site,
                at: at * Isometry3::translation(o[0], o[1], o[2]),
            });
        }
        for j in model.child_joints(link) {
            let to_child = at * iso(&j.origin);
            if !j.kind.is_movable() {
                self.add(body, &j.child, to_child);
                continue;
            }
            let mut joints = vec![j];
            let mut end = j.child.as_str();
            while let Some(k) = self.folds_into(end) {
                joints.push(k);
                end = k.child.as_str();
            }
            let mut child = Body::new(end.to_string(), to_child);
            for h in self.hands {
                if joints.iter().any(|k| k.name == h.shoulder_joint) {
                    child.sites.push(Site {
                        name: h.shoulder,
                        at: Isometry3::identity(),
                    });
                }
            }
            child.joints = joints;
            self.add(&mut child, end, Isometry3::identity());
            body.children.push(child);
        }
    }

    /// Replaces an unloadable mesh: a visual by the link's collision shapes when it has
    /// loadable ones, otherwise (and for a collision mesh) by the box with the link's inertia.
    fn stand_in(
        &mut self,
        body: &mut Body<'a>,
        link: &str,
        at: &Isometry3<f64>,
        file: std::path::PathBuf,
        collision: bool,
    ) {
        let l = self.model.link(link).expect("links were checked");
        let loadable =
            |s: &&Shape| !matches!(&s.geometry, Geometry::Mesh { file, .. } if !file.loadable());
        let role = if collision { "collision" } else { "visual" };
        if !collision && l.collisions.iter().any(|s| loadable(&s)) {
            for s in l.collisions.iter().filter(loadable) {
                body.geoms.push(Geom {
                    at: at * iso(&s.origin),
                    shape: s,
                    collision: false,
                });
            }
            self.warnings.push(Warning::MeshReplaced {
                link: link.into(),
                file,
                role,
                by: "the link's collision geometry",
            });
        } else if let Some(i) = &l.inertial {
            let [xx, yy, zz, ..] = i.inertia;
            // A box of mass m and full sides a, b, c has Ixx = m (b² + c²) / 12, ...
            let side = |p: f64, q: f64, r: f64| (6.0 * (q + r - p) / i.mass).max(1e-6).sqrt();
            let half = [
                side(xx, yy, zz) / 2.0,
                side(yy, zz, xx) / 2.0,
                side(zz, xx, yy) / 2.0,
            ];
            body.stand_ins.push(StandIn {
                at: at * iso(&i.origin),
                half,
                collision,
            });
            self.warnings.push(Warning::MeshReplaced {
                link: link.into(),
                file,
                role,
                by: "the inertia-equivalent box",
            });
        } else {
            self.warnings.push(Warning::MeshReplaced {
                link: link.into(),
                file,
                role,
                by: "nothing (the link has neither loadable collision shapes nor an inertial)",
            });
        }
    }
}

/// The nearest physical inertia to `i` (about the centre of mass of `mass`) when `i` is not
/// one, else `None`. A body's principal moments are sums of its second moments of mass along
/// the principal axes, `λ₁ = s₂ + s₃` and so on, and a physical body has every `s ≥ 0`
/// (which is the triangle inequality) and every `λ > 0`; published URDFs have zero, negative
/// and triangle-breaking moments. The repair raises each `s` to at least
/// `mass · MIN_SPREAD²` on the same axes, so that a physical inertia is kept bit for bit.
fn repaired_inertia(i: &Matrix3<f64>, mass: f64) -> Option<Matrix3<f64>> {
    let eig = i.symmetric_eigen();
    let l = eig.eigenvalues;
    let s = [
        0.5 * (l[1] + l[2] - l[0]),
        0.5 * (l[2] + l[0] - l[1]),
        0.5 * (l[0] + l[1] - l[2]),
    ];
    let floor = mass * MIN_SPREAD * MIN_SPREAD;
    // MuJoCo refuses a moment ≤ its mjMINVAL (1e-15) and a triangle broken by more than
    // rounding; both are far below the floor.
    if l.min() > floor && s.iter().all(|&x| x >= -1e-9 * l.max()) {
        return None;
    }
    let s = s.map(|x| x.max(floor));
    let moments = Vector3::new(s[1] + s[2], s[2] + s[0], s[0] + s[1]);
    let v = eig.eigenvectors;
    Some(v * Matrix3::from_diagonal(&moments) * v.transpose())
}

fn num(x: f64) -> String {
    // Shortest representation that reads back to the same f64; -0 as 0.
    if x == 0.0 { "0".into() } else { format!("{x}") }
}

fn nums(xs: &[f64]) -> String {
    xs.iter().map(|&x| num(x)).collect::<Vec<_>>().join(" ")
}

fn pos_quat(at: &Isometry3<f64>) -> String {
    let t = at.translation.vector;
    let q = at.rotation;
    let mut s = String::new();
    if t.norm() > 0.0 {
        let _ = write!(s, " pos=\"{}\"", nums(&[t.x, t.y, t.z]));
    }
    if q.angle() > 0.0 {
        let _ = write!(s, " quat=\"{}\"", nums(&[q.w, q.i, q.j, q.k]));
    }
    s
}

/// The MJCF text of the imitator and the warnings of its writing; `counterbalanced`: every
/// body's gravity cancelled by MuJoCo (`gravcomp="1"`, a passive force, not the motors').
pub(crate) fn write(
    model: &RobotModel,
    hands: &[HandChain],
    base: &Pose,
    counterbalanced: bool,
) -> (String, Vec<Warning>) {
    let mut b = Builder {
        model,
        hands,
        counterbalanced,
        warnings: Vec::new(),
    };
    let root = &model.links[model.root].name;
    let root_name = if root == "world" {
        format!("{}_world", model.name)
    } else {
        root.clone()
    };
    let mut top = Body::new(root_name, iso(base));
    b.add(&mut top, root, Isometry3::identity());

    let mut meshes: Vec<(String, [f64; 3])> = Vec::new();
    let mut body_xml = String::new();
    emit_body(&mut b, &top, 2, &mut meshes, &mut body_xml);

    let mut out = String::new();
    let _ = writeln!(out, "<mujoco model=\"{}\">", xml_escape(&model.name));
    out.push_str(
        "  <!-- Written by imitgym-robot from a URDF: edit the URDF, not this file. -->\n",
    );
    out.push_str("  <compiler angle=\"radian\" autolimits=\"true\" balanceinertia=\"true\"/>\n");
    out.push_str("  <default>\n    <default class=\"imitator\">\n");
    let _ = writeln!(out, "      <joint armature=\"{}\"/>", num(ARMATURE));
    out.push_str(
        "      <geom contype=\"0\" conaffinity=\"0\" group=\"1\" rgba=\"0.72 0.74 0.78 1\"/>\n",
    );
    out.push_str("      <site size=\"0.012\" rgba=\"1 0.9 0.1 1\" group=\"4\"/>\n");
    out.push_str(
        "      <default class=\"imitator_collision\"><geom contype=\"2\" conaffinity=\"0\" \
         group=\"3\" friction=\"0.6 0.005 0.0001\" rgba=\"0.55 0.57 0.62 1\"/></default>\n",
    );
    out.push_str("    </default>\n  </default>\n");
    if !meshes.is_empty() {
        out.push_str("  <asset>\n");
        for (k, (file, scale)) in meshes.iter().enumerate() {
            let _ = writeln!(
                out,
                "    <mesh name=\"imitator_mesh_{k}\" file=\"{}\" scale=\"{}\"/>",
                xml_escape(file),
                nums(scale)
            );
        }
        out.push_str("  </asset>\n");
    }
    out.push_str("  <worldbody>\n");
    out.push_str(&body_xml);
    out.push_str("  </worldbody>\n  <actuator>\n");
    for j in model.actuated() {
        let effort = j.effort.unwrap_or_else(|| {
            b.warnings.push(Warning::DefaultEffort {
                joint: j.name.clone(),
            });
            DEFAULT_EFFORT
        });
        let _ = writeln!(
            out,
            "    <motor name=\"{0}\" joint=\"{0}\" gear=\"1\" ctrllimited=\"true\" ctrlrange=\"{1}\"/>",
            xml_escape(&j.name),
            nums(&[-effort, effort])
        );
    }
    out.push_str("  </actuator>\n");
    let mimics: Vec<&Joint> = model.joints.iter().filter(|j| j.mimic.is_some()).collect();
    if !mimics.is_empty() {
        out.push_str("  <equality>\n");
        for j in mimics {
            let m = j.mimic.as_ref().expect("filtered");
            let _ = writeln!(
                out,
                "    <joint name=\"mimic_{0}\" joint1=\"{0}\" joint2=\"{1}\" polycoef=\"{2} 0 0 0\"/>",
                xml_escape(&j.name),
                xml_escape(&m.joint),
                nums(&[m.offset, m.multiplier])
            );
        }
        out.push_str("  </equality>\n");
    }
    out.push_str("</mujoco>\n");
    (out, b.warnings)
}

fn emit_body(
    b: &mut Builder<'_>,
    body: &Body<'_>,
    depth: usize,
    meshes: &mut Vec<(String, [f64; 3])>,
    out: &mut String,
) {
    let pad = "  ".repeat(depth);
    let class = if depth == 2 {
        " childclass=\"imitator\""
    } else {
        ""
    };
    let _ = writeln!(
        out,
        "{pad}<body name=\"{}\"{class}{}{}>",
        xml_escape(&body.name),
        pos_quat(&body.at),
        if b.counterbalanced {
            " gravcomp=\"1\""
        } else {
            ""
        }
    );
    let moving = !body.joints.is_empty();
    if body.mass.mass > 0.0 {
        let (com, mut i) = body.mass.at_com();
        if let Some(repaired) = repaired_inertia(&i, body.mass.mass) {
            b.warnings.push(Warning::InertiaRepaired {
                link: body.name.clone(),
                moments: i.symmetric_eigen().eigenvalues.into(),
            });
            i = repaired;
        }
        let _ = writeln!(
            out,
            "{pad}  <inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{}\"/>",
            nums(&[com.x, com.y, com.z]),
            num(body.mass.mass),
            nums(&[
                i[(0, 0)],
                i[(1, 1)],
                i[(2, 2)],
                i[(0, 1)],
                i[(0, 2)],
                i[(1, 2)]
            ])
        );
    } else {
        if moving {
            b.warnings.push(Warning::DefaultInertial {
                link: body.name.clone(),
            });
        }
        // Every body states its inertia, so that MuJoCo never derives one from (possibly
        // open) meshes; a static body's is irrelevant.
        let _ = writeln!(
            out,
            "{pad}  <inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"{}\"/>",
            num(DEFAULT_MASS),
            nums(&[DEFAULT_INERTIA; 3])
        );
    }
    for j in &body.joints {
        let kind = match j.kind {
            JointKind::Prismatic => "slide",
            _ => "hinge",
        };
        let mut attrs = format!(
            "name=\"{}\" type=\"{kind}\" axis=\"{}\"",
            xml_escape(&j.name),
            nums(&j.axis)
        );
        if let Some(r) = j.range {
            let _ = write!(attrs, " range=\"{}\"", nums(&r));
        }
        if j.damping > 0.0 {
            let _ = write!(attrs, " damping=\"{}\"", num(j.damping));
        }
        if j.friction > 0.0 {
            let _ = write!(attrs, " frictionloss=\"{}\"", num(j.friction));
        }
        let _ = writeln!(out, "{pad}  <joint {attrs}/>");
    }
    for g in &body.geoms {
        let class = |rgba: Option<[f64; 4]>| {
            if g.collision {
                " class=\"imitator_collision\"".to_string()
            } else {
                rgba.map(|c| format!(" rgba=\"{}\"", nums(&c)))
                    .unwrap_or_default()
            }
        };
        let (kind, size) = match &g.shape.geometry {
            Geometry::Box(s) => ("box", nums(&[s[0] / 2.0, s[1] / 2.0, s[2] / 2.0])),
            Geometry::Cylinder { radius, length } => ("cylinder", nums(&[*radius, length / 2.0])),
            Geometry::Capsule { radius, length } => ("capsule", nums(&[*radius, length / 2.0])),
            Geometry::Sphere { radius } => ("sphere", num(*radius)),
            Geometry::Mesh { file, scale } => {
                let MeshContent::Parts { parts, .. } = &file.content else {
                    unreachable!("unloadable meshes are stand-ins")
                };
                // A part per material of the mesh file; the URDF's own colour wins.
                for part in parts {
                    let path = part.path.display().to_string();
                    let k = match meshes.iter().position(|(f, s)| *f == path && s == scale) {
                        Some(k) => k,
                        None => {
                            meshes.push((path, *scale));
                            meshes.len() - 1
                        }
                    };
                    let _ = writeln!(
                        out,
                        "{pad}  <geom type=\"mesh\" mesh=\"imitator_mesh_{k}\"{}{}/>",
                        pos_quat(&g.at),
                        class(g.shape.rgba.or(part.rgba))
                    );
                }
                continue;
            }
        };
        let _ = writeln!(
            out,
            "{pad}  <geom type=\"{kind}\" size=\"{size}\"{}{}/>",
            pos_quat(&g.at),
            class(g.shape.rgba)
        );
    }
    for s in &body.stand_ins {
        let class = if s.collision {
            " class=\"imitator_collision\""
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "{pad}  <geom type=\"box\" size=\"{}\"{}{class}/>",
            nums(&s.half),
            pos_quat(&s.at)
        );
    }
    for s in &body.sites {
        let _ = writeln!(out, "{pad}  <site name=\"{}\"{}/>", s.name, pos_quat(&s.at));
    }
    for c in &body.children {
        emit_body(b, c, depth + 1, meshes, out);
    }
    let _ = writeln!(out, "{pad}</body>");
}

/// Escapes the five XML special characters.
pub(crate) fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unphysical_inertias_are_repaired_and_physical_ones_kept() {
        let floor = 2.0 * MIN_SPREAD * MIN_SPREAD;
        let physical = Matrix3::new(0.02, 0.001, 0.0, 0.001, 0.03, 0.0, 0.0, 0.0, 0.04);
        assert_eq!(repaired_inertia(&physical, 1.0), None);
        // Zero (a link given mass but no inertia), a negative moment (a sign error) and a
        // broken triangle inequality (0.0035 + 0.0043 < 4.77, published).
        for bad in [
            Matrix3::zeros(),
            Matrix3::from_diagonal(&Vector3::new(-0.00355, 0.042, 0.0428)),
            Matrix3::from_diagonal(&Vector3::new(0.0035, 0.0043, 4.77)),
        ] {
            let fixed = repaired_inertia(&bad, 2.0).expect("repaired");
            let l = fixed.symmetric_eigen().eigenvalues;
            assert!(l.min() >= floor * (1.0 - 1e-9), "{l}");
            for k in 0..3 {
                assert!(l[k] <= l[(k + 1) % 3] + l[(k + 2) % 3] + 1e-15, "{l}");
            }
            assert!((fixed - fixed.transpose()).amax() < 1e-15);
            assert_eq!(
                repaired_inertia(&fixed, 2.0),
                None,
                "a repaired inertia is physical"
            );
        }
        // The large moments of a negative-eigenvalue body are kept to within the floor.
        let fixed = repaired_inertia(
            &Matrix3::from_diagonal(&Vector3::new(-0.00355, 0.042, 0.0428)),
            2.0,
        )
        .unwrap();
        assert!((fixed[(2, 2)] - 0.0428).abs() < 0.01, "{fixed}");
    }

    #[test]
    fn merged_mass_keeps_the_total_and_the_parallel_axis_terms() {
        // Two 1 kg points (zero own inertia) 2 m apart along x: COM midway, Iyy = Izz = 2.
        let point = |x: f64| Inertial {
            origin: Pose {
                xyz: [x, 0.0, 0.0],
                rpy: [0.0; 3],
            },
            mass: 1.0,
            inertia: [0.0; 6],
        };
        let mut m = Mass::default();
        m.add(&Isometry3::identity(), &point(0.0));
        m.add(&Isometry3::translation(1.0, 0.0, 0.0), &point(1.0));
        let (com, i) = m.at_com();
        assert!((com - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
        assert!(i[(0, 0)].abs() < 1e-12);
        assert!((i[(1, 1)] - 2.0).abs() < 1e-12 && (i[(2, 2)] - 2.0).abs() < 1e-12);
        // A rotated inertia frame turns the tensor: Ixx of a rod along z becomes Izz.
        let rod = Inertial {
            origin: Pose {
                xyz: [0.0; 3],
                rpy: [0.0, std::f64::consts::FRAC_PI_2, 0.0],
            },
            mass: 1.0,
            inertia: [1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        };
        let mut m = Mass::default();
        m.add(&Isometry3::identity(), &rod);
        let (_, i) = m.at_com();
        assert!((i[(0, 0)]).abs() < 1e-12, "{i}");
        assert!((i[(2, 2)] - 1.0).abs() < 1e-12, "{i}");
    }
}
