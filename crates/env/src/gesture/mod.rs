//! The `gesture-letters` task (strategy s4, level 4 of the paper): the demonstrator draws one
//! of the stylized capitals A, B, C, D in the air with the right arm (Fig. 5), and the paper's
//! observation is the four joint angles of that arm, shoulder flexion, abduction and humeral
//! rotation and elbow flexion, at 100 Hz (Section 3.2, Fig. 6).
//!
//! - [`letters`]: the four letters as pen paths in a unit square.
//! - [`DrawingPlane`]: where the letters are drawn, in front of the right shoulder.
//! - [`GestureVariation`]: what differs between repetitions (amplitude, speed, time warp,
//!   sensor noise).
//! - [`perform`]: the scripted demonstrator; [`reproduction_plan`]: the nominal letter for an
//!   oracle imitator.
//! - [`score`]: [`gesture_error_percent`], a distance between shapes with amplitude, speed
//!   and pacing free. The paper's N = 7, M = 5 discretisation for the HMMs belongs to the
//!   paper's agent (`imitgym_agents::paper::discretise`).

pub mod letters;
mod perform;
mod plane;
pub mod score;
mod variation;

pub use letters::{Letter, letter_path, letter_strokes};
pub use perform::{
    APPROACH_KNOTS, APPROACH_TIME, BASE_DURATION, GestureDemo, KNOT_SPACING, LETTER_KNOT_TOLERANCE,
    MAX_KNOT_ERROR, MIN_STROKE_KNOTS, SETTLE_TIME, SWIVEL_MAX_TICKS, SWIVEL_POSTURE_WEIGHT,
    SWIVEL_STEP_TOLERANCE, perform, plan_gesture, reproduction_plan,
};
pub use plane::{DrawingPlane, LETTER_HEIGHT, PLANE_DROP, PLANE_FORWARD};
pub use score::{
    ACTIVE_SPEED, Alignment, DTW_BAND, EXTRA_MOTION_ALLOWANCE, GestureTerms, MAX_SEGMENTS,
    MIN_RELATIVE_RANGE, MIN_SEGMENT_SAMPLES, REST_SPEED, SCORE_POINTS, SMOOTHING_HALF_WINDOW,
    TEMPLATE_ALIGNMENT_ROUNDS, active_span, dtw_barycentre, gesture_error_percent,
    gesture_template, gesture_terms, joint_speed, motion_segments, shape, shape_error_percent,
    smooth, warp_onto,
};
pub use variation::{
    AMPLITUDE_SPREAD, GestureVariation, JOINT_NOISE_STD, MAX_AMPLITUDE, MAX_SPEED, MAX_WARP,
    SPEED_SPREAD, WARP_SPREAD, warp_time,
};

/// The four recorded joints, in the paper's order (Section 3.2): shoulder flexion-extension,
/// shoulder abduction-adduction, humeral rotation, elbow flexion. The wrist joints stay where
/// the starting posture has them.
pub const GESTURE_JOINTS: [&str; 4] = ["R_SFE", "R_SAA", "R_HR", "R_EB"];

/// Indices of [`GESTURE_JOINTS`] in the robot's joint order ([`imitgym_sim::JOINT_NAMES`]).
pub const GESTURE_JOINT_INDICES: [usize; 4] = [3, 4, 5, 6];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_indices_match_the_names() {
        for (name, &i) in GESTURE_JOINTS.iter().zip(&GESTURE_JOINT_INDICES) {
            assert_eq!(imitgym_sim::JOINT_NAMES[i], *name);
        }
    }
}
