//! Forward kinematics and site Jacobians of the MuJoCo model, for the IK (`imitgym-ik`'s
//! [`Kinematics`] trait), on a scratch `MjData` that never disturbs a running simulation.

use std::sync::Arc;

use imitgym_ik::{IkError, Kinematics, SiteFrame};
use mujoco_rs::prelude::*;
use nalgebra::{Matrix3, Vector3};

use crate::error::check_vector;
use crate::layout::{Hand, JointIndex};
use crate::{Scene, SimError};

/// The trunk joints, in the order the chains put them.
pub const TRUNK_JOINTS: [&str; 3] = ["B_TR", "B_TAA", "B_TFE"];

/// A kinematic chain of chosen robot joints with chosen sites, evaluated by MuJoCo
/// (`mj_kinematics`, `mj_comPos`, `mj_jacSite`). Joints outside the chain stay at a base
/// configuration (the robot's rest posture, [`crate::Layout::rest`], unless set).
#[derive(Debug)]
pub struct MjKinematics {
    /// The model `data` was made from, shared (`MjData::model` would give a reference that
    /// `.clone()` deep-copies).
    model: Arc<MjModel>,
    data: MjData<Arc<MjModel>>,
    joints: Vec<JointIndex>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    sites: Vec<(String, usize)>,
    robot_qpos: Vec<usize>,
    /// The chain's joints' indices in the robot's joint order.
    indices: Vec<usize>,
    jacp: Vec<f64>,
    jacr: Vec<f64>,
}

impl MjKinematics {
    /// A chain of the named joints (SL names on the DB humanoid, in this order) with the named sites (trait site
    /// index = position in `sites`).
    pub fn new(scene: &Scene, joints: &[&str], sites: &[&str]) -> Result<Self, SimError> {
        crate::init();
        let layout = scene.layout();
        let indices: Vec<usize> = joints
            .iter()
            .map(|n| {
                layout.joint_index(n).ok_or_else(|| SimError::MissingName {
                    kind: "joint",
                    name: n.to_string(),
                })
            })
            .collect::<Result<_, _>>()?;
        let chain: Vec<JointIndex> = indices.iter().map(|&i| layout.joints[i].clone()).collect();
        let sites = sites
            .iter()
            .map(|n| {
                scene
                    .model()
                    .name_to_id(MjtObjBase::mjOBJ_SITE, n)
                    .map(|id| (n.to_string(), id))
                    .ok_or_else(|| SimError::MissingName {
                        kind: "site",
                        name: n.to_string(),
                    })
            })
            .collect::<Result<_, _>>()?;
        let nv = layout.dims.1;
        let mut k = MjKinematics {
            model: Arc::clone(scene.model()),
            data: MjData::new(Arc::clone(scene.model())),
            lower: chain.iter().map(|j| j.range[0]).collect(),
            upper: chain.iter().map(|j| j.range[1]).collect(),
            joints: chain,
            sites,
            robot_qpos: layout.joints.iter().map(|j| j.qpos).collect(),
            indices,
            jacp: vec![0.0; 3 * nv],
            jacr: vec![0.0; 3 * nv],
        };
        k.set_base_configuration(&layout.rest)?;
        Ok(k)
    }

    /// One arm (7 DOF, SFE..WAA) with its hand site.
    pub fn arm(scene: &Scene, hand: Hand) -> Result<Self, SimError> {
        let names = hand.arm_joints();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        Self::new(scene, &refs, &[hand.site()])
    }

    /// One arm and the trunk (10 DOF: B_TR, B_TAA, B_TFE, then the arm) with its hand site.
    pub fn arm_and_trunk(scene: &Scene, hand: Hand) -> Result<Self, SimError> {
        let names = hand.arm_joints();
        let refs: Vec<&str> = TRUNK_JOINTS
            .iter()
            .copied()
            .chain(names.iter().map(String::as_str))
            .collect();
        Self::new(scene, &refs, &[hand.site()])
    }

    /// The trunk and both arms (17 DOF) with both hand sites (right = site 0, left = site 1).
    pub fn both_arms_and_trunk(scene: &Scene) -> Result<Self, SimError> {
        let (r, l) = (Hand::Right.arm_joints(), Hand::Left.arm_joints());
        let refs: Vec<&str> = TRUNK_JOINTS
            .iter()
            .copied()
            .chain(r.iter().map(String::as_str))
            .chain(l.iter().map(String::as_str))
            .collect();
        Self::new(scene, &refs, &[Hand::Right.site(), Hand::Left.site()])
    }

    /// Sets the joints outside the chain (one angle per robot joint, in joint order; chain
    /// entries are ignored).
    pub fn set_base_configuration(&mut self, q: &[f64]) -> Result<(), SimError> {
        check_vector("base configuration", q, self.robot_qpos.len())?;
        let qpos = self.data.qpos_mut();
        for (&a, &v) in self.robot_qpos.iter().zip(q) {
            qpos[a] = v;
        }
        Ok(())
    }

    /// The chain's joints (SL names on the DB humanoid).
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints.iter().map(|j| j.name.as_str()).collect()
    }

    /// Indices of the chain's joints in the robot's joint order.
    pub fn joint_indices(&self) -> &[usize] {
        &self.indices
    }

    /// Extracts the chain's angles from the robot's (one per joint).
    ///
    /// # Panics
    /// If `q30` has fewer entries than the robot has joints (as indexing does; check it with
    /// [`MjKinematics::set_base_configuration`] first).
    pub fn chain_q(&self, q30: &[f64]) -> Vec<f64> {
        self.indices.iter().map(|&i| q30[i]).collect()
    }

    /// Writes chain angles into the robot's.
    ///
    /// # Panics
    /// If `q30` has fewer entries than the robot has joints.
    pub fn write_chain_q(&self, q: &[f64], q30: &mut [f64]) {
        for (&i, &v) in self.indices.iter().zip(q) {
            q30[i] = v;
        }
    }

    /// The model's id of the trait's site index `site`.
    fn site_id(&self, site: usize) -> Result<usize, IkError> {
        self.sites
            .get(site)
            .map(|&(_, id)| id)
            .ok_or(IkError::UnknownSite {
                site,
                n_sites: self.sites.len(),
            })
    }

    /// Writes the chain's `q` into the scratch data and runs the forward kinematics that
    /// `mj_jacSite` reads.
    fn forward(&mut self, q: &[f64]) -> Result<(), IkError> {
        if q.len() != self.joints.len() {
            return Err(IkError::DimensionMismatch {
                what: "q",
                expected: self.joints.len(),
                found: q.len(),
            });
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(IkError::NonFinite {
                what: "q",
                index: i,
                value: q[i],
            });
        }
        let qpos = self.data.qpos_mut();
        for (j, &v) in self.joints.iter().zip(q) {
            qpos[j.qpos] = v;
        }
        let m = &self.model;
        // SAFETY: `data` was made from `m`. mj_kinematics and mj_comPos fill exactly what
        // mj_jacSite reads (xpos, xmat, subtree_com, cdof).
        unsafe {
            let d = self.data.ffi_mut();
            mujoco_rs::mujoco_c::mj_kinematics(m.ffi(), d);
            mujoco_rs::mujoco_c::mj_comPos(m.ffi(), d);
        }
        Ok(())
    }

    /// The frame of the model's site `site_id` after [`Self::forward`], into `frame` (whose
    /// Jacobians have a column per chain joint).
    fn fill_frame(&mut self, site_id: usize, frame: &mut SiteFrame) {
        let m = &self.model;
        // SAFETY: `data` was made from `m`; the Jacobian buffers hold 3 * nv entries each; the
        // site id was resolved from this model; the kinematics it reads are current.
        unsafe {
            mujoco_rs::mujoco_c::mj_jacSite(
                m.ffi(),
                self.data.ffi_mut(),
                self.jacp.as_mut_ptr(),
                self.jacr.as_mut_ptr(),
                site_id as i32,
            );
        }
        let nv = m.ffi().nv as usize;
        let p = self.data.site_xpos()[site_id];
        let r = self.data.site_xmat()[site_id];
        for (c, j) in self.joints.iter().enumerate() {
            for row in 0..3 {
                frame.jac_pos[(row, c)] = self.jacp[row * nv + j.dof];
                frame.jac_rot[(row, c)] = self.jacr[row * nv + j.dof];
            }
        }
        frame.position = Vector3::new(p[0], p[1], p[2]);
        frame.rotation = Matrix3::from_row_slice(&r);
    }
}

impl Kinematics for MjKinematics {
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
        let site_id = self.site_id(site)?;
        self.forward(q)?;
        let mut frame = SiteFrame::zeros(self.joints.len());
        self.fill_frame(site_id, &mut frame);
        Ok(frame)
    }

    /// Forward kinematics once for all the sites (a tick of the two-hand IK asked for them
    /// hand by hand, running `mj_kinematics` and `mj_comPos` of the whole model each time).
    fn frames_into(
        &mut self,
        q: &[f64],
        sites: &[usize],
        out: &mut [SiteFrame],
    ) -> Result<(), IkError> {
        if sites.len() != out.len() {
            return Err(IkError::DimensionMismatch {
                what: "frames",
                expected: sites.len(),
                found: out.len(),
            });
        }
        self.forward(q)?;
        let dof = self.joints.len();
        for (frame, &site) in out.iter_mut().zip(sites) {
            if frame.jac_pos.ncols() != dof || frame.jac_rot.ncols() != dof {
                *frame = SiteFrame::zeros(dof);
            }
            let site_id = self.site_id(site)?;
            self.fill_frame(site_id, frame);
        }
        Ok(())
    }

    fn site_index(&self, name: &str) -> Option<usize> {
        self.sites.iter().position(|(n, _)| n == name)
    }
}
