//! Where to mount an imitator from URDF: the base pose closest to the one asked for from which
//! at least one hand reaches every place a reproduction layout can put a box, checked with the
//! env's own hand IK ([`HandTargetIk`]), and from which no link of the robot at rest touches
//! the table.

use std::path::Path;

use imitgym_robot::{Imitator, ImitatorOptions, Pose, RobotModel};
use imitgym_sim::{Hand, Scene, Simulation};

use crate::EnvError;
use crate::demonstrator::HAND_OBJECT_DISTANCE;
use crate::hand_ik::HandTargetIk;
use crate::layout::{RELOCATION_MAX_Y, RELOCATION_X, slot_centres};
use crate::spaces::HandTargetBox;

/// How far (m) the search moves the base from the pose asked for, along x (toward the table)
/// and z (up), in each direction: 40 cm covers a robot on a stand of the wrong height or a
/// metre-long arm mounted at the humanoid's pelvis.
pub const BASE_SEARCH_RANGE: f64 = 0.4;

/// The most the search raises a robot above the pose asked for (m): the table top's height
/// and [`BASE_SEARCH_RANGE`] above it, for an arm whose base stands on the floor.
pub const MAX_RAISE: f64 = 1.4;

/// The search's step (m): 5 cm, a quarter of a box slot's spacing.
pub const BASE_SEARCH_STEP: f64 = 0.05;

/// How close (m) a hand must come to a place, run by the IK from rest for
/// [`REACH_TICKS`], to reach it: the paper agent's tolerance on a push's path (2 cm).
pub const REACH_TOLERANCE: f64 = 0.02;

/// IK ticks (of 10 ms) a hand is given to reach a place from rest: 4 s, at the IK's 2 rad/s
/// enough for any reachable place.
pub const REACH_TICKS: usize = 400;

/// The places a hand must reach to push a box anywhere a reproduction layout can put one
/// (x, y; m): the demonstrations' slots (the same, jittered and shuffled layouts), and the
/// corners, edge midpoints and centre of the region relocated layouts are drawn in, each
/// moved out of the region by the hand's run-up distance |C| ([`HAND_OBJECT_DISTANCE`]): a
/// push starts |C| behind the box and ends |C| past it, in any of the eight directions. (Only
/// the box places themselves, a published 7-DOF arm was mounted where the boxes at the far
/// corners were at the end of its reach, and pushed none of them.)
pub fn reach_points() -> Vec<[f64; 2]> {
    let [x0, x1] = RELOCATION_X;
    let y = RELOCATION_MAX_Y;
    let c = HAND_OBJECT_DISTANCE;
    let mut points: Vec<[f64; 2]> = Vec::new();
    // The far corners first: where a robot falls short first.
    for (x, dx) in [(x1, c), (0.5 * (x0 + x1), 0.0), (x0, -c)] {
        for (yy, dy) in [(y, c), (-y, -c), (0.0, 0.0)] {
            points.push([x + dx, yy + dy]);
        }
    }
    points.extend(slot_centres());
    points
}

/// What [`choose_base`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseChoice {
    /// The base pose chosen.
    pub base: Pose,
    /// Each place of [`reach_points`] reached there, and the first hand that reaches it.
    pub reached: Vec<([f64; 2], Hand)>,
    /// How many base poses were tried.
    pub tried: usize,
}

/// What [`search_base`] found: the best pose, and whether a hand reaches every place there.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseSearch {
    /// The robot's name.
    pub name: String,
    /// The pose from which a hand reaches every place, or, when none does, the one from which
    /// the most are reached in [`reach_points`]' order before the first out of reach (the
    /// nearest of those), with every place it reaches.
    pub best: BaseChoice,
    /// Whether a hand reaches every place of [`reach_points`] from `best`.
    pub complete: bool,
}

/// The base pose nearest `options.base` (shifted along x, either way, by up to
/// [`BASE_SEARCH_RANGE`], and up by as much or to that above the table top, in steps of
/// [`BASE_SEARCH_STEP`], the nearest first) from which at
/// least one hand reaches every place of [`reach_points`] at the boxes' height and no link of
/// the robot at rest touches the table. Its orientation is kept. No such pose is an
/// [`EnvError::NotApplicable`] saying how many places the best one reached.
pub fn choose_base(urdf: &Path, options: &ImitatorOptions) -> Result<BaseChoice, EnvError> {
    let search = search_base(urdf, options)?;
    if search.complete {
        return Ok(search.best);
    }
    let (n, at) = (search.best.reached.len(), search.best.base);
    Err(EnvError::NotApplicable {
        task: "any manipulation".into(),
        imitator: search.name,
        reason: format!(
            "no base pose within {BASE_SEARCH_RANGE} m of {:?} lets a hand reach every place \
             a box can be put at (the best, {:?}, reaches {n} of {})",
            options.base.xyz,
            at.xyz,
            reach_points().len()
        ),
    })
}

/// The search of [`choose_base`], which keeps the best pose when no pose is complete. Every
/// pose touching the table at rest is an [`EnvError::NotApplicable`].
pub fn search_base(urdf: &Path, options: &ImitatorOptions) -> Result<BaseSearch, EnvError> {
    search_from(&read_model(urdf, options)?, options, true)
}

/// The robot of `urdf` as `options` read it.
fn read_model(urdf: &Path, options: &ImitatorOptions) -> Result<RobotModel, EnvError> {
    Ok(RobotModel::from_file(
        urdf,
        &options.packages,
        options.mesh_cache.as_deref(),
    )?)
}

/// [`search_base`] for the robot `model`, raised (`raise`) or kept at the height asked for.
fn search_from(
    model: &RobotModel,
    options: &ImitatorOptions,
    raise: bool,
) -> Result<BaseSearch, EnvError> {
    let steps = (BASE_SEARCH_RANGE / BASE_SEARCH_STEP).round() as i32;
    // Up, never down: a robot is not sunk into the floor it stands on to reach further. Up to
    // the search range above the pose asked for, or above the table top if that is higher:
    // an arm standing on the floor may have to be raised to the table's height (as on a
    // pedestal) to reach over it.
    let table_top = imitgym_sim::Scene::builtin()?.layout().table_height;
    let up = if raise {
        (BASE_SEARCH_RANGE + (table_top - options.base.xyz[2]).max(0.0)).min(MAX_RAISE)
    } else {
        0.0
    };
    let steps_up = (up / BASE_SEARCH_STEP).round() as i32;
    let mut shifts: Vec<(i32, i32)> = (-steps..=steps)
        .flat_map(|i| (0..=steps_up).map(move |k| (i, k)))
        .collect();
    shifts.sort_by_key(|&(i, k)| (i * i + k * k, -k, -i));
    let points = reach_points();
    let mut best: Option<BaseChoice> = None;
    // The URDF read once; each pose only writes its MJCF anew.
    let name = model.name.clone();
    let total = shifts.len();
    for (tried, (i, k)) in shifts.into_iter().enumerate() {
        let mut base = options.base;
        base.xyz[0] += f64::from(i) * BASE_SEARCH_STEP;
        base.xyz[2] += f64::from(k) * BASE_SEARCH_STEP;
        let (scene, chains) = mounted(model, options, base)?;
        let at_rest = Simulation::new(&scene);
        if at_rest.table_contacts() > 0 || at_rest.mounted_into_table() {
            continue;
        }
        let reached = reached_points(&scene, &chains, &points, Reach::UpToFirstMiss)?;
        let complete = reached.len() == points.len();
        let choice = BaseChoice {
            base,
            reached,
            tried: tried + 1,
        };
        if complete {
            return Ok(BaseSearch {
                best: choice,
                complete,
                name,
            });
        }
        if best
            .as_ref()
            .is_none_or(|b| choice.reached.len() > b.reached.len())
        {
            best = Some(choice);
        }
    }
    match best {
        Some(mut best) => {
            best.tried = total;
            // The search stops a pose at its first place out of reach; the best is reported
            // with every place it reaches.
            let (scene, chains) = mounted(model, options, best.base)?;
            best.reached = reached_points(&scene, &chains, &points, Reach::Every)?;
            Ok(BaseSearch {
                best,
                complete: false,
                name,
            })
        }
        None => Err(EnvError::NotApplicable {
            task: "any task".into(),
            imitator: name,
            reason: format!(
                "every base pose within {BASE_SEARCH_RANGE} m of {:?} puts a link of the robot \
                 at rest into the table",
                options.base.xyz
            ),
        }),
    }
}

/// `model` mounted at `base` with `options`' hands: its scene, and its hands' joint chains.
fn mounted(
    model: &RobotModel,
    options: &ImitatorOptions,
    base: Pose,
) -> Result<(Scene, Vec<Vec<String>>), EnvError> {
    let robot = Imitator::new(model.clone(), &options.hands, base)?;
    let chains = robot.hands().iter().map(|h| h.joints.clone()).collect();
    Ok((Scene::imitator(robot.mjcf())?, chains))
}

/// The base of `--base auto` (the default of every front: `robot check`, `demo`, `table1`,
/// Python): [`search_base`] from [`standing_base`], whatever `options.base` says, but a robot
/// that stands on links its joints move (feet, wheels: what is lowest off its hands' chains)
/// is not raised off the floor, only moved along it. Computed once a process for the same file
/// (its path, length and modification time) and options: a vector env or a benchmark makes
/// many envs of one robot.
pub fn auto_base(urdf: &Path, options: &ImitatorOptions) -> Result<BaseSearch, EnvError> {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static SEARCHED: OnceLock<Mutex<HashMap<String, BaseSearch>>> = OnceLock::new();
    let stamp = std::fs::metadata(urdf)
        .map(|m| format!("{} {:?}", m.len(), m.modified().ok()))
        .unwrap_or_default();
    let mut seed = options.clone();
    seed.base = Pose::default();
    let key = format!("{urdf:?} {stamp} {seed:?}");
    let memo = SEARCHED.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(found) = memo.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
        return Ok(found.clone());
    }
    let model = read_model(urdf, &seed)?;
    let footing;
    (seed.base, footing) = standing(&model, &seed)?;
    // A robot on its feet or wheels stays on the floor; an arm's base may be raised.
    let found = search_from(&model, &seed, !footing.on_joints)?;
    memo.lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(key, found.clone());
    Ok(found)
}

/// The base pose at which the robot, at rest, stands on the floor before the table: its root
/// at the origin but sideways, where its shoulders' middle is on the table's mid-line (to
/// [`BASE_SEARCH_STEP`]), raised by the depth of its lowest point
/// ([`imitgym_sim::rest_footing`]: the bottom of its geometry, nothing of it in the floor). A
/// humanoid stands on its feet (its root, the pelvis, at its legs' height, as the DB
/// humanoid's at the table), a mobile robot on its wheels, an arm on its base; an arm whose
/// root is its shoulder hangs from it at its length. The search of `--base auto` starts here.
pub fn standing_base(urdf: &Path, options: &ImitatorOptions) -> Result<Pose, EnvError> {
    Ok(standing(&read_model(urdf, options)?, options)?.0)
}

/// [`standing_base`] of the robot `model`, and what the robot stands on there.
fn standing(
    model: &RobotModel,
    options: &ImitatorOptions,
) -> Result<(Pose, imitgym_sim::RestFooting), EnvError> {
    let robot = Imitator::new(model.clone(), &options.hands, Pose::default())?;
    let chains: Vec<String> = robot
        .hands()
        .iter()
        .flat_map(|h| h.joints.clone())
        .collect();
    let footing = imitgym_sim::rest_footing(robot.mjcf(), &chains)?;
    let lowest = footing.lowest;
    // Sideways, the shoulders' middle on the table's mid-line (to the search's step): a
    // robot's one arm mounted on its side (TIAGo's, a humanoid's arm alone) reaches across
    // the table from its shoulder, not from its root.
    let scene = Scene::imitator(robot.mjcf())?;
    let sim = Simulation::new(&scene);
    let hands = scene.layout().hands();
    let mut y = 0.0;
    for &h in hands {
        y += sim.shoulder_position(h)?[1] / hands.len() as f64;
    }
    // (+ 0.0: a centred robot's -0.0 is 0.)
    let y = -(y / BASE_SEARCH_STEP).round() * BASE_SEARCH_STEP + 0.0;
    let pose = Pose {
        xyz: [0.0, y, (-lowest).max(0.0)],
        rpy: [0.0; 3],
    };
    Ok((pose, footing))
}

/// How many of [`reach_points`] a hand of `scene`'s robot (moving `chains`) reaches, and how
/// many there are: what an env checks before it runs a task with boxes. Computed once a
/// process for the same robot (`robot`, a digest of its MJCF) and chains.
pub(crate) fn places_reached(
    scene: &Scene,
    robot: u128,
    chains: &[Vec<String>],
) -> Result<(usize, usize), EnvError> {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static REACHED: OnceLock<Mutex<HashMap<(u128, String), usize>>> = OnceLock::new();
    let points = reach_points();
    let key = (robot, format!("{chains:?}"));
    let memo = REACHED.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(&n) = memo.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
        return Ok((n, points.len()));
    }
    let n = reached_points(scene, chains, &points, Reach::Every)?.len();
    memo.lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(key, n);
    Ok((n, points.len()))
}

/// Which places [`reached_points`] tries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Reach {
    /// Every place.
    Every,
    /// The places in order up to the first no hand reaches (the base search's: the far
    /// corners come first, where a pose falls short first).
    UpToFirstMiss,
}

/// The places of `points` that a hand of `scene`'s robot reaches, each with the first hand
/// that does, in order (`reach`: all of them, or up to the first place no hand reaches).
fn reached_points(
    scene: &Scene,
    chains: &[Vec<String>],
    points: &[[f64; 2]],
    reach: Reach,
) -> Result<Vec<([f64; 2], Hand)>, EnvError> {
    let layout = scene.layout();
    let z = layout.table_height + layout.boxes[0].half_size;
    let mut sim = Simulation::new(scene);
    // The other hands wait where an agent would keep them (`HandTargetBox::waiting`): held at
    // the table's edge at its rest, the two-armed test torso's other hand kept the trunk the
    // two chains share from leaning, and the hand reached 2 of the 13 places.
    let table = sim.table_top_box();
    let rest_hands: Vec<[f64; 3]> = layout
        .hands()
        .iter()
        .map(|&h| Ok(HandTargetBox::waiting(sim.hand_position(h)?, &table)))
        .collect::<Result<_, EnvError>>()?;
    let dt = sim.control_dt();
    let mut out = Vec::with_capacity(points.len());
    for &p in points {
        let target = [p[0], p[1], z];
        let mut reached = None;
        for (h, &hand) in layout.hands().iter().enumerate() {
            let mut ik = HandTargetIk::new(scene, Some(chains))?;
            let mut targets = rest_hands.clone();
            targets[h] = target;
            let mut q = imitgym_sim::JointValues::from_slice(&layout.rest);
            for _ in 0..REACH_TICKS {
                q = ik.tick(&q, &targets, dt)?;
            }
            let at = ik.hand_positions(&q)?[h];
            let miss = (0..3)
                .map(|i| (at[i] - target[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            // Reached by the kinematics, and without a link in the table but the other arms'
            // (they are not what reaches, and wait here where an agent need not hold them):
            // the IK does not see the table, the physics does (an arm mounted below the table
            // top would push its elbow into the table's edge and stop there).
            sim.set_joint_positions(&q)?;
            let others: Vec<Hand> = layout
                .hands()
                .iter()
                .copied()
                .filter(|&o| o != hand)
                .collect();
            if miss <= REACH_TOLERANCE && sim.table_contacts_without(&others) == 0 {
                reached = Some(hand);
                break;
            }
        }
        match reached {
            Some(hand) => out.push((p, hand)),
            None if reach == Reach::UpToFirstMiss => break,
            None => {}
        }
    }
    Ok(out)
}
