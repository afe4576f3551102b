//! The rest posture of an imitator other than the DB humanoid (the DB humanoid's is the
//! paper's, [`crate::REST_POSTURE`]): every joint at 0, kept off its limits, and moved where
//! its motors could not hold it against gravity.

use mujoco_rs::prelude::*;

/// How far inside its range (a share of the range) the rest angle of another imitator's joint
/// whose range does not hold 0 strictly inside is put: a tenth. A joint resting at a limit
/// rests on the limit's constraint, and an elbow at its straight limit is at a singularity
/// from which the hand IK does not fold it: the two-armed test torso
/// (`tests/fixtures/robots/torso2.urdf`, elbows 0..2.4 rad) resting with straight elbows
/// reached none of the places a box can be put at (`tests/tests/env_imitators.rs`). A joint
/// whose range holds 0 rests at 0: moving it too (the one-armed test arm's elbow, 0.1 rad
/// inside its limit, to 0.2) bent the arm that stands straight up, its hand above the
/// hand-target box, and the env's first hand target then dropped the hand into the box at
/// the IK's full speed (the letter drawn from there scored 31 % instead of 1 %:
/// `another_imitators_letter_is_told_from_the_other_letters`).
pub const REST_LIMIT_MARGIN: f64 = 0.1;

/// The rest angle of a joint of another imitator than the DB humanoid: 0 if it has no limits
/// or its range holds 0 strictly inside, else the nearest angle [`REST_LIMIT_MARGIN`] of its
/// range inside its limits.
pub(crate) fn zero_rest(range: Option<[f64; 2]>) -> f64 {
    range.map_or(0.0, |[lo, hi]| {
        if lo < 0.0 && 0.0 < hi {
            return 0.0;
        }
        let margin = REST_LIMIT_MARGIN * (hi - lo);
        0.0f64.clamp(lo + margin, hi - margin)
    })
}

/// The share of a motor's torque limit that gravity may take at rest: a half. At 0 a robot's
/// arm may stick out straight and level, and a motor whose limit is less than the arm's
/// weight's torque there (a PR2's shoulder, 52 N m of gravity at level against 30 N m of
/// effort: the real one has a spring counterbalance, which its URDF does not describe) cannot
/// hold it; a motor nearly saturated by gravity has too little left to track (TIAGo's
/// shoulder, 30 of 39 N m, held its rest to 1.5e-2 rad). Every other robot of
/// `tests/robot_corpus` needs at most 0.39 of its limit at 0 (UR5's shoulder) and keeps that
/// rest untouched. Measured by the corpus test (`crates/cli/tests/robot_corpus.rs`: the rest
/// is held to 1e-2 rad on the hands' chains).
pub const REST_GRAVITY_SHARE: f64 = 0.5;

/// The coarsest and finest turn (rad) of a joint the search of [`imitator_rest`] tries.
const SEARCH_STEP: [f64; 2] = [0.2, 0.01];

/// Most moves of that search (each turns one joint by one step).
const SEARCH_ROUNDS: usize = 200;

/// One actuated joint, as the rest posture sees it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RestJoint {
    pub(crate) qpos: usize,
    pub(crate) dof: usize,
    /// Its range, if limited.
    pub(crate) range: Option<[f64; 2]>,
    pub(crate) slide: bool,
    pub(crate) torque_limit: f64,
}

/// The rest posture of `model`'s robot, one angle per joint of `joints`: each at
/// [`zero_rest`]; if gravity then takes more than [`REST_GRAVITY_SHARE`] of a motor's limit,
/// the robot is let down: its hinges turned, one a step (a compass search, steps of 0.2 rad
/// halved down to 0.01, within [`REST_LIMIT_MARGIN`] of their limits), each move the one that
/// lowers its centre of mass most and puts no part of the robot lower than the zero posture's
/// lowest point (the floor it stands on), until no motor carries more than that share or
/// nothing goes lower (arms that hang as far as their limits and the floor let them). A descent, not a search for
/// the least torques: those have local minima (a PR2 folding its forearms up to its face).
/// Deterministic; a robot whose motors hold the zero posture keeps it.
pub(crate) fn imitator_rest(model: &MjModel, joints: &[RestJoint]) -> Vec<f64> {
    let mut rest: Vec<f64> = joints.iter().map(|j| zero_rest(j.range)).collect();
    let Ok(mut data) = MjData::try_new(model) else {
        return rest;
    };
    let mass = model.body_mass();
    // The robot's geoms: those of the bodies under the same root as its joints' (not the
    // floor's, the table's or the boxes' in the world's model).
    let (roots, geom_body) = (model.body_rootid(), model.geom_bodyid());
    let root = joints
        .first()
        .map(|j| roots[model.dof_bodyid()[j.dof] as usize]);
    let geoms: Vec<usize> = (0..geom_body.len())
        .filter(|&g| Some(roots[geom_body[g] as usize]) == root)
        .collect();
    // Whether every motor holds `q` with the share to spare, the robot's potential energy
    // there (per unit gravity), and its lowest point.
    let mut judge = |q: &[f64]| -> (bool, f64, f64) {
        for (j, &a) in joints.iter().zip(q) {
            data.qpos_mut()[j.qpos] = a;
        }
        data.kinematics();
        data.com_pos();
        // qvel is 0: the bias is gravity's torque alone.
        let bias = data.rne(false);
        let held = joints
            .iter()
            .all(|j| bias[j.dof].abs() <= REST_GRAVITY_SHARE * j.torque_limit);
        let height = mass.iter().zip(data.xipos()).map(|(m, p)| m * p[2]).sum();
        let lowest = geoms
            .iter()
            .map(|&g| crate::geom_extent::geom_world_box(model, &data, g)[0][2])
            .fold(f64::INFINITY, f64::min);
        (held, height, lowest)
    };
    let (mut held, mut height, floor) = judge(&rest);
    if held {
        return rest;
    }
    let bounds: Vec<[f64; 2]> = joints
        .iter()
        .zip(&rest)
        .map(|(j, &q)| match j.range {
            Some([lo, hi]) => {
                let m = REST_LIMIT_MARGIN * (hi - lo);
                [(lo + m).min(q), (hi - m).max(q)]
            }
            None => [-std::f64::consts::PI, std::f64::consts::PI],
        })
        .collect();
    let mut step = SEARCH_STEP[0];
    for _ in 0..SEARCH_ROUNDS {
        if held || step < SEARCH_STEP[1] {
            break;
        }
        let mut best: Option<(bool, f64, usize, f64)> = None;
        for (k, j) in joints.iter().enumerate() {
            if j.slide {
                continue;
            }
            for sign in [1.0, -1.0] {
                let to = (rest[k] + sign * step).clamp(bounds[k][0], bounds[k][1]);
                if to == rest[k] {
                    continue;
                }
                let from = std::mem::replace(&mut rest[k], to);
                let (h, e, low) = judge(&rest);
                rest[k] = from;
                // Nothing lower than the zero posture's lowest point: a robot standing on
                // its wheels does not hang its hands through the floor.
                if low >= floor - 1e-9 && e < best.map_or(height, |b| b.1) {
                    best = Some((h, e, k, to));
                }
            }
        }
        match best {
            Some((h, e, k, to)) => {
                rest[k] = to;
                (held, height) = (h, e);
            }
            None => step /= 2.0,
        }
    }
    rest
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A level arm of 1 kg at 0.5 m on a hinge (4.9 N m of gravity at 0) with a motor of
    /// `effort` N m, on a base whose pedestal reaches `depth` m below the hinge.
    fn arm(effort: f64, depth: f64) -> MjModel {
        crate::init();
        MjModel::from_xml_string(&format!(
            r#"<mujoco><worldbody><body name="base">
                 <geom type="box" pos="0 0 -{h}" size="0.05 0.05 {h}" mass="1"/>
                 <body name="arm">
                   <joint name="shoulder" axis="0 1 0" range="-1.5 1.5"/>
                   <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.02" mass="0"/>
                   <inertial pos="0.5 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
                 </body>
               </body></worldbody>
               <actuator><motor joint="shoulder" ctrlrange="-{effort} {effort}"/></actuator>
             </mujoco>"#,
            h = depth / 2.0
        ))
        .unwrap()
    }

    fn rest_of(effort: f64, depth: f64) -> f64 {
        imitator_rest(
            &arm(effort, depth),
            &[RestJoint {
                qpos: 0,
                dof: 0,
                range: Some([-1.5, 1.5]),
                slide: false,
                torque_limit: effort,
            }],
        )[0]
    }

    #[test]
    fn an_arm_its_motor_holds_rests_at_zero_and_a_weak_one_is_let_down() {
        // 4.9 N m of 20: held, kept at 0.
        assert_eq!(rest_of(20.0, 1.0), 0.0);
        // 4.9 N m of 6: let down (about y, positive turns the arm's tip down) until gravity
        // takes at most half of the motor: cos q <= 3 / 4.9.
        let q = rest_of(6.0, 1.0);
        let torque = 9.81 * 0.5 * q.cos();
        assert!(q > 0.0 && torque <= REST_GRAVITY_SHARE * 6.0, "{q}");
        // Not further than a step past where it holds.
        assert!(
            9.81 * 0.5 * (q - SEARCH_STEP[0]).cos() > REST_GRAVITY_SHARE * 6.0,
            "{q}"
        );
        // A motor too weak anywhere: as far down as the margin lets it.
        let q = rest_of(1.0, 1.0);
        assert!((q - (1.5 - REST_LIMIT_MARGIN * 3.0)).abs() < 1e-9, "{q}");
    }

    #[test]
    fn an_arm_is_not_let_down_through_the_floor_its_base_stands_on() {
        // The pedestal reaches 0.2 m down: the arm's tip (0.52 m out, with the capsule's
        // radius) may go down no further, sin q <= 0.18 / 0.5 or so, short of where it holds.
        let q = rest_of(1.0, 0.2);
        assert!(q > 0.0, "{q}");
        let tip = 0.52 * q.sin() + 0.02 * q.cos();
        assert!(tip <= 0.2 + 1e-9, "{q}: tip {tip}");
        assert!(
            0.52 * (q + SEARCH_STEP[1]).sin() + 0.02 > 0.2 - 0.01,
            "{q}: stopped early"
        );
    }
}
