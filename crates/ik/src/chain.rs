//! `SerialChain`: an analytic chain (or tree) of revolute joints with hand-written forward
//! kinematics and geometric Jacobian. It implements [`Kinematics`] so the solvers can be tested
//! and benchmarked without MuJoCo; `db` (feature `testing`) builds the DB humanoid's arms and
//! trunk with it.

use nalgebra::{Matrix3, Matrix3xX, Rotation3, Unit, Vector3};

use crate::error::{IkError, check_finite, check_param};
use crate::kinematics::{Kinematics, SiteFrame, validate_q};

/// One revolute joint of a [`SerialChain`].
///
/// The joint's frame is its parent's frame (the world frame for the root) translated by
/// `offset` (in the parent's frame) and then rotated by `q` about `axis` (in the joint's own
/// frame, which at `q = 0` is parallel to the parent's). There are no fixed rotations: every
/// frame of the chain is parallel to the world at `q = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct RevoluteJoint {
    /// Joint name (e.g. `"R_SFE"`).
    pub name: String,
    /// Index of the parent joint, which must come earlier; `None` for a joint on the base.
    pub parent: Option<usize>,
    /// Position of the joint in the parent's frame (m); for a root joint, relative to the base.
    pub offset: Vector3<f64>,
    /// Rotation axis in the joint's frame; normalised by [`SerialChain::new`].
    pub axis: Vector3<f64>,
    /// Lower limit (rad).
    pub lower: f64,
    /// Upper limit (rad).
    pub upper: f64,
}

/// A site rigidly attached to a joint's frame (a hand at the end of the plate, say).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSite {
    /// Site name (e.g. `"R_HAND"`).
    pub name: String,
    /// The joint whose frame carries the site.
    pub joint: usize,
    /// Position of the site in that joint's frame (m).
    pub offset: Vector3<f64>,
}

/// A kinematic tree of revolute joints with analytic forward kinematics and Jacobians.
///
/// With every parent the previous joint it is a serial chain; the two-arm presets in `db`
/// (feature `testing`) branch at the trunk. Columns of a site's Jacobian for joints that are not
/// its ancestors are zero.
#[derive(Debug, Clone)]
pub struct SerialChain {
    base: Vector3<f64>,
    joints: Vec<RevoluteJoint>,
    sites: Vec<ChainSite>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// For each site, the joints from the root to the site's joint.
    site_paths: Vec<Vec<usize>>,
    /// Scratch: world rotation and position of every joint frame.
    rotations: Vec<Matrix3<f64>>,
    positions: Vec<Vector3<f64>>,
}

impl SerialChain {
    /// Builds a chain rooted at the world point `base`.
    ///
    /// # Errors
    /// [`IkError::InvalidParent`] if a parent index is not an earlier joint,
    /// [`IkError::InvalidLimits`] if `lower > upper` or a limit is NaN,
    /// [`IkError::NonFinite`] for a non-finite offset or axis, [`IkError::InvalidParameter`] for a
    /// zero axis, [`IkError::UnknownJoint`] for a site on a joint that does not exist.
    pub fn new(
        base: Vector3<f64>,
        mut joints: Vec<RevoluteJoint>,
        sites: Vec<ChainSite>,
    ) -> Result<Self, IkError> {
        check_finite("chain base", base.as_slice())?;
        for (i, joint) in joints.iter_mut().enumerate() {
            if let Some(parent) = joint.parent
                && parent >= i
            {
                return Err(IkError::InvalidParent { joint: i, parent });
            }
            check_finite("joint offset", joint.offset.as_slice())?;
            check_finite("joint axis", joint.axis.as_slice())?;
            let norm = joint.axis.norm();
            check_param(
                "RevoluteJoint::axis norm",
                norm,
                norm > 1e-12,
                "a non-zero axis",
            )?;
            joint.axis /= norm;
            if joint.lower.is_nan() || joint.upper.is_nan() || joint.lower > joint.upper {
                return Err(IkError::InvalidLimits {
                    joint: i,
                    lower: joint.lower,
                    upper: joint.upper,
                });
            }
        }
        let mut site_paths = Vec::with_capacity(sites.len());
        for site in &sites {
            if site.joint >= joints.len() {
                return Err(IkError::UnknownJoint {
                    joint: site.joint,
                    n_joints: joints.len(),
                });
            }
            check_finite("site offset", site.offset.as_slice())?;
            let mut path = Vec::new();
            let mut joint = Some(site.joint);
            while let Some(j) = joint {
                path.push(j);
                joint = joints[j].parent;
            }
            path.reverse();
            site_paths.push(path);
        }
        let n = joints.len();
        Ok(Self {
            base,
            lower: joints.iter().map(|j| j.lower).collect(),
            upper: joints.iter().map(|j| j.upper).collect(),
            joints,
            sites,
            site_paths,
            rotations: vec![Matrix3::identity(); n],
            positions: vec![Vector3::zeros(); n],
        })
    }

    /// The joints, in order.
    pub fn joints(&self) -> &[RevoluteJoint] {
        &self.joints
    }

    /// The sites, in order.
    pub fn sites(&self) -> &[ChainSite] {
        &self.sites
    }

    /// The world point the root joints are offset from.
    pub fn base(&self) -> Vector3<f64> {
        self.base
    }

    /// Forward kinematics of all joint frames into the scratch buffers (q already validated).
    fn forward(&mut self, q: &[f64]) {
        for (i, joint) in self.joints.iter().enumerate() {
            let (parent_rot, parent_pos) = match joint.parent {
                Some(p) => (self.rotations[p], self.positions[p]),
                None => (Matrix3::identity(), self.base),
            };
            let local = Rotation3::from_axis_angle(&Unit::new_unchecked(joint.axis), q[i]);
            self.positions[i] = parent_pos + parent_rot * joint.offset;
            self.rotations[i] = parent_rot * local.matrix();
        }
    }
}

impl Kinematics for SerialChain {
    fn dof(&self) -> usize {
        self.joints.len()
    }

    fn lower_limits(&self) -> &[f64] {
        &self.lower
    }

    fn upper_limits(&self) -> &[f64] {
        &self.upper
    }

    fn frame(&mut self, q: &[f64], site: usize) -> Result<SiteFrame, IkError> {
        validate_q(self.dof(), q)?;
        let Some(spec) = self.sites.get(site) else {
            return Err(IkError::UnknownSite {
                site,
                n_sites: self.sites.len(),
            });
        };
        let (joint, offset) = (spec.joint, spec.offset);
        self.forward(q);
        let rotation = self.rotations[joint];
        let position = self.positions[joint] + rotation * offset;
        let n = self.dof();
        let mut jac_pos = Matrix3xX::zeros(n);
        let mut jac_rot = Matrix3xX::zeros(n);
        for &k in &self.site_paths[site] {
            // The axis in world coordinates is the same before and after the joint's own
            // rotation, since that rotation is about the axis.
            let axis = self.rotations[k] * self.joints[k].axis;
            jac_rot.set_column(k, &axis);
            jac_pos.set_column(k, &axis.cross(&(position - self.positions[k])));
        }
        Ok(SiteFrame {
            position,
            rotation,
            jac_pos,
            jac_rot,
        })
    }

    fn site_index(&self, name: &str) -> Option<usize> {
        self.sites.iter().position(|s| s.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A planar two-link arm in the x-z plane, links 1 m and 0.5 m, both axes along y.
    fn planar() -> SerialChain {
        let joint = |name: &str, parent, offset| RevoluteJoint {
            name: name.into(),
            parent,
            offset,
            axis: Vector3::y(),
            lower: -3.0,
            upper: 3.0,
        };
        SerialChain::new(
            Vector3::zeros(),
            vec![
                joint("j0", None, Vector3::zeros()),
                joint("j1", Some(0), Vector3::new(1.0, 0.0, 0.0)),
            ],
            vec![ChainSite {
                name: "tip".into(),
                joint: 1,
                offset: Vector3::new(0.5, 0.0, 0.0),
            }],
        )
        .expect("valid chain")
    }

    #[test]
    fn planar_forward_kinematics_matches_closed_form() {
        let mut chain = planar();
        let (a, b) = (0.3_f64, -0.7_f64);
        let f = chain.frame(&[a, b], 0).expect("frame");
        // Rotation about +y by a maps +x to (cos a, 0, -sin a).
        let expected = Vector3::new(
            a.cos() + 0.5 * (a + b).cos(),
            0.0,
            -(a.sin() + 0.5 * (a + b).sin()),
        );
        assert_relative_eq!(f.position, expected, epsilon = 1e-12);
        assert_relative_eq!(
            f.jac_rot.column(0).into_owned(),
            Vector3::y(),
            epsilon = 1e-12
        );
        assert_eq!(chain.site_index("tip"), Some(0));
        assert_eq!(chain.site_index("nope"), None);
    }

    #[test]
    fn parent_must_come_first() {
        let err = SerialChain::new(
            Vector3::zeros(),
            vec![RevoluteJoint {
                name: "j".into(),
                parent: Some(0),
                offset: Vector3::zeros(),
                axis: Vector3::z(),
                lower: -1.0,
                upper: 1.0,
            }],
            vec![],
        )
        .unwrap_err();
        assert_eq!(
            err,
            IkError::InvalidParent {
                joint: 0,
                parent: 0
            }
        );
    }

    #[test]
    fn lower_above_upper_is_an_error() {
        let err = SerialChain::new(
            Vector3::zeros(),
            vec![RevoluteJoint {
                name: "j".into(),
                parent: None,
                offset: Vector3::zeros(),
                axis: Vector3::z(),
                lower: 1.0,
                upper: -1.0,
            }],
            vec![],
        )
        .unwrap_err();
        assert!(matches!(err, IkError::InvalidLimits { joint: 0, .. }));
    }

    #[test]
    fn zero_axis_is_an_error() {
        let err = SerialChain::new(
            Vector3::zeros(),
            vec![RevoluteJoint {
                name: "j".into(),
                parent: None,
                offset: Vector3::zeros(),
                axis: Vector3::zeros(),
                lower: -1.0,
                upper: 1.0,
            }],
            vec![],
        )
        .unwrap_err();
        assert!(matches!(err, IkError::InvalidParameter { .. }));
    }

    #[test]
    fn frame_rejects_bad_input() {
        let mut chain = planar();
        assert!(matches!(
            chain.frame(&[0.0], 0),
            Err(IkError::DimensionMismatch {
                expected: 2,
                found: 1,
                ..
            })
        ));
        assert!(matches!(
            chain.frame(&[0.0, f64::NAN], 0),
            Err(IkError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            chain.frame(&[0.0, 0.0], 1),
            Err(IkError::UnknownSite {
                site: 1,
                n_sites: 1
            })
        ));
    }
}
