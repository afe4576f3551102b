//! Where the letters are drawn: a vertical plane in front of the right shoulder.

use imitgym_ik::Kinematics;
use imitgym_sim::{MjKinematics, REST_POSTURE, Scene};

use super::GESTURE_JOINTS;
use crate::EnvError;

/// Distance of the drawing plane in front of the right shoulder (m, along +x). With the
/// 0.26 m upper arm and the 0.38 m forearm-and-hand (wrist at rest) the arm reaches 0.63 m;
/// at 0.40 m the elbow stays bent by 1.6–1.8 rad over the whole letter, far from the
/// stretched-arm singularity and from the joint limits, and the hand is over the table, where
/// the robot looks. 0.35 and 0.45 m scored alike while this was chosen
/// (`tests/gesture.rs::hand_draws_the_letter_in_the_plane`).
pub const PLANE_FORWARD: f64 = 0.40;

/// Height of the drawing plane's centre below the right shoulder (m): chest height (z = 1.31 m
/// in the built-in scene, 0.36 m above the table top, so that the largest letter,
/// [`MAX_AMPLITUDE`](super::MAX_AMPLITUDE), stays 23 cm above it). A plane at the shoulder's
/// height brings the top of the letters near the shoulder's flexion limit, and one 0.25 m or
/// more below it near the abduction limit: both made the joint-space shape depend strongly on
/// the amplitude while this was chosen (`tests/gesture.rs::hand_draws_the_letter_in_the_plane`,
/// `smaller_and_faster_letter_scores_low`).
pub const PLANE_DROP: f64 = 0.10;

/// Height of a letter at amplitude 1 (m): the unit square's 2 units of `v`. The paper does not
/// give it; 20 cm is a letter drawn in the air with the forearm. The arm's kinematics is
/// nonlinear, so a letter drawn smaller is not quite the same shape in joint space, the more
/// so the larger the letter: drawn at 80 % amplitude, A scored 3.2 % at 18 cm, 3.5 % at 20 cm
/// and 3.8 % at 22 cm while this was chosen
/// (`tests/gesture.rs::smaller_and_faster_letter_scores_low`).
/// Width uses the same scale, so the letters are at most 15 cm wide.
pub const LETTER_HEIGHT: f64 = 0.20;

/// The robot-side site the plane is placed relative to.
const SHOULDER_SITE: &str = "r_shoulder";

/// The drawing plane in the world: the plane x = `centre[0]`, with the letter's `u` toward
/// the robot's right (−y, as the robot sees its own drawing) and `v` up (+z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawingPlane {
    /// Centre of the letter square (m, world frame).
    pub centre: [f64; 3],
    /// Metres per unit of `u` and `v` at amplitude 1 (half of [`LETTER_HEIGHT`]).
    pub scale: f64,
}

impl DrawingPlane {
    /// The plane for `scene`: [`PLANE_FORWARD`] in front of and [`PLANE_DROP`] below the right
    /// shoulder site with the trunk at [`REST_POSTURE`], at the shoulder's y.
    pub fn for_scene(scene: &Scene) -> Result<Self, EnvError> {
        let mut kin = MjKinematics::new(scene, &GESTURE_JOINTS, &[SHOULDER_SITE])?;
        let q = kin.chain_q(&REST_POSTURE);
        let s = kin.frame(&q, 0)?.position;
        Ok(DrawingPlane {
            centre: [s[0] + PLANE_FORWARD, s[1], s[2] - PLANE_DROP],
            scale: LETTER_HEIGHT / 2.0,
        })
    }

    /// The world point of the letter point `uv` drawn at `amplitude` (scaled about the
    /// centre).
    pub fn to_world(&self, uv: [f64; 2], amplitude: f64) -> [f64; 3] {
        let k = self.scale * amplitude;
        [
            self.centre[0],
            self.centre[1] - k * uv[0],
            self.centre[2] + k * uv[1],
        ]
    }

    /// The letter coordinates of the world point `p` at `amplitude` (its projection on the
    /// plane) and its signed distance in front of the plane (m).
    pub fn to_letter(&self, p: [f64; 3], amplitude: f64) -> ([f64; 2], f64) {
        let k = self.scale * amplitude;
        (
            [(self.centre[1] - p[1]) / k, (p[2] - self.centre[2]) / k],
            p[0] - self.centre[0],
        )
    }
}
