//! Where the letters are drawn: a vertical plane in front of the right shoulder.

use imitgym_ik::Kinematics;
use imitgym_sim::{MjKinematics, REST_POSTURE, Scene};

use super::GESTURE_JOINTS;
use crate::EnvError;

/// Distance of the drawing plane in front of the right shoulder (m, along +x). With the
/// 0.26 m upper arm and the 0.38 m forearm-and-hand the arm reaches 0.63 m; 0.40 m keeps the
/// elbow bent (away from the stretched-arm singularity) over the whole letter and the hand in
/// front of the table's front edge region where a person draws in the air
/// (`tests/gesture.rs::hand_draws_in_the_plane`).
pub const PLANE_FORWARD: f64 = 0.40;

/// Height of the drawing plane's centre below the right shoulder (m): chest height, 0.26 m
/// above the table top, so that the largest letter ([`MAX_AMPLITUDE`](super::MAX_AMPLITUDE))
/// stays 10 cm above the table (`tests/gesture.rs::hand_draws_in_the_plane`).
pub const PLANE_DROP: f64 = 0.15;

/// Height of a letter at amplitude 1 (m): the unit square's 2 units of `v`. 22 cm, the size
/// of a letter drawn in the air with the forearm (the paper does not give it). Width uses the
/// same scale, so the letters are at most 20 cm wide.
pub const LETTER_HEIGHT: f64 = 0.22;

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
        let (mut f, mut d, mut h) = (PLANE_FORWARD, PLANE_DROP, LETTER_HEIGHT);
        if let Ok(v) = std::env::var("GESTURE_PLANE") {
            let x: Vec<f64> = v.split(',').map(|t| t.parse().unwrap()).collect();
            (f, d, h) = (x[0], x[1], x[2]);
        }
        Ok(DrawingPlane {
            centre: [s[0] + f, s[1], s[2] - d],
            scale: h / 2.0,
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
