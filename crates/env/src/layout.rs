//! Box arrangements on the table: three slots filled by a permutation of the boxes, jittered.

use imitgym_sim::{BoxPose, N_BOXES, Simulation};
use rand::Rng;
use rand::seq::SliceRandom;

use crate::EnvError;

/// The three slots (x, y) on the table (m): left, middle, right. 19 cm and more apart, so a
/// 10 cm push in any direction (plus the 10 cm run-up of the hand) stays clear of the other
/// boxes; all within reach of both hands with the trunk (`crates/sim/tests/reach.rs`).
pub const SLOTS: [[f64; 2]; N_BOXES] = [[0.36, 0.17], [0.48, 0.0], [0.36, -0.17]];

/// Lateral offset of the middle slot (m), its sign drawn with each arrangement: a box exactly
/// on the midline would be as close to one shoulder as to the other, and close-far c(1..2)
/// would be undefined. 6 cm makes the closer shoulder at least 2 cm closer (measured by
/// `tests/demonstrations.rs`, which checks close-far against the ground truth).
pub const MIDDLE_OFFSET: f64 = 0.06;

/// The slots (x, y) of the relocated reproduction layout (m): the demonstration slots' V
/// turned around, its two sides 14 cm further from the robot and 3 cm wider, its middle 18 cm
/// nearer (offset sideways by [`MIDDLE_OFFSET`] like the demonstrations' middle). Every
/// relocated slot is at least 12 cm from every demonstration slot (either side of the middle),
/// so a replayed demonstration strokes through empty table (the plate is about 8 cm wide, a box
/// 7 cm). Pushes in all eight directions stay on the table for at least one slot (the middle
/// one cannot go toward the robot, the sides can), and both hands reach every slot
/// (the crate README gives what was measured on it).
pub const RELOCATED_SLOTS: [[f64; 2]; N_BOXES] = [[0.50, 0.20], [0.30, 0.0], [0.50, -0.20]];

/// Where each box stands.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxLayout {
    /// `slot_of[b]`: the slot (0 left, 1 middle, 2 right) of box b (of [`SLOTS`], or of
    /// [`RELOCATED_SLOTS`] for a relocated layout).
    pub slot_of: [usize; N_BOXES],
    /// +1 or −1: the side of the middle slot's offset.
    pub middle_side: f64,
    /// Planar centre of each box (m), box order.
    pub positions: [[f64; 2]; N_BOXES],
}

impl BoxLayout {
    /// The scene's own arrangement (green left, pink middle, blue right), no jitter.
    pub fn nominal() -> Self {
        Self::arranged([0, 1, 2], 1.0, [[0.0; 2]; N_BOXES])
    }

    fn arranged(slot_of: [usize; N_BOXES], middle_side: f64, jitter: [[f64; 2]; N_BOXES]) -> Self {
        Self::arranged_on(&SLOTS, slot_of, middle_side, jitter)
    }

    fn arranged_on(
        slots: &[[f64; 2]; N_BOXES],
        slot_of: [usize; N_BOXES],
        middle_side: f64,
        jitter: [[f64; 2]; N_BOXES],
    ) -> Self {
        let positions = std::array::from_fn(|b| {
            let s = slots[slot_of[b]];
            let y = if slot_of[b] == 1 {
                s[1] + middle_side * MIDDLE_OFFSET
            } else {
                s[1]
            };
            [s[0] + jitter[b][0], y + jitter[b][1]]
        });
        BoxLayout {
            slot_of,
            middle_side,
            positions,
        }
    }

    /// A new random arrangement, jittered by up to `jitter` m in x and y.
    pub fn shuffled(rng: &mut impl Rng, jitter: f64) -> Self {
        let mut slots = [0, 1, 2];
        slots.shuffle(rng);
        let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        Self::arranged(slots, side, Self::draw_jitter(rng, jitter))
    }

    /// A random arrangement on the [`RELOCATED_SLOTS`], jittered by up to `jitter` m: the
    /// reproduction layout that no demonstration used.
    pub fn relocated(rng: &mut impl Rng, jitter: f64) -> Self {
        let mut slots = [0, 1, 2];
        slots.shuffle(rng);
        let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        Self::arranged_on(
            &RELOCATED_SLOTS,
            slots,
            side,
            Self::draw_jitter(rng, jitter),
        )
    }

    /// The same arrangement, jittered afresh.
    pub fn rejittered(&self, rng: &mut impl Rng, jitter: f64) -> Self {
        Self::arranged(
            self.slot_of,
            self.middle_side,
            Self::draw_jitter(rng, jitter),
        )
    }

    fn draw_jitter(rng: &mut impl Rng, jitter: f64) -> [[f64; 2]; N_BOXES] {
        std::array::from_fn(|_| {
            if jitter > 0.0 {
                [
                    rng.random_range(-jitter..=jitter),
                    rng.random_range(-jitter..=jitter),
                ]
            } else {
                [0.0; 2]
            }
        })
    }

    /// Puts the boxes there, resting on the table, square to the axes, at rest.
    pub fn apply(&self, sim: &mut Simulation) -> Result<(), EnvError> {
        let layout = sim.layout().clone();
        for (b, p) in self.positions.iter().enumerate() {
            let z = layout.table_height + layout.boxes[b].half_size;
            sim.set_box_pose(
                b,
                &BoxPose {
                    pos: [p[0], p[1], z],
                    quat: [1.0, 0.0, 0.0, 0.0],
                },
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every relocated slot, either side of the middle, at least 12 cm from every
    /// demonstration slot, and the relocated slots 19 cm apart, as their doc says.
    #[test]
    fn relocated_slots_are_away_from_the_demonstrations() {
        let sides = |slots: &[[f64; 2]; N_BOXES]| -> Vec<[f64; 2]> {
            let mut v = vec![slots[0], slots[2]];
            for s in [-1.0, 1.0] {
                v.push([slots[1][0], slots[1][1] + s * MIDDLE_OFFSET]);
            }
            v
        };
        let dist = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
        for r in sides(&RELOCATED_SLOTS) {
            for d in sides(&SLOTS) {
                assert!(dist(r, d) >= 0.12, "{r:?} is {} from {d:?}", dist(r, d));
            }
        }
        for (a, &p) in RELOCATED_SLOTS.iter().enumerate() {
            for &q in &RELOCATED_SLOTS[a + 1..] {
                assert!(dist(p, q) >= 0.19);
            }
        }
    }
}
