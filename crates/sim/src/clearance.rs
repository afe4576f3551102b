//! How close the robot's arms come to the boxes at a posture, by MuJoCo's own geometry
//! (`mj_kinematics` and `mj_geomDistance`), on a scratch `MjData` that never disturbs a running
//! simulation: a planned motion can be checked before it is simulated.

use std::sync::Arc;

use mujoco_rs::prelude::*;

use crate::error::check_vector;
use crate::layout::N_BOXES;
use crate::simulation::BoxPose;
use crate::{Scene, SimError};

/// Where the arms' colliding geoms were over a motion: their poses at sampled postures, kept
/// only where they came within reach of a box on the table ([`Clearance::sweep`]).
#[derive(Debug, Clone, Default)]
pub struct Sweep {
    /// (geom, position, rotation matrix row-major).
    poses: Vec<(usize, [f64; 3], [f64; 9])>,
}

impl Sweep {
    /// Geom poses kept.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Whether no geom ever came low enough.
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }
}

/// How far (m) beyond the bounding spheres' reach [`Clearance::least_to_box`]'s squared-distance
/// test leaves a geom out: far more than the rounding of a squared distance or of `hypot` at
/// the scene's scale (1e-15 m), so that it leaves out only geoms `to_box`'s own test does
/// (`tests/clearance.rs` compares the two).
const SQUARED_TEST_MARGIN: f64 = 1e-6;

/// Where the boxes' geoms stand for a placement of the boxes, as [`Clearance::set`] places
/// them (MuJoCo's `mj_kinematics`): what [`Clearance::least_to_box`] measures against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedBoxes {
    /// (position, rotation matrix row-major) of each box's geom, box order.
    poses: [([f64; 3], [f64; 9]); N_BOXES],
}

/// Distances between the colliding geoms of both arms (hands, forearms, upper arms) and the
/// boxes, at a given posture and box placement.
#[derive(Debug)]
pub struct Clearance {
    /// The model `data` was made from, shared (`MjData::model` would give a reference that
    /// `.clone()` deep-copies).
    model: Arc<MjModel>,
    data: MjData<Arc<MjModel>>,
    robot_qpos: Vec<usize>,
    box_qpos: [usize; N_BOXES],
    box_geoms: [usize; N_BOXES],
    arm_geoms: Vec<usize>,
}

impl Clearance {
    /// A clearance checker for `scene`.
    pub fn new(scene: &Scene) -> Self {
        crate::init();
        let layout = scene.layout();
        Clearance {
            model: Arc::clone(scene.model()),
            data: MjData::new(Arc::clone(scene.model())),
            robot_qpos: layout.joints.iter().map(|j| j.qpos).collect(),
            box_qpos: std::array::from_fn(|b| layout.boxes[b].qpos),
            box_geoms: std::array::from_fn(|b| layout.boxes[b].geom),
            arm_geoms: layout.hand_geoms.iter().flatten().copied().collect(),
        }
    }

    /// Places the robot at posture `q` and the boxes at `boxes` (the scratch copy only).
    pub fn set(&mut self, q: &[f64], boxes: &[BoxPose; N_BOXES]) -> Result<(), SimError> {
        check_vector("posture", q, self.robot_qpos.len())?;
        self.put_boxes(boxes)?;
        let qpos = self.data.qpos_mut();
        for (&a, &v) in self.robot_qpos.iter().zip(q) {
            qpos[a] = v;
        }
        self.kinematics();
        Ok(())
    }

    /// Writes the boxes' free joints at `boxes` into the scratch copy, every pose checked
    /// before any is written.
    fn put_boxes(&mut self, boxes: &[BoxPose; N_BOXES]) -> Result<(), SimError> {
        for b in boxes {
            check_vector("box position", &b.pos, 3)?;
            check_vector("box orientation", &b.quat, 4)?;
        }
        let qpos = self.data.qpos_mut();
        for (&a, b) in self.box_qpos.iter().zip(boxes) {
            qpos[a..a + 3].copy_from_slice(&b.pos);
            qpos[a + 3..a + 7].copy_from_slice(&b.quat);
        }
        Ok(())
    }

    /// `mj_kinematics` on the scratch copy: the geom poses `mj_geomDistance` reads.
    fn kinematics(&mut self) {
        // SAFETY: `data` was made from `model`.
        unsafe { mujoco_rs::mujoco_c::mj_kinematics(self.model.ffi(), self.data.ffi_mut()) };
    }

    /// The geom of box `b`.
    fn box_geom(&self, b: usize) -> Result<usize, SimError> {
        self.box_geoms
            .get(b)
            .copied()
            .ok_or_else(|| SimError::OutOfRange {
                what: "box index",
                value: b.to_string(),
                allowed: format!("0..{N_BOXES}"),
            })
    }

    /// Puts geom `g` of the scratch copy at `pos`, turned by the row-major `mat`.
    fn put_geom(&mut self, g: usize, pos: &[f64; 3], mat: &[f64; 9]) {
        // SAFETY: `g` comes from this model's layout and indexes `geom_xpos` (3 per geom) and
        // `geom_xmat` (9 per geom) in range; only the scratch copy's geom poses are written.
        unsafe {
            let d = self.data.ffi_mut();
            std::ptr::copy_nonoverlapping(pos.as_ptr(), d.geom_xpos.add(3 * g), 3);
            std::ptr::copy_nonoverlapping(mat.as_ptr(), d.geom_xmat.add(9 * g), 9);
        }
    }

    /// MuJoCo's distance between arm geom `g`, put at `pos` and `mat`, and `box_geom` where it
    /// stands, capped at `distmax` (`mj_geomDistance` reads only the two geoms' poses).
    fn distance_at(
        &mut self,
        g: usize,
        pos: &[f64; 3],
        mat: &[f64; 9],
        box_geom: usize,
        distmax: f64,
    ) -> f64 {
        self.put_geom(g, pos, mat);
        self.geom_distance(g, box_geom, distmax)
    }

    /// MuJoCo's distance between arm geom `g` and `box_geom` where the scratch copy has them,
    /// capped at `distmax`.
    fn geom_distance(&mut self, g: usize, box_geom: usize, distmax: f64) -> f64 {
        // SAFETY: `data` was made from `model`; both geom ids come from its layout; `fromto`
        // may be null.
        unsafe {
            mujoco_rs::mujoco_c::mj_geomDistance(
                self.model.ffi(),
                self.data.ffi_mut(),
                g as i32,
                box_geom as i32,
                distmax,
                std::ptr::null_mut(),
            )
        }
    }

    /// The arms' geom poses over `postures` (robot joint vectors), those whose bounding
    /// sphere reaches below height `below_z` (m): the part of a motion that could touch a box
    /// standing on the table.
    pub fn sweep<'a>(
        &mut self,
        postures: impl IntoIterator<Item = &'a [f64]>,
        below_z: f64,
    ) -> Result<Sweep, SimError> {
        let mut sweep = Sweep::default();
        let far = [BoxPose {
            pos: [0.0, 0.0, -10.0],
            quat: [1.0, 0.0, 0.0, 0.0],
        }; N_BOXES];
        for q in postures {
            self.set(q, &far)?;
            let rbound = self.model.geom_rbound();
            let xpos = self.data.geom_xpos();
            let xmat = self.data.geom_xmat();
            for &g in &self.arm_geoms {
                if xpos[g][2] - rbound[g] < below_z {
                    sweep.poses.push((g, xpos[g], xmat[g]));
                }
            }
        }
        Ok(sweep)
    }

    /// The arms' geom poses over `postures`, every one of them (none left out by height): what
    /// [`Clearance::set`] at each posture gives [`Clearance::to_box`] to measure, computed once
    /// for [`Clearance::least_to_box`] to measure against any placement of the boxes.
    pub fn arm_sweep<'a>(
        &mut self,
        postures: impl IntoIterator<Item = &'a [f64]>,
    ) -> Result<Sweep, SimError> {
        self.sweep(postures, f64::INFINITY)
    }

    /// Where the boxes' geoms stand with the boxes at `boxes`: one `mj_kinematics` (the robot's
    /// posture is left as it was; a box's geom does not depend on it).
    pub fn place(&mut self, boxes: &[BoxPose; N_BOXES]) -> Result<PlacedBoxes, SimError> {
        self.put_boxes(boxes)?;
        self.kinematics();
        let (xpos, xmat) = (self.data.geom_xpos(), self.data.geom_xmat());
        Ok(PlacedBoxes {
            poses: self.box_geoms.map(|g| (xpos[g], xmat[g])),
        })
    }

    /// The least over the postures of `sweep` ([`Clearance::arm_sweep`]) of what
    /// [`Clearance::to_box`] gives for box `b` with the boxes at `placed`, capped at `max`: the
    /// same distances (each asked of `mj_geomDistance` with `max`, for the arm geoms whose
    /// bounding sphere comes within `max`), without a `mj_kinematics` per posture.
    pub fn least_to_box(
        &mut self,
        sweep: &Sweep,
        b: usize,
        placed: &PlacedBoxes,
        max: f64,
    ) -> Result<f64, SimError> {
        let box_geom = self.box_geom(b)?;
        let (centre, mat) = placed.poses[b];
        self.put_geom(box_geom, &centre, &mat);
        // The model shared, not borrowed from `self`, which measures below.
        let model = Arc::clone(&self.model);
        let rbound = model.geom_rbound();
        let mut least = max;
        for (g, p, r) in &sweep.poses {
            let (dx, dy, dz) = (p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]);
            // First without `hypot` (most geoms are far from most boxes): a squared distance
            // beyond the spheres' reach by a micrometre, far more than the rounding of either
            // form, cannot pass the test below.
            let reach = rbound[*g] + rbound[box_geom] + max + SQUARED_TEST_MARGIN;
            if reach >= 0.0 && dx * dx + dy * dy + dz * dz > reach * reach {
                continue;
            }
            // `to_box`'s test: bounding spheres further apart than `max` are not asked.
            let gap = dx.hypot(dy).hypot(dz);
            let near = gap - rbound[*g] - rbound[box_geom] < max;
            if !near {
                continue;
            }
            least = least.min(self.distance_at(*g, p, r, box_geom, max));
        }
        Ok(least)
    }

    /// The least distance (m) between box `b`, placed at `at`, and the arms' geoms anywhere in
    /// `sweep`, capped at `max`.
    pub fn sweep_to_box(
        &mut self,
        sweep: &Sweep,
        b: usize,
        at: &BoxPose,
        max: f64,
    ) -> Result<f64, SimError> {
        let box_geom = self.box_geom(b)?;
        check_vector("box position", &at.pos, 3)?;
        check_vector("box orientation", &at.quat, 4)?;
        let mut mat = [0.0; 9];
        // SAFETY: `mat` holds 9 numbers, `quat` 4.
        unsafe { mujoco_rs::mujoco_c::mju_quat2Mat(&mut mat, &at.quat) };
        self.put_geom(box_geom, &at.pos, &mat);
        // The model shared, not borrowed from `self`, which measures below.
        let model = Arc::clone(&self.model);
        let rbound = model.geom_rbound();
        let mut least = max;
        for (g, p, r) in &sweep.poses {
            let gap = (p[0] - at.pos[0])
                .hypot(p[1] - at.pos[1])
                .hypot(p[2] - at.pos[2]);
            if gap - rbound[*g] - rbound[box_geom] >= least {
                continue;
            }
            least = least.min(self.distance_at(*g, p, r, box_geom, least));
        }
        Ok(least)
    }

    /// The least distance (m) between any arm geom and box `b`, at the placement of the last
    /// [`Clearance::set`], capped at `max` (MuJoCo returns `max` when the geoms are further
    /// apart, so a small `max` is cheap). Negative when they overlap.
    pub fn to_box(&mut self, b: usize, max: f64) -> Result<f64, SimError> {
        let box_geom = self.box_geom(b)?;
        let rbound = self.model.geom_rbound();
        let xpos = self.data.geom_xpos();
        let centre = xpos[box_geom];
        let near: Vec<usize> = self
            .arm_geoms
            .iter()
            .copied()
            .filter(|&g| {
                // Bounding spheres further apart than `max` cannot be closer than `max`.
                let p = xpos[g];
                let gap = (p[0] - centre[0])
                    .hypot(p[1] - centre[1])
                    .hypot(p[2] - centre[2]);
                gap - rbound[g] - rbound[box_geom] < max
            })
            .collect();
        let mut least = max;
        for g in near {
            least = least.min(self.geom_distance(g, box_geom, max));
        }
        Ok(least)
    }
}
