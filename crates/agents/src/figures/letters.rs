//! The data of the paper's Fig. 6 and Fig. 9: for each letter, the performances of the paper's
//! agent's training session (its [`training_performances`]) and the robot's reproduction from
//! the letter's models, tracked by the torque controller in MuJoCo.
//!
//! Fig. 6 draws one letter's four joint trajectories (the demonstrations thin, normalised in
//! time over their drawing; the N + 1 segmentation points of the reproduction; the
//! reproduction thick). Fig. 9 draws the right hand's Cartesian path in the drawing plane, the
//! demonstrator's thin and the robot's bold, for A–D. The demonstrator's hand is the one the
//! simulator recorded while the letter was drawn (the joint channels the agent learned from
//! carry the suit's sensor noise; the hand path is noise-free).

use imitgym_env::gesture::{
    APPROACH_TIME, DrawingPlane, GESTURE_JOINT_INDICES, GestureDemo, Letter, SETTLE_TIME,
    active_span, gesture_error_percent,
};
use imitgym_env::{AgentError, BoxLayout};
use imitgym_sim::{Hand, REST_POSTURE, Recorder, Recording, Scene, Simulation};
use ndarray::{Array2, ArrayView2};
use serde::Serialize;

use crate::paper::gesture::{
    GestureConfig, GestureModels, drawing_trajectory, encode_performances, letter_label,
    mean_extent, training_performances,
};

/// One trajectory of a letter: the four joints and the right hand over the drawing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trace {
    /// Time normalised over the drawing: 0 at its first motion, 1 at its last.
    pub phase: Vec<f64>,
    /// The four gesture joints (rad) at each sample ([`GESTURE_JOINT_INDICES`]).
    pub joints: Vec<[f64; 4]>,
    /// The right hand in the drawing plane, in letter units ([`DrawingPlane::to_letter`] at
    /// amplitude 1: the letter's nominal height spans −1..1).
    pub hand: Vec<[f64; 2]>,
}

/// One letter of Fig. 6 and Fig. 9.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LetterFigure {
    /// The letter.
    pub letter: Letter,
    /// The training session's performances of it.
    pub demonstrations: Vec<Trace>,
    /// The robot's reproduction from the letter's models (the demonstrations' mean amplitude
    /// and duration), tracked in physics.
    pub reproduction: Trace,
    /// The reproduction's N + 1 segmentation points: phase and the four angles.
    pub points: Vec<(f64, [f64; 4])>,
    /// The env's gesture error (%) of the reproduction's joints against the demonstrations'.
    pub error_percent: f64,
}

/// Fig. 6 and Fig. 9 for A–D: `per_letter` training performances per letter from `seed` (the
/// paper's agent trains on [`TRAINING_PER_LETTER`](crate::paper::TRAINING_PER_LETTER) from
/// [`LETTER_TRAINING_SEED`](crate::paper::LETTER_TRAINING_SEED)), the letter's models trained
/// on them with `config`, and each reproduction tracked from the rest posture.
///
/// # Errors
/// A performance the performer cannot draw, a model that does not train, physics that
/// diverges.
pub fn letter_figures(
    scene: &Scene,
    config: &GestureConfig,
    per_letter: usize,
    seed: u64,
) -> Result<Vec<LetterFigure>, AgentError> {
    let plane = DrawingPlane::for_scene(scene)?;
    let mut sim = Simulation::new(scene);
    let mut out = Vec::new();
    for (letter, performances) in training_performances(scene, per_letter, seed)? {
        let label = letter_label(letter);
        let examples = encode_performances(&label, &performances, config)?;
        let models = GestureModels::train(&label, &examples, config)?;
        let demonstrations = performances
            .iter()
            .map(|g| demonstration_trace(g, &plane))
            .collect::<Result<Vec<_>, _>>()?;
        let (range, duration) = mean_extent(&examples);
        let points = models.reproduce(&range)?;
        let traj = drawing_trajectory(
            &REST_POSTURE,
            points.view(),
            duration,
            APPROACH_TIME,
            SETTLE_TIME,
        )?;
        sim.reset();
        BoxLayout::nominal().apply(&mut sim)?;
        sim.start_recording(Recorder::new());
        let outcome = traj.follow(&mut sim, 0.0)?;
        let recording = match (outcome.diverged, sim.finish_recording()) {
            (None, Some(r)) => r,
            _ => {
                return Err(format!("letter {letter}: the reproduction's physics diverged").into());
            }
        };
        let start = APPROACH_TIME + SETTLE_TIME;
        let joints = gesture_channels(&recording);
        let reproduction = trace(&recording, joints.view(), &plane, |t| {
            (t >= start && t <= start + duration).then(|| (t - start) / duration)
        });
        let demos: Vec<ArrayView2<f64>> = performances.iter().map(|g| g.joints.view()).collect();
        let n = points.nrows().saturating_sub(1).max(1);
        out.push(LetterFigure {
            letter,
            demonstrations,
            reproduction,
            points: points
                .rows()
                .into_iter()
                .enumerate()
                .map(|(k, row)| (k as f64 / n as f64, [row[0], row[1], row[2], row[3]]))
                .collect(),
            error_percent: gesture_error_percent(&demos, joints.view()),
        });
    }
    Ok(out)
}

/// The four gesture channels of a recording, (T, 4).
fn gesture_channels(recording: &Recording) -> Array2<f64> {
    Array2::from_shape_fn((recording.joint_pos.nrows(), 4), |(k, c)| {
        recording.joint_pos[(k, GESTURE_JOINT_INDICES[c])]
    })
}

/// A training performance over its drawing (its noisy joint channels' active span).
fn demonstration_trace(g: &GestureDemo, plane: &DrawingPlane) -> Result<Trace, AgentError> {
    let (a, b) = active_span(g.joints.view())
        .ok_or_else(|| format!("a performance of {} does not move", g.letter))?;
    let (t0, t1) = (g.time[a], g.time[b.saturating_sub(1).max(a)]);
    let span = (t1 - t0).max(f64::EPSILON);
    Ok(trace(&g.recording, g.joints.view(), plane, |t| {
        (t >= t0 && t <= t1).then(|| (t - t0) / span)
    }))
}

/// The samples of `recording` (with `joints` its gesture channels) whose time `phase` maps
/// into the drawing.
fn trace(
    recording: &Recording,
    joints: ArrayView2<f64>,
    plane: &DrawingPlane,
    phase: impl Fn(f64) -> Option<f64>,
) -> Trace {
    let mut out = Trace {
        phase: Vec::new(),
        joints: Vec::new(),
        hand: Vec::new(),
    };
    let hand = Hand::Right.index();
    for (k, &t) in recording.joint_time.iter().enumerate() {
        let Some(p) = phase(t) else { continue };
        out.phase.push(p);
        out.joints.push([
            joints[(k, 0)],
            joints[(k, 1)],
            joints[(k, 2)],
            joints[(k, 3)],
        ]);
        let x = [
            recording.hand_pos[(k, hand, 0)],
            recording.hand_pos[(k, hand, 1)],
            recording.hand_pos[(k, hand, 2)],
        ];
        out.hand.push(plane.to_letter(x, 1.0).0);
    }
    out
}
