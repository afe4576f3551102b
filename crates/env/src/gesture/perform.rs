//! The scripted demonstrator of the gesture task: the right arm draws a letter in the air, and
//! the plan an oracle imitator can follow to draw the nominal letter.

use imitgym_ik::{
    DampingTask, IkProblem, IkStatus, JointPositionLimit, Kinematics, PositionTask, PostureTask,
    QpIk, QpIkOptions, VelocityLimit,
};
use imitgym_sim::{
    IK_MAX_JOINT_VELOCITY, JointTrajectory, KNOT_MAX_ITERATIONS, KNOT_TOLERANCE, MjKinematics,
    N_JOINTS, REST_POSTURE, Recorder, Recording, Scene, Simulation, minimum_jerk,
};
use nalgebra::Vector3;
use ndarray::{Array1, Array2};
use rand::Rng;

use super::letters::{Letter, letter_strokes, point_at_length, polyline_length};
use super::plane::DrawingPlane;
use super::variation::{GestureVariation, standard_normal, warp_time};
use super::{GESTURE_JOINT_INDICES, GESTURE_JOINTS};
use crate::EnvError;

/// Duration of one letter at speed 1 (s). About what a person takes to draw a 22 cm capital
/// in the air; it gives hand speeds of 0.2–0.5 m/s, which the tracking controller follows
/// within a few millimetres (`tests/gesture.rs::hand_draws_in_the_plane`). Each stroke gets a
/// share proportional to its length.
pub const BASE_DURATION: f64 = 3.0;

/// Duration of the move from the starting posture to the letter's first point (s), a straight
/// line of the hand with a minimum-jerk profile.
pub const APPROACH_TIME: f64 = 1.0;

/// IK knots on the approach line: as [`imitgym_sim::KNOTS_PER_SEGMENT`] for reaches of this
/// length (about 20 cm).
pub const APPROACH_KNOTS: usize = 8;

/// Rest at the letter's first point before drawing, and at its last point after (s). The pen
/// comes to a clear stop, so that the drawing is a motion segment of its own, separate from
/// the approach, under the score's motion threshold
/// (`tests/gesture.rs::reproduction_plan_scores_low`).
pub const SETTLE_TIME: f64 = 0.3;

/// Mean spacing of the IK knots along a stroke (m at amplitude 1). Knots are spaced evenly in
/// time over each stroke's minimum-jerk profile, so they are closer at the stroke ends; at
/// 1 cm (≤ 1.9 cm at peak speed) the cubic joint-space interpolation between knots keeps the
/// hand on the letter within about a millimetre (`tests/gesture.rs::hand_draws_in_the_plane`).
pub const KNOT_SPACING: f64 = 0.01;

/// Fewest knots on a stroke, however short.
pub const MIN_STROKE_KNOTS: usize = 4;

/// Largest IK residual accepted at a knot of the letter (m): the letter's shape is the
/// invariant, so a knot the arm cannot reach to within 2 mm is a planning failure, not a
/// small error.
pub const MAX_KNOT_ERROR: f64 = 2e-3;

/// One performance of a letter by the demonstrator.
#[derive(Debug, Clone, PartialEq)]
pub struct GestureDemo {
    /// What the recorder saw while the letter was drawn (from the pen at rest on the letter's
    /// first point to [`SETTLE_TIME`] after its last), noise-free, at the paper's rates.
    pub recording: Recording,
    /// Sample times of [`joints`](Self::joints) (s, from 0, at 100 Hz).
    pub time: Array1<f64>,
    /// The four recorded joint angles ([`GESTURE_JOINTS`]) with sensor noise, shape (T, 4):
    /// what the paper's Xsens suit gave (Section 3.2).
    pub joints: Array2<f64>,
    /// The letter drawn.
    pub letter: Letter,
    /// How this performance varied.
    pub variation: GestureVariation,
}

/// Knots of a joint trajectory under construction.
#[derive(Debug, Clone, Default)]
struct Knots {
    times: Vec<f64>,
    knots: Vec<[f64; N_JOINTS]>,
    stops: Vec<bool>,
}

impl Knots {
    fn push(&mut self, t: f64, q: [f64; N_JOINTS], stop: bool) {
        self.times.push(t);
        self.knots.push(q);
        self.stops.push(stop);
    }

    fn end_time(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Appends `other` (whose times start at 0) after this one's end.
    fn append(&mut self, other: &Knots) {
        let t0 = self.end_time();
        let skip = usize::from(!self.times.is_empty());
        for k in skip..other.times.len() {
            self.push(t0 + other.times[k], other.knots[k], other.stops[k]);
        }
    }

    fn trajectory(&self) -> Result<JointTrajectory, EnvError> {
        Ok(JointTrajectory::from_knots(
            self.times.clone(),
            self.knots.clone(),
            &self.stops,
        )?)
    }
}

/// The 4-joint IK of the right arm (wrist joints held where the start posture has them) with
/// a pull toward [`REST_POSTURE`] in the one-dimensional null space of the hand position.
struct ArmIk {
    kin: MjKinematics,
    ik: QpIk,
    base: [f64; N_JOINTS],
}

impl ArmIk {
    fn new(scene: &Scene, base: &[f64; N_JOINTS]) -> Result<Self, EnvError> {
        let mut kin = MjKinematics::new(scene, &GESTURE_JOINTS, &["r_hand"])?;
        kin.set_base_configuration(base)?;
        let rest = kin.chain_q(&REST_POSTURE);
        let dof = rest.len();
        let problem = IkProblem {
            positions: vec![PositionTask::new(0)],
            posture: Some(PostureTask::new(rest)),
            damping: Some(DampingTask::default()),
            joint_limits: Some(JointPositionLimit::default()),
            velocity_limits: Some(VelocityLimit::uniform(dof, IK_MAX_JOINT_VELOCITY)),
            ..Default::default()
        };
        let ik = QpIk::new(&mut kin, problem, QpIkOptions::default())?;
        Ok(ArmIk {
            kin,
            ik,
            base: *base,
        })
    }

    fn hand(&mut self, q: &[f64]) -> Result<Vector3<f64>, EnvError> {
        Ok(self.kin.frame(q, 0)?.position)
    }

    /// Solves for `target` from the chain angles `q`, which it updates; returns the 30 angles.
    fn solve(
        &mut self,
        q: &mut Vec<f64>,
        target: Vector3<f64>,
        what: &dyn Fn() -> String,
    ) -> Result<[f64; N_JOINTS], EnvError> {
        let sol = self.ik.solve_to(
            &mut self.kin,
            &[target],
            q,
            KNOT_TOLERANCE,
            KNOT_MAX_ITERATIONS,
        )?;
        if sol.status != IkStatus::Converged && sol.residual > MAX_KNOT_ERROR {
            return Err(EnvError::Demonstrator {
                what: what(),
                reason: format!(
                    "point {:?} is out of the right arm's reach: IK ended {:?} {:.4} m away",
                    [target.x, target.y, target.z],
                    sol.status,
                    sol.residual
                ),
            });
        }
        *q = sol.q;
        let mut q30 = self.base;
        self.kin.write_chain_q(q, &mut q30);
        Ok(q30)
    }
}

/// The two parts of a planned performance: approach (ending with the settle) and drawing
/// (ending at the letter's last point).
struct PlannedGesture {
    approach: Knots,
    drawing: Knots,
}

fn plan(
    scene: &Scene,
    letter: Letter,
    variation: &GestureVariation,
    start_q: &[f64; N_JOINTS],
) -> Result<PlannedGesture, EnvError> {
    variation.validate()?;
    if let Some(i) = start_q.iter().position(|v| !v.is_finite()) {
        return Err(imitgym_sim::SimError::NonFinite {
            what: "start_q",
            index: i,
            value: start_q[i],
        }
        .into());
    }
    let what = || format!("gesture-letters: letter {letter}");
    let plane = DrawingPlane::for_scene(scene)?;
    let mut arm = ArmIk::new(scene, start_q)?;
    let mut q: Vec<f64> = GESTURE_JOINT_INDICES.iter().map(|&i| start_q[i]).collect();
    let strokes = letter_strokes(letter);
    let world = |uv: [f64; 2]| Vector3::from(plane.to_world(uv, variation.amplitude));

    // Approach: a straight line of the hand to the first point, then a rest there.
    let mut approach = Knots::default();
    approach.push(0.0, *start_q, true);
    let from = arm.hand(&q)?;
    let to = world(strokes[0][0]);
    let mut q30 = *start_q;
    for k in 1..=APPROACH_KNOTS {
        let tau = k as f64 / APPROACH_KNOTS as f64;
        let p = from + (to - from) * minimum_jerk(tau);
        q30 = arm.solve(&mut q, p, &what)?;
        approach.push(tau * APPROACH_TIME, q30, k == APPROACH_KNOTS);
    }
    approach.push(APPROACH_TIME + SETTLE_TIME, q30, true);

    // Drawing: every stroke with a minimum-jerk profile along its length, time shares
    // proportional to length, the whole schedule warped, the pen at rest at stroke ends.
    let lengths: Vec<f64> = strokes.iter().map(|s| polyline_length(s)).collect();
    let total: f64 = lengths.iter().sum();
    let duration = BASE_DURATION / variation.speed;
    let metres = plane.scale * variation.amplitude;
    let mut drawing = Knots::default();
    drawing.push(0.0, q30, true);
    let mut elapsed = 0.0;
    for (stroke, &len) in strokes.iter().zip(&lengths) {
        let share = len / total;
        let n = ((len * metres / KNOT_SPACING).ceil() as usize).max(MIN_STROKE_KNOTS);
        for k in 1..=n {
            let tau = k as f64 / n as f64;
            let p = world(point_at_length(stroke, len * minimum_jerk(tau)));
            let q30 = arm.solve(&mut q, p, &what)?;
            let nominal = elapsed + share * tau;
            drawing.push(duration * warp_time(nominal, variation.warp), q30, k == n);
        }
        elapsed += share;
    }
    Ok(PlannedGesture { approach, drawing })
}

/// The whole performance as one trajectory from `start_q` (30 angles): the approach
/// ([`APPROACH_TIME`]), a rest ([`SETTLE_TIME`]), the letter drawn with `variation` (its
/// `noise_std` is ignored: noise is the sensor's, not the arm's). Joints other than the four
/// of [`GESTURE_JOINTS`] keep their `start_q` values.
///
/// # Errors
/// [`EnvError::Option`] for a variation out of range, [`EnvError::Sim`] for a non-finite
/// `start_q`, [`EnvError::Demonstrator`] if a point of the letter is out of reach.
pub fn plan_gesture(
    scene: &Scene,
    letter: Letter,
    variation: &GestureVariation,
    start_q: &[f64; N_JOINTS],
) -> Result<JointTrajectory, EnvError> {
    let planned = plan(scene, letter, variation, start_q)?;
    let mut all = planned.approach;
    all.append(&planned.drawing);
    all.trajectory()
}

/// The nominal letter (amplitude 1, speed 1, no warp) as a trajectory from `start_q`, for an
/// oracle imitator to follow: [`plan_gesture`] with [`GestureVariation::NOMINAL`]. Following
/// it and holding the last knot reproduces the invariant
/// (`tests/gesture.rs::reproduction_plan_scores_low`).
///
/// # Errors
/// As [`plan_gesture`].
pub fn reproduction_plan(
    scene: &Scene,
    letter: Letter,
    start_q: &[f64; N_JOINTS],
) -> Result<JointTrajectory, EnvError> {
    plan_gesture(scene, letter, &GestureVariation::NOMINAL, start_q)
}

/// The demonstrator draws `letter` once with `variation`, starting from the simulation's
/// current posture (normally [`REST_POSTURE`] just after `reset`): the hand moves to the
/// letter's first point and rests ([`APPROACH_TIME`] + [`SETTLE_TIME`]), then draws the letter
/// while the simulation records, and rests again for [`SETTLE_TIME`]. The four joint angles
/// of the recording get white noise of `variation.noise_std` from `rng` (one normal number
/// per angle and sample, in time order).
///
/// Deterministic: the same simulation state, arguments and `rng` state give bit-identical
/// results.
///
/// # Errors
/// As [`plan_gesture`], and [`EnvError::Demonstrator`] if the physics diverges.
pub fn perform(
    sim: &mut Simulation,
    letter: Letter,
    variation: &GestureVariation,
    rng: &mut impl Rng,
) -> Result<GestureDemo, EnvError> {
    let start_q = sim.joint_positions();
    let scene = sim.scene().clone();
    let planned = plan(&scene, letter, variation, &start_q)?;
    let diverged = |part: &str| EnvError::Demonstrator {
        what: format!("gesture-letters: letter {letter}"),
        reason: format!("the physics diverged during the {part}"),
    };
    if planned.approach.trajectory()?.follow(sim, 0.0)?.diverged.is_some() {
        return Err(diverged("approach"));
    }
    sim.start_recording(Recorder::new());
    let outcome = planned.drawing.trajectory()?.follow(sim, SETTLE_TIME)?;
    let recording = sim.finish_recording();
    let recording = match (outcome.diverged, recording) {
        (None, Some(r)) => r,
        _ => return Err(diverged("drawing")),
    };
    let t = recording.joint_pos.nrows();
    let mut joints = Array2::zeros((t, GESTURE_JOINT_INDICES.len()));
    for (row, mut out) in joints.rows_mut().into_iter().enumerate() {
        for (c, &j) in GESTURE_JOINT_INDICES.iter().enumerate() {
            out[c] = recording.joint_pos[(row, j)] + variation.noise_std * standard_normal(rng);
        }
    }
    Ok(GestureDemo {
        time: recording.joint_time.clone(),
        recording,
        joints,
        letter,
        variation: *variation,
    })
}
