//! Where a pushed box drifts: the demonstrator's starting aim.
//!
//! A hand's push does not carry the box exactly along its stroke: the box turns off to one side
//! by an angle (its *drift*) that depends on the hand, the direction and where the box stands
//! (the right hand pulling a box toward the body sends it about 25° further right). A person
//! who has pushed boxes before aims against it from the first push; the demonstrator does the
//! same with [`DRIFT`], a linear fit of the drift in the box's position, and corrects what is
//! left over with what its own pushes show ([`crate::demonstrator::AIM_GAIN`]). The aims are
//! the demonstrator's knowledge of its own body, not something an imitator observes: the
//! demonstrator used by an agent starts unaimed ([`crate::Demonstrator::set_aim`]).

use imitgym_sim::Hand;

use crate::demonstrator::MAX_AIM;
use crate::direction::Direction;

/// One simulated push, as the drift fit needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushDrift {
    /// The hand that pushed.
    pub hand: Hand,
    /// The direction pushed in.
    pub direction: Direction,
    /// Where the box stood (table plane, m).
    pub at: [f64; 2],
    /// The angle (rad, counter-clockwise) the stroke was turned by.
    pub aim: f64,
    /// The angle (rad, counter-clockwise) of the box's displacement from the direction.
    pub deviation: f64,
}

impl PushDrift {
    /// The drift: the box's displacement from its stroke (rad), `deviation − aim`, taking a
    /// turn of the stroke to turn the box by as much (for the small angles of [`MAX_AIM`]).
    pub fn drift(&self) -> f64 {
        self.deviation - self.aim
    }
}

/// The drift (rad) of a push as `a + b·x + c·y` of the box's position (m), `[a, b, c]` per
/// hand (right, left) and direction (d1..d8). Least squares over 2 167 pushes that moved their
/// box at least 6 cm, of the demonstrator before this table (its aims learnt over a set of
/// demonstrations from zero), seeds 2000–2005, 3000–3006 and 3100–3104 of every manipulation
/// task. The residual is 0.02–0.04 rad for the straight pushes and 0.08–0.23 rad for some
/// diagonal ones, whose boxes turn on a corner (as the comments say); without the table the
/// drift is 0.05–0.36 rad rms. `measure_the_drift_table` in `crates/env/tests/drift.rs`
/// (`cargo test --release -p imitgym-env --test integration drift:: -- --ignored --nocapture`, 3 minutes
/// on 2 quiet cores) fits the pushes of today's demonstrator (aimed by this table) again and
/// prints the refit beside it; it fails if, over all of today's pushes, the table leaves as much drift as
/// there was. On 2026-12-22 (2 729 pushes) it left 0.147 of 0.225 rad rms: 0.02–0.07 rad of
/// 0.11–0.36 on 12 of the 16 hands and directions, but on right d6 and left d4 about what
/// there was (0.27), and on right d2 and left d8 more than without it (0.20 against 0.11,
/// 0.19 against 0.12), where the refit is 0.18–0.20 rad from these rows. The table is not
/// iterated to its fixed point: an update changes every demonstration, and `make test-50`
/// must pass again. On 2026-12-23 the refit of those four rows (0.04–0.19 rad left where the
/// table leaves 0.19–0.26) was tried on box-direction seeds 0–39 and left out: the resets took
/// as long and simulated as many pushes (BENCHMARKS.md).
pub const DRIFT: [[[f64; 3]; 8]; 2] = [
    // The right hand.
    [
        [-0.166, 0.728, 0.155],  // d1 (+x): 208 pushes, residual 0.021 rad
        [0.439, -0.920, -0.291], // d2 (+x+y): 124 pushes, residual 0.160 rad
        [0.131, -0.748, -0.940], // d3 (+y): 106 pushes, residual 0.033 rad
        [-0.557, 0.581, 0.466],  // d4 (-x+y): 179 pushes, residual 0.075 rad
        [-0.038, 0.009, 0.027],  // d5 (-x): 99 pushes, residual 0.030 rad
        [-0.417, 1.603, -0.527], // d6 (-x-y): 133 pushes, residual 0.228 rad
        [0.942, -1.642, 0.374],  // d7 (-y): 136 pushes, residual 0.042 rad
        [0.017, -0.091, 0.018],  // d8 (+x-y): 77 pushes, residual 0.065 rad
    ],
    // The left hand.
    [
        [0.195, -0.804, 0.152],  // d1 (+x): 193 pushes, residual 0.022 rad
        [-0.048, 0.132, -0.008], // d2 (+x+y): 69 pushes, residual 0.079 rad
        [-0.710, 1.156, 0.041],  // d3 (+y): 143 pushes, residual 0.032 rad
        [0.201, -1.106, -0.618], // d4 (-x+y): 325 pushes, residual 0.218 rad
        [0.077, -0.104, 0.017],  // d5 (-x): 98 pushes, residual 0.034 rad
        [0.806, -1.253, 0.289],  // d6 (-x-y): 77 pushes, residual 0.084 rad
        [-0.093, 0.648, -0.970], // d7 (-y): 92 pushes, residual 0.030 rad
        [-0.451, 0.946, -0.216], // d8 (+x-y): 108 pushes, residual 0.163 rad
    ],
];

/// The drift (rad) [`DRIFT`] predicts for `hand` pushing a box at `at` in `d`.
pub fn predicted_drift(hand: Hand, d: Direction, at: [f64; 2]) -> f64 {
    on_plane(&DRIFT[hand.index()][d.index()], at)
}

/// The drift (rad) a plane `[a, b, c]` (a row of [`DRIFT`], or of [`fit_drift`]) gives a box
/// at `at`: `a + b·x + c·y`.
pub fn on_plane(plane: &[f64; 3], at: [f64; 2]) -> f64 {
    plane[0] + plane[1] * at[0] + plane[2] * at[1]
}

/// The aim (rad) against the predicted drift, within ±[`MAX_AIM`].
pub fn starting_aim(hand: Hand, d: Direction, at: [f64; 2]) -> f64 {
    (-predicted_drift(hand, d, at)).clamp(-MAX_AIM, MAX_AIM)
}

/// The least-squares fit `[a, b, c]` of the drift of `pushes` as `a + b·x + c·y`, per hand and
/// direction, with its root-mean-square residual (rad); `None` where fewer than
/// [`MIN_FIT_PUSHES`] pushes were seen or their positions do not determine a plane.
pub fn fit_drift(pushes: &[PushDrift]) -> [[Option<DriftFit>; 8]; 2] {
    let mut out = [[None; 8]; 2];
    for hand in Hand::BOTH {
        for d in Direction::ALL {
            let these: Vec<&PushDrift> = pushes
                .iter()
                .filter(|p| p.hand == hand && p.direction == d)
                .collect();
            if these.len() < MIN_FIT_PUSHES {
                continue;
            }
            let mut ata = nalgebra::Matrix3::<f64>::zeros();
            let mut atb = nalgebra::Vector3::<f64>::zeros();
            for p in &these {
                let row = nalgebra::Vector3::new(1.0, p.at[0], p.at[1]);
                ata += row * row.transpose();
                atb += row * p.drift();
            }
            let Some(coef) = ata.cholesky().map(|c| c.solve(&atb)) else {
                continue;
            };
            let coef = [coef[0], coef[1], coef[2]];
            let sq: f64 = these
                .iter()
                .map(|p| (p.drift() - on_plane(&coef, p.at)).powi(2))
                .sum();
            out[hand.index()][d.index()] = Some((coef, (sq / these.len() as f64).sqrt()));
        }
    }
    out
}

/// A fitted plane of the drift, `[a, b, c]` as in [`DRIFT`], and its root-mean-square
/// residual (rad).
pub type DriftFit = ([f64; 3], f64);

/// Fewest pushes of one hand in one direction that [`fit_drift`] fits a plane to.
pub const MIN_FIT_PUSHES: usize = 8;
