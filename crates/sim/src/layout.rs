//! Named index maps: where each SL joint, box, hand and shoulder lives in MuJoCo's arrays.

use mujoco_rs::prelude::*;

use crate::SimError;

/// The 30 joints of DB in model order, with Schaal's SL names (DESIGN.md).
pub const JOINT_NAMES: [&str; N_JOINTS] = [
    "B_TR", "B_TAA", "B_TFE", //
    "R_SFE", "R_SAA", "R_HR", "R_EB", "R_WR", "R_WFE", "R_WAA", //
    "L_SFE", "L_SAA", "L_HR", "L_EB", "L_WR", "L_WFE", "L_WAA", //
    "B_HN", "B_HT", "B_HR", //
    "R_EP", "R_ET", "L_EP", "L_ET", //
    "R_HFE", "R_KFE", "R_AFE", "L_HFE", "L_KFE", "L_AFE",
];

/// Number of robot joints (and actuators).
pub const N_JOINTS: usize = 30;

/// The three boxes, in the order used everywhere (box 1, 2, 3 of the paper).
pub const BOX_NAMES: [&str; N_BOXES] = ["box_green", "box_pink", "box_blue"];

/// Number of boxes.
pub const N_BOXES: usize = 3;

/// The seven joints of each arm, shoulder to wrist.
pub const ARM_JOINTS: [&str; 7] = ["SFE", "SAA", "HR", "EB", "WR", "WFE", "WAA"];

/// One of the robot's two hands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Hand {
    /// The right hand (y < 0 side).
    Right,
    /// The left hand.
    Left,
}

impl Hand {
    /// Both hands, right first (the paper's a(1), a(2)).
    pub const BOTH: [Hand; 2] = [Hand::Right, Hand::Left];

    /// 0 for the right hand, 1 for the left.
    pub fn index(self) -> usize {
        match self {
            Hand::Right => 0,
            Hand::Left => 1,
        }
    }

    /// `R` or `L`, the SL prefix of this arm's joints.
    pub fn prefix(self) -> &'static str {
        match self {
            Hand::Right => "R",
            Hand::Left => "L",
        }
    }

    /// The other hand.
    pub fn other(self) -> Hand {
        match self {
            Hand::Right => Hand::Left,
            Hand::Left => Hand::Right,
        }
    }

    /// The names of this arm's seven joints, e.g. `R_SFE`.
    pub fn arm_joints(self) -> [String; 7] {
        ARM_JOINTS.map(|j| format!("{}_{j}", self.prefix()))
    }

    fn site(self) -> &'static str {
        match self {
            Hand::Right => "r_hand",
            Hand::Left => "l_hand",
        }
    }

    fn shoulder_site(self) -> &'static str {
        match self {
            Hand::Right => "r_shoulder",
            Hand::Left => "l_shoulder",
        }
    }

    fn arm_root_body(self) -> &'static str {
        match self {
            Hand::Right => "r_shoulder_fe",
            Hand::Left => "l_shoulder_fe",
        }
    }
}

/// Where one robot joint lives.
#[derive(Debug, Clone, PartialEq)]
pub struct JointIndex {
    /// SL name.
    pub name: &'static str,
    /// MuJoCo joint id.
    pub id: usize,
    /// Address in `qpos`.
    pub qpos: usize,
    /// Address in `qvel`.
    pub dof: usize,
    /// Id of the actuator that drives it.
    pub actuator: usize,
    /// Joint range (rad).
    pub range: [f64; 2],
    /// Torque limit of its actuator (N m).
    pub torque_limit: f64,
}

/// Where one box lives.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxIndex {
    /// Body (and free joint, and geom) name.
    pub name: &'static str,
    /// Body id.
    pub body: usize,
    /// Geom id.
    pub geom: usize,
    /// Address of its 7 free-joint coordinates (position, quaternion w x y z) in `qpos`.
    pub qpos: usize,
    /// Address of its 6 velocities (linear, angular) in `qvel`.
    pub dof: usize,
    /// Half the edge length (m).
    pub half_size: f64,
}

/// What a geom is to imitgym (see [`Layout::geom_roles`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GeomRole {
    /// The box this geom is, if it is one.
    pub r#box: Option<usize>,
    /// Whether it is one of the right, the left arm's colliding geoms.
    pub hand: [bool; 2],
}

/// The named layout of the imitgym scene, resolved once when the model is loaded.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The 30 robot joints, in [`JOINT_NAMES`] order.
    pub joints: Vec<JointIndex>,
    /// The three boxes, in [`BOX_NAMES`] order.
    pub boxes: Vec<BoxIndex>,
    /// Site ids of the hands (right, left).
    pub hand_sites: [usize; 2],
    /// Site ids of the shoulders (right, left).
    pub shoulder_sites: [usize; 2],
    /// For each hand (right, left), the ids of the colliding geoms of that arm.
    pub hand_geoms: [Vec<usize>; 2],
    /// For each geom id: which box it is (`Some(b)`), and whether it belongs to the right and
    /// to the left arm's colliding geoms, so that a contact is classified without a search.
    pub geom_roles: Vec<GeomRole>,
    /// Geom id of the table top.
    pub table_geom: usize,
    /// Height of the table's top surface (m).
    pub table_height: f64,
    /// `nq`, `nv`, `nu` of the model.
    pub dims: (usize, usize, usize),
}

fn id(
    model: &MjModel,
    kind: MjtObjBase,
    kind_name: &'static str,
    name: &str,
) -> Result<usize, SimError> {
    model
        .name_to_id(kind, name)
        .ok_or_else(|| SimError::MissingName {
            kind: kind_name,
            name: name.to_string(),
        })
}

impl Layout {
    /// Resolves every name imitgym needs; a missing one is a [`SimError::MissingName`].
    pub fn resolve(model: &MjModel) -> Result<Self, SimError> {
        use mujoco_rs::mujoco_c::_mjtObjBase::*;
        let jnt_type = model.jnt_type();
        let qposadr = model.jnt_qposadr();
        let dofadr = model.jnt_dofadr();
        let ranges = model.jnt_range();
        let ctrlrange = model.actuator_ctrlrange();
        // SAFETY: `actuator_trnid` has 2 * nu entries in a valid compiled model.
        let trnid = unsafe {
            std::slice::from_raw_parts(model.ffi().actuator_trnid, 2 * model.ffi().nu as usize)
        };
        let mut joints = Vec::with_capacity(N_JOINTS);
        for name in JOINT_NAMES {
            let j = id(model, mjOBJ_JOINT, "joint", name)?;
            if jnt_type[j] != MjtJoint::mjJNT_HINGE {
                return Err(SimError::BadElement {
                    kind: "joint",
                    name: name.into(),
                    reason: "not a hinge".into(),
                });
            }
            let a = id(model, mjOBJ_ACTUATOR, "actuator", name)?;
            if trnid[2 * a] as usize != j {
                return Err(SimError::BadElement {
                    kind: "actuator",
                    name: name.into(),
                    reason: "does not drive the joint of the same name".into(),
                });
            }
            let [lo, hi] = ctrlrange[a];
            joints.push(JointIndex {
                name,
                id: j,
                qpos: qposadr[j] as usize,
                dof: dofadr[j] as usize,
                actuator: a,
                range: ranges[j],
                torque_limit: hi.min(-lo),
            });
        }
        let mut boxes = Vec::with_capacity(N_BOXES);
        let geom_size = model.geom_size();
        for name in BOX_NAMES {
            let body = id(model, mjOBJ_BODY, "body", name)?;
            let joint = id(model, mjOBJ_JOINT, "joint", name)?;
            if jnt_type[joint] != MjtJoint::mjJNT_FREE {
                return Err(SimError::BadElement {
                    kind: "joint",
                    name: name.into(),
                    reason: "not a free joint".into(),
                });
            }
            let geom = id(model, mjOBJ_GEOM, "geom", name)?;
            boxes.push(BoxIndex {
                name,
                body,
                geom,
                qpos: qposadr[joint] as usize,
                dof: dofadr[joint] as usize,
                half_size: geom_size[geom][0],
            });
        }
        let site = |n| id(model, mjOBJ_SITE, "site", n);
        let hand_sites = [site(Hand::Right.site())?, site(Hand::Left.site())?];
        let shoulder_sites = [
            site(Hand::Right.shoulder_site())?,
            site(Hand::Left.shoulder_site())?,
        ];
        let parents = model.body_parentid();
        let descends_from = |mut b: usize, root: usize| loop {
            if b == root {
                return true;
            }
            if b == 0 {
                return false;
            }
            b = parents[b] as usize;
        };
        let geom_body = model.geom_bodyid();
        let contype = model.geom_contype();
        let mut hand_geoms: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
        for hand in Hand::BOTH {
            let root = id(model, mjOBJ_BODY, "body", hand.arm_root_body())?;
            hand_geoms[hand.index()] = (0..model.ffi().ngeom as usize)
                .filter(|&g| contype[g] != 0 && descends_from(geom_body[g] as usize, root))
                .collect();
            if hand_geoms[hand.index()].is_empty() {
                return Err(SimError::BadElement {
                    kind: "body",
                    name: hand.arm_root_body().into(),
                    reason: "the arm has no colliding geom".into(),
                });
            }
        }
        let table_geom = id(model, mjOBJ_GEOM, "geom", "table_top")?;
        let table_site = site("table_top")?;
        // SAFETY: `site_pos` has 3 * nsite entries; `body_pos` 3 * nbody; the ids are in range.
        let table_height = unsafe {
            let m = model.ffi();
            let body = *m.site_bodyid.add(table_site) as usize;
            *m.site_pos.add(3 * table_site + 2) + *m.body_pos.add(3 * body + 2)
        };
        let m = model.ffi();
        let mut geom_roles = vec![GeomRole::default(); m.ngeom as usize];
        for (b, bx) in boxes.iter().enumerate() {
            geom_roles[bx.geom].r#box = Some(b);
        }
        for (h, geoms) in hand_geoms.iter().enumerate() {
            for &g in geoms {
                geom_roles[g].hand[h] = true;
            }
        }
        Ok(Layout {
            joints,
            boxes,
            hand_sites,
            shoulder_sites,
            hand_geoms,
            geom_roles,
            table_geom,
            table_height,
            dims: (m.nq as usize, m.nv as usize, m.nu as usize),
        })
    }

    /// Index (0..30) of the joint with this SL name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Lower joint limits, in joint order.
    pub fn lower_limits(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.range[0]).collect()
    }

    /// Upper joint limits, in joint order.
    pub fn upper_limits(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.range[1]).collect()
    }
}
