//! The scripted demonstrator of the gesture task: the right arm draws a letter in the air, and
//! the plan an oracle imitator can follow to draw the nominal letter.

use imitgym_ik::{
    DampingTask, IkProblem, IkStatus, JointPositionLimit, Kinematics, PositionTask, PostureTask,
    QpIk, QpIkOptions, StepStatus, VelocityLimit,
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

/// Duration of one letter at speed 1 (s), shared among its strokes in proportion to their
/// lengths. About what a person takes to draw a 20 cm capital in the air: the pen moves 0.40
/// (C) to 0.76 m (B) at up to 0.5 m/s (0.62 m/s for the fastest, largest repetition), which
/// the tracking controller follows within a millimetre
/// (`tests/gesture.rs::hand_draws_the_letter_in_the_plane`).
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
/// hand on the letter within about a millimetre
/// (`tests/gesture.rs::hand_draws_the_letter_in_the_plane`).
pub const KNOT_SPACING: f64 = 0.01;

/// Fewest knots on a stroke, however short.
pub const MIN_STROKE_KNOTS: usize = 4;

/// Largest IK residual accepted at a knot of the letter (m): the letter's shape is the
/// invariant, so a knot the arm cannot reach to within 2 mm is a planning failure, not a
/// small error.
pub const MAX_KNOT_ERROR: f64 = 2e-3;

/// IK tolerance at the letter's knots (m), 0.1 mm: five times tighter than the reach
/// primitive's [`imitgym_sim::KNOT_TOLERANCE`]: where the solver stops inside its tolerance
/// jitters from knot to knot, and the letter's shape is the invariant.
pub const LETTER_KNOT_TOLERANCE: f64 = 1e-4;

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

/// Weight of the rest-posture pull in the first phase of a letter knot's IK (see
/// [`plan_gesture`]): 0.03, so that the posture term (0.03² = 9e-4 on the Hessian's diagonal)
/// outweighs the damping (1e-4) ninefold and the arm's one redundant direction, the elbow's
/// swivel about the shoulder–hand line, settles at the posture optimum within a few ticks.
/// Its price, a pull of the hand off the target (the second phase then moves the joints by
/// up to 5 mrad), is removed by the second phase. Much larger weights make that correction,
/// which follows the iterations' path, large enough to bring the path dependence back (at 0.1
/// a letter drawn at 80 % amplitude scored 6 % instead of 4 % while this was chosen);
/// `tests/gesture.rs::smaller_and_faster_letter_scores_low` measures the outcome.
pub const SWIVEL_POSTURE_WEIGHT: f64 = 0.03;

/// Step size (rad, largest joint) below which the first phase has settled. The phase contracts
/// the remaining error about tenfold a tick, so what is left after it is ~1e-8 rad, whatever
/// the seed (`letter_knots_do_not_depend_on_the_seed` below).
pub const SWIVEL_STEP_TOLERANCE: f64 = 1e-7;

/// Tick budget of the first phase: it takes 5–7 ticks from the previous knot and 13 from the
/// rest posture; 200 only bounds the work if it does not settle (the second phase still
/// reaches the target then).
pub const SWIVEL_MAX_TICKS: usize = 200;

/// The 4-joint IK of the right arm (wrist joints held where the start posture has them).
struct ArmIk {
    kin: MjKinematics,
    /// The reach problem of [`imitgym_sim::ReachPlanner`]: hand position, a faint pull toward
    /// [`REST_POSTURE`], damping, joint position and velocity limits.
    ik: QpIk,
    /// The same with the posture pull at [`SWIVEL_POSTURE_WEIGHT`].
    swivel: QpIk,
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
            posture: Some(PostureTask::new(rest.clone())),
            damping: Some(DampingTask::default()),
            joint_limits: Some(JointPositionLimit::default()),
            velocity_limits: Some(VelocityLimit::uniform(dof, IK_MAX_JOINT_VELOCITY)),
            ..Default::default()
        };
        let mut strong = PostureTask::new(rest);
        strong.weights.fill(SWIVEL_POSTURE_WEIGHT);
        let swivel_problem = IkProblem {
            posture: Some(strong),
            ..problem.clone()
        };
        let ik = QpIk::new(&mut kin, problem, QpIkOptions::default())?;
        let swivel = QpIk::new(&mut kin, swivel_problem, QpIkOptions::default())?;
        Ok(ArmIk {
            kin,
            ik,
            swivel,
            base: *base,
        })
    }

    fn hand(&mut self, q: &[f64]) -> Result<Vector3<f64>, EnvError> {
        Ok(self.kin.frame(q, 0)?.position)
    }

    fn to_q30(&self, q: &[f64]) -> [f64; N_JOINTS] {
        let mut q30 = self.base;
        self.kin.write_chain_q(q, &mut q30);
        q30
    }

    /// Moves the chain angles `q` to reach `target` to `tolerance` (m) with the reach problem
    /// (the redundancy follows the path of the iterations).
    fn reach(
        &mut self,
        q: &mut Vec<f64>,
        target: Vector3<f64>,
        tolerance: f64,
        what: &dyn Fn() -> String,
    ) -> Result<(), EnvError> {
        let sol = self
            .ik
            .solve_to(&mut self.kin, &[target], q, tolerance, KNOT_MAX_ITERATIONS)?;
        if sol.status != IkStatus::Converged && sol.residual > MAX_KNOT_ERROR {
            return Err(out_of_reach(
                what,
                target,
                &format!("{:?}", sol.status),
                sol.residual,
            ));
        }
        *q = sol.q;
        Ok(())
    }

    /// A letter knot: the arm posture for `target` as a function of `target` alone, whatever
    /// the seed `q` (updated in place): first the swivel phase settles the redundancy at the
    /// rest-posture-weighted optimum, then the reach problem removes the posture's pull on the
    /// hand to [`LETTER_KNOT_TOLERANCE`].
    fn letter_knot(
        &mut self,
        q: &mut Vec<f64>,
        target: Vector3<f64>,
        what: &dyn Fn() -> String,
    ) -> Result<[f64; N_JOINTS], EnvError> {
        let dt = QpIkOptions::default().solve_dt;
        for _ in 0..SWIVEL_MAX_TICKS {
            let step = self.swivel.step(&mut self.kin, q, &[target], dt)?;
            if step.status != StepStatus::Solved {
                let residual = step.residual;
                return Err(out_of_reach(
                    what,
                    target,
                    &format!("{:?}", step.status),
                    residual,
                ));
            }
            for (qi, dqi) in q.iter_mut().zip(&step.dq) {
                *qi += dqi;
            }
            if step.dq.iter().all(|d| d.abs() < SWIVEL_STEP_TOLERANCE) {
                break;
            }
        }
        self.reach(q, target, LETTER_KNOT_TOLERANCE, what)?;
        Ok(self.to_q30(q))
    }
}

fn out_of_reach(
    what: &dyn Fn() -> String,
    target: Vector3<f64>,
    status: &str,
    residual: f64,
) -> EnvError {
    EnvError::demonstrator(format!(
        "{}: point {:?} is out of the right arm's reach: IK ended {status} {residual:.4} m away",
        what(),
        [target.x, target.y, target.z],
    ))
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

    // The letter's knots are a function of the hand position only (see `ArmIk::letter_knot`).
    let from = arm.hand(&q)?;
    let mut knot_q = q.clone();
    let first = arm.letter_knot(&mut knot_q, world(strokes[0][0]), &what)?;

    // Approach: a straight line of the hand to the first point, then a rest there.
    let mut approach = Knots::default();
    approach.push(0.0, *start_q, true);
    let to = world(strokes[0][0]);
    for k in 1..APPROACH_KNOTS {
        let tau = k as f64 / APPROACH_KNOTS as f64;
        let p = from + (to - from) * minimum_jerk(tau);
        arm.reach(&mut q, p, KNOT_TOLERANCE, &what)?;
        approach.push(tau * APPROACH_TIME, arm.to_q30(&q), false);
    }
    approach.push(APPROACH_TIME, first, true);
    approach.push(APPROACH_TIME + SETTLE_TIME, first, true);

    // Drawing: every stroke with a minimum-jerk profile along its length, time shares
    // proportional to length, the whole schedule warped, the pen at rest at stroke ends.
    let lengths: Vec<f64> = strokes.iter().map(|s| polyline_length(s)).collect();
    let total: f64 = lengths.iter().sum();
    let duration = BASE_DURATION / variation.speed;
    let metres = plane.scale * variation.amplitude;
    let mut drawing = Knots::default();
    drawing.push(0.0, first, true);
    let mut elapsed = 0.0;
    for (stroke, &len) in strokes.iter().zip(&lengths) {
        let share = len / total;
        let n = ((len * metres / KNOT_SPACING).ceil() as usize).max(MIN_STROKE_KNOTS);
        for k in 1..=n {
            let tau = k as f64 / n as f64;
            let p = world(point_at_length(stroke, len * minimum_jerk(tau)));
            let q30 = arm.letter_knot(&mut knot_q, p, &what)?;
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
/// The letter is drawn on the [`DrawingPlane`] scaled by `variation.amplitude` about its
/// centre. Each stroke is timed with a minimum-jerk profile along its length over its share of
/// [`BASE_DURATION`]` / speed`, the whole schedule warped by [`warp_time`], the pen at rest at
/// every stroke end; knots are placed about every [`KNOT_SPACING`] and solved by the 4-joint
/// QP IK (Clarabel) in two phases: a strong pull toward [`REST_POSTURE`]
/// ([`SWIVEL_POSTURE_WEIGHT`]) settles the elbow's swivel, then the reach problem of the sim
/// crate (the faint pull) takes the hand onto the point to [`LETTER_KNOT_TOLERANCE`]. The
/// arm's posture on the letter is thus a function of the hand's position alone: solved from
/// the previous knot with the faint pull only, the swivel drifts along the path by an amount
/// that grows with the letter's size, and the joint-space shape would depend on the amplitude
/// (knots jumped by 0.1 rad when solved from a fixed seed instead).
///
/// [`warp_time`]: super::warp_time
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
    let start_q = crate::demonstrator::db_posture(sim)?;
    let scene = sim.scene().clone();
    let planned = plan(&scene, letter, variation, &start_q)?;
    let diverged = |part: &str| {
        EnvError::demonstrator(format!(
            "gesture-letters: letter {letter}: the physics diverged during the {part}"
        ))
    };
    if planned
        .approach
        .trajectory()?
        .follow(sim, 0.0)?
        .diverged
        .is_some()
    {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn letter_knots_do_not_depend_on_the_seed() {
        let scene = Scene::builtin().unwrap();
        let mut arm = ArmIk::new(&scene, &REST_POSTURE).unwrap();
        let plane = DrawingPlane::for_scene(&scene).unwrap();
        let what = || "test".to_string();
        let rest: Vec<f64> = GESTURE_JOINT_INDICES
            .iter()
            .map(|&i| REST_POSTURE[i])
            .collect();
        for uv in [[0.0, 0.0], [0.6, -0.8], [-0.7, 0.9]] {
            let target = Vector3::from(plane.to_world(uv, 1.0));
            let mut from_rest = rest.clone();
            let a = arm.letter_knot(&mut from_rest, target, &what).unwrap();
            let mut from_elsewhere: Vec<f64> = rest.iter().map(|v| v + 0.1).collect();
            let b = arm.letter_knot(&mut from_elsewhere, target, &what).unwrap();
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() < 1e-5, "{uv:?}: {a:?} vs {b:?}");
            }
            let hand = arm.hand(&from_rest).unwrap();
            assert!((hand - target).norm() <= LETTER_KNOT_TOLERANCE);
        }
    }
}
