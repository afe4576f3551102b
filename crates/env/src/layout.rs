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
/// `crates/agents/tests/benchmark.rs`, which checks close-far against the ground truth).
pub const MIDDLE_OFFSET: f64 = 0.06;

/// The region (m) where a relocated reproduction layout places the boxes: the table area
/// around the demonstration slots where at least one hand can push in most directions (a
/// reach map by IK: every direction by both hands for |y| ≤ 0.25 up to x = 0.47, fewer
/// further out), |y| up to 0.32. A first, tighter choice (x 0.27–0.56, |y| ≤ 0.26, 8 cm
/// clearance, 19 cm spacing) found no layout for most seeds.
pub const RELOCATION_X: [f64; 2] = [0.25, 0.62];
/// See [`RELOCATION_X`].
pub const RELOCATION_MAX_Y: f64 = 0.32;
/// Least distance (m) from a relocated box's centre to the line a demonstration's hand swept
/// through: half a box (3.5 cm), half the hand's 7 cm plate and 1 cm, so that a replayed
/// stroke passes beside every box without touching it.
pub const RELOCATION_CLEARANCE: f64 = 0.07;
/// Least distance (m) between a relocated box and the arms' geoms (hands, forearms, upper
/// arms) at any recorded posture of any demonstration (`imitgym_sim::Clearance::sweep`): a
/// replayed demonstration, which tracks the recorded joints within millimetres, passes every
/// box by at least this much.
pub const RELOCATION_ARM_CLEARANCE: f64 = 0.03;
/// Recorded postures (100 Hz) between the ones checked against [`RELOCATION_ARM_CLEARANCE`]:
/// 20 Hz, the hand moving at most about 2.5 cm between them.
pub const RELOCATION_SWEEP_STRIDE: usize = 5;
/// Least distance (m) between two relocated boxes: a push of one (its 10 cm run-up and 14.5 cm
/// travel) must be able to pass the others, as for [`SLOTS`].
pub const RELOCATION_SPACING: f64 = 0.14;
/// Least |y| (m) of a relocated box: as [`MIDDLE_OFFSET`], so that close-far is never a tie.
pub const RELOCATION_MIN_ABS_Y: f64 = 0.04;
/// Draws before a relocated layout gives up (each draw is three uniform positions).
pub const RELOCATION_DRAWS: usize = 20_000;

/// Beyond the paper's X_O + C, how far a stroke is taken to reach (m): the hand plate's
/// thickness and a centimetre.
pub const PAST_STROKE: f64 = 0.02;

/// Least distance (m) between a reserved reproduction box ([`BoxLayout::reserved`]) and the
/// centre of any demonstration slot (the middle slot on either side): a hand's stroke passes
/// through the centre of the box it pushes, so a reserved box nearer than
/// [`RELOCATION_CLEARANCE`] plus the largest layout jitter (6 cm) would leave the box in that
/// slot unpushable in most directions; 12 cm leaves a reserved box beside a slot, clear of the
/// strokes across it (`crates/agents/tests/benchmark.rs` draws the demonstrations around it).
pub const RESERVED_SLOT_DISTANCE: f64 = 0.12;

/// The table areas (x range, y range, m) where the reserved reproduction boxes are drawn
/// ([`BoxLayout::reserved`]): beyond the slots (x 0.55–0.64, |y| ≤ 0.22), where both hands
/// reach a box in most directions, and the far corners beside them (x 0.40–0.52, |y| 0.27–0.34),
/// where the hand on that side does. A map over the table of the 64 pushes the demonstrator
/// plans from the slot centres (8 directions, either hand; `tests/reserved.rs`) found a box
/// here in the way (of the stroke or, within 4 cm, of the arms) of 0 to 32 of them, most
/// under 16, and a box nearer the robot (x ≤ 0.37, |y| ≤ 0.3) in the way of 35 to all 64: the
/// arms pass there to reach every slot. Both hands plan pushes in all eight directions at the
/// far band; the corners are reached by the hand on their side.
pub const RESERVED_REGIONS: [[[f64; 2]; 2]; 3] = [
    [[0.55, 0.64], [-0.22, 0.22]],
    [[0.40, 0.52], [0.27, 0.34]],
    [[0.40, 0.52], [-0.34, -0.27]],
];

/// A swept stroke of a demonstration: the segment from `from` to `to` (planar, m) that the hand
/// and the box it pushed passed through.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stroke {
    /// Where the hand came down (behind the box).
    pub from: [f64; 2],
    /// Where the pushed box's far face ended.
    pub to: [f64; 2],
}

impl Stroke {
    /// The stroke of a push of the box at `at` in `d`: from the run-up point, the paper's
    /// X_O − C, to X_O + C and [`PAST_STROKE`] beyond.
    pub fn of_push(at: [f64; 2], d: crate::direction::Direction) -> Self {
        use crate::demonstrator::HAND_OBJECT_DISTANCE as C;
        let u = d.unit();
        Stroke {
            from: [at[0] - C * u[0], at[1] - C * u[1]],
            to: [
                at[0] + (C + PAST_STROKE) * u[0],
                at[1] + (C + PAST_STROKE) * u[1],
            ],
        }
    }

    /// Whether the stroke keeps [`RELOCATION_CLEARANCE`] from a box centred at `p`.
    pub fn passes(&self, p: [f64; 2]) -> bool {
        point_segment(p, self.from, self.to) >= RELOCATION_CLEARANCE
    }
}

/// Every position the demonstrations' slots can put a box at without jitter: left, right, and
/// the middle slot on either side.
pub fn slot_centres() -> [[f64; 2]; 4] {
    [
        SLOTS[0],
        SLOTS[2],
        [SLOTS[1][0], SLOTS[1][1] + MIDDLE_OFFSET],
        [SLOTS[1][0], SLOTS[1][1] - MIDDLE_OFFSET],
    ]
}

/// Distance from point `p` to the segment `a`–`b` (planar).
pub(crate) fn point_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - s * dx).hypot(p[1] - a[1] - s * dy)
}

/// Where each box stands.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxLayout {
    /// `slot_of[b]`: the slot (0 left, 1 middle, 2 right) of box b (for a relocated layout,
    /// its rank from the left).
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

    /// A new random arrangement, jittered by up to `jitter` m in x and y (at most
    /// [`crate::demonstrator::MAX_LAYOUT_JITTER`]).
    pub fn shuffled(rng: &mut impl Rng, jitter: f64) -> Self {
        let mut slots = [0, 1, 2];
        slots.shuffle(rng);
        let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        Self::arranged(slots, side, Self::draw_jitter(rng, jitter))
    }

    /// Boxes at random positions in the relocation region ([`RELOCATION_X`],
    /// [`RELOCATION_MAX_Y`]) that keep [`RELOCATION_CLEARANCE`] from every stroke of the
    /// demonstrations, [`RELOCATION_SPACING`] from each other and [`RELOCATION_MIN_ABS_Y`]
    /// from the midline, and from which `feasible` (the eight directions' table room, say)
    /// holds: the reproduction layout in which replaying a demonstration strokes past every
    /// box. `None` when [`RELOCATION_DRAWS`] draws find none. `slot_of` orders the boxes from
    /// left (0) to right (2), `middle_side` is the sign of the middle box's y.
    pub fn relocated(
        rng: &mut impl Rng,
        strokes: &[Stroke],
        feasible: impl FnMut(&[[f64; 2]; N_BOXES]) -> bool,
    ) -> Option<Self> {
        Self::drawn(
            rng,
            |rng| {
                [
                    rng.random_range(RELOCATION_X[0]..=RELOCATION_X[1]),
                    rng.random_range(-RELOCATION_MAX_Y..=RELOCATION_MAX_Y),
                ]
            },
            |p| strokes.iter().all(|s| s.passes(p)),
            feasible,
        )
    }

    /// The reproduction layout reserved before the demonstrations are drawn: boxes at random
    /// positions in [`RESERVED_REGIONS`] (uniform over their area), [`RESERVED_SLOT_DISTANCE`]
    /// from every slot centre,
    /// spaced and off the midline as [`BoxLayout::relocated`], and from which `feasible`
    /// holds. The demonstrator keeps its hands' strokes and its arms clear of these boxes
    /// (which are not there while it demonstrates), so that the same layout is clear of every
    /// demonstration afterwards and a copied motion passes every box. `None` when
    /// [`RELOCATION_DRAWS`] draws find none.
    pub fn reserved(
        rng: &mut impl Rng,
        feasible: impl FnMut(&[[f64; 2]; N_BOXES]) -> bool,
    ) -> Option<Self> {
        let slots = slot_centres();
        let area = |r: &[[f64; 2]; 2]| (r[0][1] - r[0][0]) * (r[1][1] - r[1][0]);
        let total: f64 = RESERVED_REGIONS.iter().map(area).sum();
        Self::drawn(
            rng,
            |rng| {
                let mut pick = rng.random_range(0.0..total);
                let mut region = &RESERVED_REGIONS[0];
                for r in &RESERVED_REGIONS {
                    region = r;
                    if pick < area(r) {
                        break;
                    }
                    pick -= area(r);
                }
                [
                    rng.random_range(region[0][0]..=region[0][1]),
                    rng.random_range(region[1][0]..=region[1][1]),
                ]
            },
            |p| {
                slots
                    .iter()
                    .all(|s| (p[0] - s[0]).hypot(p[1] - s[1]) >= RESERVED_SLOT_DISTANCE)
            },
            feasible,
        )
    }

    /// Three positions drawn by `draw` until each is `clear`, off the midline, spaced, and
    /// `feasible` holds of them.
    fn drawn<R: Rng>(
        rng: &mut R,
        mut draw: impl FnMut(&mut R) -> [f64; 2],
        clear: impl Fn([f64; 2]) -> bool,
        mut feasible: impl FnMut(&[[f64; 2]; N_BOXES]) -> bool,
    ) -> Option<Self> {
        let clear = |p: [f64; 2]| p[1].abs() >= RELOCATION_MIN_ABS_Y && clear(p);
        for _ in 0..RELOCATION_DRAWS {
            let positions: [[f64; 2]; N_BOXES] = std::array::from_fn(|_| draw(rng));
            let spaced = (0..N_BOXES).all(|a| {
                (a + 1..N_BOXES).all(|b| {
                    (positions[a][0] - positions[b][0]).hypot(positions[a][1] - positions[b][1])
                        >= RELOCATION_SPACING
                })
            });
            if spaced && positions.iter().all(|p| clear(*p)) && feasible(&positions) {
                return Some(Self::at(positions));
            }
        }
        None
    }

    /// The layout with the boxes at `positions` (`slot_of` by rank from the left).
    fn at(positions: [[f64; 2]; N_BOXES]) -> Self {
        let mut by_y = [0, 1, 2];
        by_y.sort_by(|&a, &b| positions[b][1].total_cmp(&positions[a][1]));
        let mut slot_of = [0; N_BOXES];
        for (slot, &b) in by_y.iter().enumerate() {
            slot_of[b] = slot;
        }
        BoxLayout {
            slot_of,
            middle_side: positions[by_y[1]][1].signum(),
            positions,
        }
    }

    /// The same arrangement, jittered afresh.
    pub fn rejittered(&self, rng: &mut impl Rng, jitter: f64) -> Self {
        Self::arranged(
            self.slot_of,
            self.middle_side,
            Self::draw_jitter(rng, jitter),
        )
    }

    /// Jitters of at most `jitter` (m), itself at most [`crate::demonstrator::MAX_LAYOUT_JITTER`] (what
    /// the demonstrator grows to; an infinite one once panicked in the draw; NaN is none).
    fn draw_jitter(rng: &mut impl Rng, jitter: f64) -> [[f64; 2]; N_BOXES] {
        let jitter = if jitter.is_nan() {
            0.0
        } else {
            jitter.min(crate::demonstrator::MAX_LAYOUT_JITTER)
        };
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
    use rand::SeedableRng;

    /// A jitter beyond the demonstrator's largest is drawn at that largest (an infinite one
    /// panicked in the draw), NaN as none; the ones the tasks use are drawn as given.
    #[test]
    fn jitters_are_bounded() {
        use crate::demonstrator::MAX_LAYOUT_JITTER;
        let offsets = |jitter: f64| {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
            let l = BoxLayout::shuffled(&mut rng, jitter);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
            let plain = BoxLayout::shuffled(&mut rng, 0.0);
            (0..N_BOXES)
                .map(|b| {
                    let (p, q) = (l.positions[b], plain.positions[b]);
                    (p[0] - q[0]).abs().max((p[1] - q[1]).abs())
                })
                .fold(0.0, f64::max)
        };
        assert!(offsets(f64::INFINITY) <= MAX_LAYOUT_JITTER + 1e-12);
        assert_eq!(offsets(f64::NAN), 0.0);
        assert!(offsets(0.015) <= 0.015 + 1e-12);
    }

    #[test]
    fn relocated_boxes_keep_clear_of_the_strokes_and_of_each_other() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        // Strokes through the three demonstration slots, in +x.
        let strokes: Vec<Stroke> = SLOTS
            .iter()
            .map(|s| Stroke {
                from: [s[0] - 0.10, s[1]],
                to: [s[0] + 0.25, s[1]],
            })
            .collect();
        for _ in 0..20 {
            let l = BoxLayout::relocated(&mut rng, &strokes, |_| true).unwrap();
            for (a, p) in l.positions.iter().enumerate() {
                assert!(p[1].abs() >= RELOCATION_MIN_ABS_Y);
                assert!((RELOCATION_X[0]..=RELOCATION_X[1]).contains(&p[0]));
                for s in &strokes {
                    assert!(point_segment(*p, s.from, s.to) >= RELOCATION_CLEARANCE);
                }
                for q in &l.positions[a + 1..] {
                    assert!((p[0] - q[0]).hypot(p[1] - q[1]) >= RELOCATION_SPACING);
                }
            }
        }
        // An impossible requirement is a `None`, not a hang.
        assert!(BoxLayout::relocated(&mut rng, &strokes, |_| false).is_none());
    }
}
