//! Named index maps: where each SL joint, box, hand and shoulder lives in MuJoCo's arrays.

use mujoco_rs::prelude::*;

use crate::SimError;
use crate::inline_vec::MAX_JOINTS;

/// The 30 joints of DB in model order, with Schaal's SL names (`docs/ARCHITECTURE.md`).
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

    /// `right` or `left`.
    pub fn name(self) -> &'static str {
        match self {
            Hand::Right => "right",
            Hand::Left => "left",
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

    /// The name of this hand's site: `r_hand` or `l_hand`.
    pub fn site(self) -> &'static str {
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
}

/// Where one robot joint lives.
#[derive(Debug, Clone, PartialEq)]
pub struct JointIndex {
    /// Name (the SL name on the DB humanoid; the joint's and its motor's on other robots).
    pub name: String,
    /// MuJoCo joint id.
    pub id: usize,
    /// Address in `qpos`.
    pub qpos: usize,
    /// Address in `qvel`.
    pub dof: usize,
    /// Id of the actuator that drives it.
    pub actuator: usize,
    /// Joint range (rad or m); [`UNLIMITED_HINGE_RANGE`] for an unlimited hinge.
    pub range: [f64; 2],
    /// Whether the joint's range is a limit of the model (false for an unlimited hinge).
    pub limited: bool,
    /// Whether it is a slide (m) rather than a hinge (rad).
    pub slide: bool,
    /// Torque limit of its actuator (N m, or N for a slide).
    pub torque_limit: f64,
}

/// The range an unlimited hinge (a URDF `continuous` joint) is given in the action and
/// observation spaces (rad): one turn, centred on zero. MuJoCo itself keeps it unlimited.
pub const UNLIMITED_HINGE_RANGE: [f64; 2] = [-std::f64::consts::PI, std::f64::consts::PI];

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
    /// The robot's actuated joints: on the DB humanoid the 30 of [`JOINT_NAMES`], in that order
    /// ([`Layout::resolve`]); on another imitator every motor's joint, in actuator order
    /// ([`Layout::resolve_imitator`]).
    pub joints: Vec<JointIndex>,
    /// The rest posture, in joint order: [`crate::REST_POSTURE`] on the DB humanoid; on another
    /// imitator every joint at 0, kept off its limits and let down where its motors could not
    /// hold it against gravity (`crate::rest`: [`crate::REST_LIMIT_MARGIN`],
    /// [`crate::REST_GRAVITY_SHARE`]).
    pub rest: Vec<f64>,
    /// The three boxes, in [`BOX_NAMES`] order.
    pub boxes: Vec<BoxIndex>,
    /// Site ids of the hands the robot has (right, then left if it has two).
    pub hand_sites: Vec<usize>,
    /// Site ids of the shoulders, one per hand.
    pub shoulder_sites: Vec<usize>,
    /// For each hand, the ids of the colliding geoms of its arm.
    pub hand_geoms: Vec<Vec<usize>>,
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

/// The joint each actuator drives, in actuator order.
pub(crate) fn actuator_joints(model: &MjModel) -> Vec<usize> {
    let nu = model.ffi().nu as usize;
    // SAFETY: `actuator_trnid` has 2 * nu entries in a valid compiled model.
    let trnid = unsafe { std::slice::from_raw_parts(model.ffi().actuator_trnid, 2 * nu) };
    (0..nu).map(|a| trnid[2 * a] as usize).collect()
}

/// Where joint `j`, driven by actuator `a`, lives.
fn joint_index(model: &MjModel, name: &str, j: usize, a: usize) -> JointIndex {
    let limited = model.jnt_limited()[j];
    let slide = model.jnt_type()[j] == MjtJoint::mjJNT_SLIDE;
    let [lo, hi] = model.actuator_ctrlrange()[a];
    JointIndex {
        name: name.to_string(),
        id: j,
        qpos: model.jnt_qposadr()[j] as usize,
        dof: model.jnt_dofadr()[j] as usize,
        actuator: a,
        range: if limited || slide {
            model.jnt_range()[j]
        } else {
            UNLIMITED_HINGE_RANGE
        },
        limited,
        slide,
        torque_limit: hi.min(-lo),
    }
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
    /// Resolves every name imitgym needs on the DB humanoid's scene (its 30 SL joints, in
    /// [`JOINT_NAMES`] order, each a hinge driven by the motor of its name; both hands and
    /// shoulders; the boxes and the table); a missing one is a [`SimError::MissingName`].
    pub fn resolve(model: &MjModel) -> Result<Self, SimError> {
        use mujoco_rs::mujoco_c::_mjtObjBase::*;
        let jnt_type = model.jnt_type();
        let trnid = actuator_joints(model);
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
            if trnid[a] != j {
                return Err(SimError::BadElement {
                    kind: "actuator",
                    name: name.into(),
                    reason: "does not drive the joint of the same name".into(),
                });
            }
            joints.push(joint_index(model, name, j, a));
        }
        let rest = crate::scene::REST_POSTURE.to_vec();
        Self::with_joints(model, joints, rest, 2)
    }

    /// Resolves the layout of a scene whose robot is another imitator (as `imitgym-robot`
    /// writes it from a URDF): its joints are every motor's joint, in actuator order (each a
    /// hinge or a slide, at most [`MAX_JOINTS`]); its hands the sites `r_hand` and, for a
    /// second hand, `l_hand`, with the shoulder sites `r_shoulder` (and `l_shoulder`); its rest
    /// posture [`Layout::rest`]'s for another imitator. The DB humanoid resolves this way
    /// too, to the same joints as [`Layout::resolve`] but with that rest posture.
    pub fn resolve_imitator(model: &MjModel) -> Result<Self, SimError> {
        use mujoco_rs::mujoco_c::_mjtObjBase::*;
        let jnt_type = model.jnt_type();
        let nu = model.ffi().nu as usize;
        if nu > MAX_JOINTS {
            return Err(SimError::BadElement {
                kind: "robot",
                name: format!("{nu} actuators"),
                reason: format!("imitgym takes imitators of at most {MAX_JOINTS} motors"),
            });
        }
        let trnid = actuator_joints(model);
        let mut joints = Vec::with_capacity(nu);
        for (a, &j) in trnid.iter().enumerate() {
            let name = model
                .id_to_name(mjOBJ_ACTUATOR, a)
                .or_else(|| model.id_to_name(mjOBJ_JOINT, j))
                .unwrap_or_default()
                .to_string();
            if !matches!(jnt_type[j], MjtJoint::mjJNT_HINGE | MjtJoint::mjJNT_SLIDE) {
                return Err(SimError::BadElement {
                    kind: "actuator",
                    name,
                    reason: "drives a joint that is neither a hinge nor a slide".into(),
                });
            }
            joints.push(joint_index(model, &name, j, a));
        }
        if joints.is_empty() {
            return Err(SimError::BadElement {
                kind: "robot",
                name: "actuators".into(),
                reason: "the imitator has no motor".into(),
            });
        }
        let n_hands = if model.name_to_id(mjOBJ_SITE, Hand::Left.site()).is_some() {
            2
        } else {
            1
        };
        let rest = crate::rest::imitator_rest(
            model,
            &joints
                .iter()
                .map(|j| crate::rest::RestJoint {
                    qpos: j.qpos,
                    dof: j.dof,
                    range: j.limited.then_some(j.range),
                    slide: j.slide,
                    torque_limit: j.torque_limit,
                })
                .collect::<Vec<_>>(),
        );
        Self::with_joints(model, joints, rest, n_hands)
    }

    /// The hands the robot has: right, then left if it has two.
    pub fn hands(&self) -> &'static [Hand] {
        &Hand::BOTH[..self.hand_sites.len()]
    }

    /// Whether this is the DB humanoid's layout: its 30 SL joints in order and both hands.
    pub fn is_db_humanoid(&self) -> bool {
        self.hand_sites.len() == 2
            && self.joints.len() == N_JOINTS
            && self
                .joints
                .iter()
                .zip(JOINT_NAMES)
                .all(|(j, n)| j.name == n)
    }

    /// The layout around `joints`: the hands' sites and arms, the boxes and the table.
    fn with_joints(
        model: &MjModel,
        joints: Vec<JointIndex>,
        rest: Vec<f64>,
        n_hands: usize,
    ) -> Result<Self, SimError> {
        use mujoco_rs::mujoco_c::_mjtObjBase::*;
        let jnt_type = model.jnt_type();
        let (qposadr, dofadr) = (model.jnt_qposadr(), model.jnt_dofadr());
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
        let hands = &Hand::BOTH[..n_hands];
        let hand_sites: Vec<usize> = hands
            .iter()
            .map(|h| site(h.site()))
            .collect::<Result<_, _>>()?;
        let shoulder_sites: Vec<usize> = hands
            .iter()
            .map(|h| site(h.shoulder_site()))
            .collect::<Result<_, _>>()?;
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
        let site_body = model.site_bodyid();
        let geom_body = model.geom_bodyid();
        let contype = model.geom_contype();
        let mut hand_geoms = Vec::with_capacity(n_hands);
        for (h, hand) in hands.iter().enumerate() {
            // The arm: the largest subtree that holds this hand, lies under the shoulder
            // site's body, and does not hold the other hand (on the DB humanoid the shoulder
            // site is on the trunk and the arm starts at the shoulder's first body; on a
            // generated robot the site is on the body of the chain's first joint).
            let hand_body = site_body[hand_sites[h]] as usize;
            let shoulder_body = site_body[shoulder_sites[h]] as usize;
            let other = (n_hands == 2).then(|| site_body[hand_sites[1 - h]] as usize);
            let mut root = hand_body;
            loop {
                let p = parents[root] as usize;
                if p == 0
                    || !descends_from(p, shoulder_body)
                    || other.is_some_and(|o| descends_from(o, p))
                {
                    break;
                }
                root = p;
            }
            let geoms: Vec<usize> = (0..model.ffi().ngeom as usize)
                .filter(|&g| contype[g] != 0 && descends_from(geom_body[g] as usize, root))
                .collect();
            if geoms.is_empty() {
                return Err(SimError::BadElement {
                    kind: "body",
                    name: model
                        .id_to_name(mjOBJ_BODY, root)
                        .unwrap_or_default()
                        .to_string(),
                    reason: format!("the {} arm has no colliding geom", hand.name()),
                });
            }
            hand_geoms.push(geoms);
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
            rest,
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

    /// Index (in joint order) of the joint with this name.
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
