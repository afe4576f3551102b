//! The relocated reproduction layout, the default: the boxes where no demonstration's hand or
//! arm went. Reserved before the demonstrations are drawn (so that the demonstrator keeps clear
//! of it), checked afterwards on what was recorded, and drawn afresh around the recording when
//! it has to be.

use imitgym_sim::{BoxPose, Clearance, Hand, N_BOXES, REST_POSTURE, Scene};
use rand_chacha::ChaCha8Rng;

use crate::EnvError;
use crate::demonstrator::Demonstrator;
use crate::events::is_closer;
use crate::invariant::Invariant;
use crate::layout::BoxLayout;
use crate::observed::{DemonstrationTruth, ObservedDemonstration};

/// Reserved reproduction layouts ([`BoxLayout::reserved`]) drawn for one manipulation episode:
/// demonstrations that find no way around the reserved boxes in
/// [`crate::demonstrator::MAX_LAYOUT_ATTEMPTS`] layouts are drawn again around a new one, and
/// after this many, with nothing reserved (the relocated layout is then drawn around what was
/// recorded, [`BoxLayout::relocated`], and the episode's truth says so:
/// [`crate::GroundTruth::reproduction_layout_redrawn`]). Three: a failed attempt costs up to
/// half a minute (box-direction seed 0, d6, the hardest demonstration: four attempts all
/// failed), and with two, 7 of 50 box-direction episodes fell back, 2 of which then found no
/// relocated layout (`make test-50`, crates/agents/README.md). The count per reset is in
/// [`crate::DemonstratorProfile::reserved_layouts`].
pub const RESERVED_LAYOUT_ATTEMPTS: usize = 3;
/// Sets of demonstrations a manipulation episode may draw before it gives up: the
/// [`RESERVED_LAYOUT_ATTEMPTS`] around reserved layouts, then sets with nothing reserved until
/// one admits a relocated layout ([`BoxLayout::relocated`]). Demonstrations around which no
/// relocated layout can be drawn are drawn again rather than failing the episode: box-direction
/// seed 9794683763323524576 (`make test-50`) fell back past its reserved layouts and its first
/// unreserved set left no relocated layout in [`crate::layout::RELOCATION_DRAWS`] draws.
pub const DEMONSTRATION_ATTEMPTS: usize = RESERVED_LAYOUT_ATTEMPTS + 3;
/// Boxes of a reserved reproduction layout that must have room to be pushed in each of the
/// eight directions ([`Demonstrator::push_is_clear`]): two, so that a reproduction does not
/// hang on one push of one box by the one hand that reaches it (box-direction seed 0, d6: with
/// one box that had room, the oracle's only reachable push went astray). One when no layout
/// allows two (the same seed: its demonstrations leave one far corner free).
pub const RESERVED_ROOM: usize = 2;
/// Least share of the layouts the demonstrations will draw around a reserved layout in which
/// some order of a demonstration's pushes is clear of the other boxes and of the reserved
/// ones, by the hands whose arms keep clear of them (`DemonstrationLayouts::share_reaches`,
/// geometry and the slot-centre plans, no simulation): 0.2. Over box-direction seeds
/// 2000–2023 before this check (`imitgym demonstrate`), 9 resets drew 2–5 sets of
/// demonstrations: 15 reserved layouts around which some demonstration found no way in
/// [`crate::demonstrator::MAX_LAYOUT_ATTEMPTS`] layouts, each costing its whole set (0.6–1 s),
/// had shares (strokes alone) of 0.035–0.145; the 21 around which a set was kept, 0.084–0.559,
/// all at 0.205 or more but two in d5 (see [`RESERVED_CEILING_FRACTION`]). With the check,
/// every one of those 24 seeds drew one set, and 3 of box-direction seeds 0–119 drew two.
/// A layout below the share costs a draw (microseconds); a set thrown away costs the set.
/// `crates/env/tests/reserved.rs` resets four of those seeds (one set each), the crate's unit
/// tests check the counting.
pub const RESERVED_DEMONSTRABLE_SHARE: f64 = 0.2;
/// The share a reserved layout must leave where the demonstrations' layouts themselves allow
/// little: [`RESERVED_DEMONSTRABLE_SHARE`] or this fraction of the share with nothing
/// reserved (the ceiling), whichever is less. 0.9: pushing the three boxes toward the robot
/// (d5) is clear in 0.191 of the layouts (d4 0.40, d6 0.42, the other directions 0.51–0.68;
/// measured by a probe, and the crate's unit tests check that d5's is below 0.2), so no
/// reserved layout reaches 0.2; d5's thrown-away sets (seeds 2007, 2013, 2015) had reserved
/// layouts at 0.18–0.51 of the ceiling, and the best reserved layouts reach the ceiling itself
/// (the reserved boxes in no stroke's way; 0.168–0.176 at the 90th percentile of the
/// candidates). With it, those seeds and 2022 drew one set each.
pub const RESERVED_CEILING_FRACTION: f64 = 0.9;
/// Layouts over which [`RESERVED_DEMONSTRABLE_SHARE`] is measured: 256, drawn as the
/// demonstrations draw theirs (a shuffle of the slots, the jitter of each of the
/// [`crate::demonstrator::MAX_LAYOUT_ATTEMPTS`] attempts in turn): the share's standard error
/// at 0.2 is 0.025. The profile's `layout_checks` (the reserved layout's draw with its checks,
/// and the relocated layout's check) were 0.02–0.18 s a reset over box-direction seeds 0–119.
pub const RESERVED_SHARE_LAYOUTS: usize = 256;
/// Seed of the [`RESERVED_SHARE_LAYOUTS`] layouts: the same for every episode, so that the
/// check draws nothing from the episode's generator and does not move the draws after it.
const RESERVED_SHARE_SEED: u64 = 0x5eed_0f1a_7005;

/// Whether some box at `positions` (resting on the table, centres at height `z`) can be pushed
/// in each of the eight directions with room on the table ([`Demonstrator::push_is_clear`]).
fn room_in_every_direction(positions: &[[f64; 2]; N_BOXES], z: f64) -> bool {
    room_for(positions, z, 1)
}

/// Whether at least `boxes` of the boxes at `positions` can be pushed in each of the eight
/// directions with room on the table.
fn room_for(positions: &[[f64; 2]; N_BOXES], z: f64, boxes: usize) -> bool {
    use crate::direction::Direction;
    let at: [[f64; 3]; N_BOXES] = std::array::from_fn(|b| [positions[b][0], positions[b][1], z]);
    Direction::ALL.iter().all(|&d| {
        (0..N_BOXES)
            .filter(|&b| Demonstrator::push_is_clear(&at, b, d))
            .count()
            >= boxes
    })
}

/// The least distance (m) between the boxes at `positions` and the arms' geoms over `sweep`,
/// capped at `max`.
fn sweep_clearance(
    clearance: &mut Clearance,
    sweep: &imitgym_sim::Sweep,
    positions: &[[f64; 2]; N_BOXES],
    z: f64,
    max: f64,
) -> Result<f64, EnvError> {
    let mut least = max;
    for (b, p) in positions.iter().enumerate() {
        let at = BoxPose {
            pos: [p[0], p[1], z],
            quat: [1.0, 0.0, 0.0, 0.0],
        };
        least = least.min(clearance.sweep_to_box(sweep, b, &at, max)?);
    }
    Ok(least)
}

/// The reproduction layout of a manipulation episode of `invariant`, reserved before its
/// demonstrations are drawn ([`BoxLayout::reserved`]): for each of the eight directions, room
/// to push [`RESERVED_ROOM`] of its boxes that way; the arms at rest
/// [`crate::layout::RELOCATION_ARM_CLEARANCE`] plus [`crate::demonstrator::RESERVED_PLAN_MARGIN`]
/// away; and the demonstrations left possible: from the left and right slots, and from the
/// middle slot on at least one side, some direction that `invariant` allows has a stroke clear
/// of every reserved box. For s21, whose every push goes the invariant's way, that push, as the
/// demonstrator plans it from the slot's centre, must also keep its arms clear, by hands that
/// between them include both hands and both close-far values (nuisances of s21). In at least
/// [`RESERVED_DEMONSTRABLE_SHARE`] of the layouts the demonstrations draw (jittered by
/// `jitter` as they jitter them), some order of a demonstration's pushes is clear
/// ([`DemonstrationLayouts::share_reaches`]). And every reserved box can be pushed some way by
/// the robot's own plan ([`Demonstrator::can_push`]). `None` for a gesture. The
/// demonstrator's planners are reset first: the draw does not depend on what it planned
/// before.
pub(crate) fn reserved_layout(
    rng: &mut ChaCha8Rng,
    invariant: &Invariant,
    scene: &Scene,
    dt: f64,
    jitter: f64,
    demonstrator: &mut Demonstrator,
) -> Result<Option<BoxLayout>, EnvError> {
    use crate::demonstrator::{CLEARANCE_STRIDE, RESERVED_PLAN_MARGIN};
    use crate::direction::Direction;
    use crate::layout::{RELOCATION_ARM_CLEARANCE, Stroke, slot_centres};
    if matches!(invariant, Invariant::Letter(_)) {
        return Ok(None);
    }
    let half = scene.layout().boxes[0].half_size;
    let z = scene.layout().table_height + half;
    let max = RELOCATION_ARM_CLEARANCE + RESERVED_PLAN_MARGIN;
    let mut clearance = Clearance::new(scene);
    let at_rest = clearance.sweep([REST_POSTURE.as_slice()], z + 1.0)?;
    let allowed: Vec<Direction> = match *invariant {
        Invariant::Direction(d) => vec![d],
        _ => Direction::ALL.to_vec(),
    };
    let slots = slot_centres();
    let samples = DemonstrationLayouts::draw(jitter, z);
    // s21: where each hand's arms go when pushing from each slot centre in the one direction.
    let mut arms: Vec<Vec<(Hand, imitgym_sim::Sweep)>> = vec![Vec::new(); slots.len()];
    let shoulders = demonstrator.shoulders();
    // Planned as a fresh demonstrator would: what it did before must not matter.
    demonstrator.forget();
    if let Invariant::Direction(d) = *invariant {
        for (i, s) in slots.iter().enumerate() {
            for hand in Hand::BOTH {
                // Aimed as the demonstrations will aim it.
                if let Some(plan) = demonstrator.plan_demonstrated_push([s[0], s[1], z], d, hand)? {
                    let postures = plan.targets(dt);
                    let sweep = clearance.sweep(
                        postures
                            .iter()
                            .step_by(CLEARANCE_STRIDE)
                            .map(|q| q.as_slice()),
                        z + half + max,
                    )?;
                    arms[i].push((hand, sweep));
                }
            }
        }
    }
    // What the demonstrations' layouts allow with nothing reserved: the share's ceiling.
    let ceiling = samples.share(&Asked {
        invariant,
        reserved: None,
        shoulders: &shoulders,
        hands: &[[true; 2]; 4],
    });
    let needed = RESERVED_DEMONSTRABLE_SHARE.min(RESERVED_CEILING_FRACTION * ceiling);
    let mut check =
        |positions: &[[f64; 2]; N_BOXES], room: usize, share: f64| -> Result<bool, EnvError> {
            if !(room_for(positions, z, room)
                && sweep_clearance(&mut clearance, &at_rest, positions, z, max)? >= max)
            {
                return Ok(false);
            }
            // The hands whose arms keep clear of these boxes when pushing from each slot centre
            // (s21, whose plans are known; any hand otherwise), indexed by `Hand::index`.
            let mut hands = [[true; 2]; 4];
            if matches!(invariant, Invariant::Direction(_)) {
                for (i, planned) in arms.iter().enumerate() {
                    hands[i] = [false; 2];
                    for (hand, sweep) in planned {
                        hands[i][hand.index()] =
                            sweep_clearance(&mut clearance, sweep, positions, z, max)? >= max;
                    }
                }
            }
            // The (hand, closer) pairs with which the box in each slot can still be pushed.
            let mut ways: Vec<Vec<(Hand, bool)>> = vec![Vec::new(); slots.len()];
            for (i, slot) in slots.iter().enumerate() {
                let strokes_clear = allowed.iter().any(|&d| {
                    let stroke = Stroke::of_push(*slot, d);
                    positions.iter().all(|p| stroke.passes(*p))
                });
                if strokes_clear {
                    let at = [slot[0], slot[1], z];
                    ways[i].extend(
                        Hand::BOTH
                            .into_iter()
                            .filter(|h| hands[i][h.index()])
                            .map(|h| (h, is_closer(h, at, &shoulders))),
                    );
                }
            }
            let middle = !ways[2].is_empty() || !ways[3].is_empty();
            let every_slot = !ways[0].is_empty() && !ways[1].is_empty() && middle;
            // s21's hands and close-far must vary over its pushes.
            let all: Vec<(Hand, bool)> = ways.concat();
            let varied = Hand::BOTH.iter().all(|h| all.iter().any(|w| w.0 == *h))
                && [true, false].iter().all(|c| all.iter().any(|w| w.1 == *c));
            if !(every_slot && varied) {
                return Ok(false);
            }
            let reserved = positions.map(|p| [p[0], p[1], z]);
            let asked = Asked {
                invariant,
                reserved: Some(&reserved),
                shoulders: &shoulders,
                hands: &hands,
            };
            let demonstrable = samples.share_reaches(share, &asked);
            Ok(demonstrable && every_box_can_be_pushed(demonstrator, positions, z)?)
        };
    // Two boxes with room in every direction where the regions allow it; one where they do
    // not (s21 in d4 or d6 leaves one far corner free, and only a corner box can go +x).
    // And the demonstrations' layouts left possible where some layout allows it; where none
    // does, without it, as before the share was checked.
    let mut layout = None;
    for (room, share) in [
        (RESERVED_ROOM, needed),
        (1, needed),
        (RESERVED_ROOM, 0.0),
        (1, 0.0),
    ] {
        layout = drawn_checked(
            |feasible| BoxLayout::reserved(rng, feasible),
            |positions| check(positions, room, share),
        )?;
        if layout.is_some() {
            break;
        }
    }
    layout.map(Some).ok_or_else(|| {
        EnvError::demonstrator(format!(
            "no reserved reproduction layout in {} draws",
            crate::layout::RELOCATION_DRAWS
        ))
    })
}

/// A layout drawn by `draw` with a fallible feasibility `check`: the first error ends the
/// checking and is returned instead of a layout.
fn drawn_checked(
    draw: impl FnOnce(&mut dyn FnMut(&[[f64; 2]; N_BOXES]) -> bool) -> Option<BoxLayout>,
    mut check: impl FnMut(&[[f64; 2]; N_BOXES]) -> Result<bool, EnvError>,
) -> Result<Option<BoxLayout>, EnvError> {
    let mut error = None;
    let layout = draw(&mut |positions| {
        error.is_none()
            && check(positions).unwrap_or_else(|e| {
                error = Some(e);
                false
            })
    });
    error.map_or(Ok(layout), Err)
}

/// Whether each box at `positions` can be pushed some way from the rest posture
/// ([`Demonstrator::can_push`]): s11 and s12 ask for a given box (box-sequence seed 0: a
/// reserved far-corner box that only one hand reached, past another box, left the oracle no
/// push at all).
fn every_box_can_be_pushed(
    demonstrator: &mut Demonstrator,
    positions: &[[f64; 2]; N_BOXES],
    z: f64,
) -> Result<bool, EnvError> {
    let boxes: [[f64; 3]; N_BOXES] = std::array::from_fn(|b| [positions[b][0], positions[b][1], z]);
    for b in 0..N_BOXES {
        if !demonstrator.can_push(&boxes, b)? {
            return Ok(false);
        }
    }
    Ok(true)
}

/// The relocated reproduction layout for these demonstrations: clear of every stroke their
/// hands made ([`crate::layout::Stroke::of_push`]) and of the arms at every recorded posture
/// ([`crate::layout::RELOCATION_ARM_CLEARANCE`]), with room on the table to push some box in
/// each of the eight directions. The `reserved` layout, which the demonstrator kept clear of,
/// when it is (checked here on what was recorded, not assumed); otherwise, and `Ok(false)`
/// says so, a fresh draw ([`BoxLayout::relocated`]), `None` if none is found.
pub(crate) fn relocated_layout(
    rng: &mut ChaCha8Rng,
    reserved: Option<&BoxLayout>,
    demos: &[DemonstrationTruth],
    observed: &[ObservedDemonstration],
    scene: &Scene,
    demonstrator: &mut Demonstrator,
) -> Result<(Option<BoxLayout>, bool), EnvError> {
    use crate::layout::{RELOCATION_ARM_CLEARANCE, RELOCATION_SWEEP_STRIDE, Stroke};
    let strokes: Vec<Stroke> = demos
        .iter()
        .flat_map(|d| {
            d.pushes
                .iter()
                .map(|p| Stroke::of_push(d.layout.positions[p.box_index], p.direction))
        })
        .collect();
    let half = scene.layout().boxes[0].half_size;
    let z = scene.layout().table_height + half;
    // Where the demonstrations' arms went near the table top, every
    // `RELOCATION_SWEEP_STRIDE`-th posture recorded: a replayed motion passes there again.
    let mut clearance = Clearance::new(scene);
    let mut postures = Vec::new();
    for d in observed {
        if let ObservedDemonstration::Manipulation { recording, .. } = d {
            for row in recording
                .joint_pos
                .rows()
                .into_iter()
                .step_by(RELOCATION_SWEEP_STRIDE)
            {
                postures.push(row.to_vec());
            }
        }
    }
    let sweep = clearance.sweep(
        postures.iter().map(Vec::as_slice),
        z + half + RELOCATION_ARM_CLEARANCE,
    )?;
    let max = RELOCATION_ARM_CLEARANCE;
    if let Some(r) = reserved {
        let clear_of_strokes = r
            .positions
            .iter()
            .all(|p| strokes.iter().all(|s| s.passes(*p)));
        if clear_of_strokes
            && room_in_every_direction(&r.positions, z)
            && sweep_clearance(&mut clearance, &sweep, &r.positions, z, max)? >= max
        {
            return Ok((Some(r.clone()), true));
        }
    }
    let layout = drawn_checked(
        |feasible| BoxLayout::relocated(rng, &strokes, feasible),
        |positions| {
            Ok(room_in_every_direction(positions, z)
                && sweep_clearance(&mut clearance, &sweep, positions, z, max)? >= max
                && every_box_can_be_pushed(demonstrator, positions, z)?)
        },
    )?;
    Ok((layout, false))
}

/// The [`RESERVED_SHARE_LAYOUTS`] layouts over which a reserved layout's
/// [`RESERVED_DEMONSTRABLE_SHARE`] is measured: the boxes (on the table, centres at height `z`)
/// and the slot centre ([`crate::layout::slot_centres`]) each stands at before jitter.
struct DemonstrationLayouts {
    layouts: Vec<([[f64; 3]; N_BOXES], [usize; N_BOXES])>,
}

impl DemonstrationLayouts {
    /// Drawn as a demonstration draws its layouts ([`BoxLayout::shuffled`], attempt by attempt
    /// [`crate::demonstrator::layout_jitter`] of `jitter`), from [`RESERVED_SHARE_SEED`].
    fn draw(jitter: f64, z: f64) -> Self {
        use crate::demonstrator::{MAX_LAYOUT_ATTEMPTS, layout_jitter};
        use rand::SeedableRng;
        let mut rng = ChaCha8Rng::seed_from_u64(RESERVED_SHARE_SEED);
        let layouts = (0..RESERVED_SHARE_LAYOUTS)
            .map(|k| {
                let attempt = k % MAX_LAYOUT_ATTEMPTS + 1;
                let l = BoxLayout::shuffled(&mut rng, layout_jitter(jitter, attempt));
                let boxes = l.positions.map(|p| [p[0], p[1], z]);
                // slot_centres' order: left, right, middle on the +y side, on the −y side.
                let centre = l.slot_of.map(|s| match s {
                    0 => 0,
                    2 => 1,
                    _ if l.middle_side > 0.0 => 2,
                    _ => 3,
                });
                (boxes, centre)
            })
            .collect();
        DemonstrationLayouts { layouts }
    }

    /// Whether at least `share` of the layouts admit a demonstration as `asked`. Geometry
    /// only, no planning: stops counting as soon as the answer is known.
    fn share_reaches(&self, share: f64, asked: &Asked<'_>) -> bool {
        let needed = (share * self.layouts.len() as f64).ceil() as usize;
        let (mut yes, mut no) = (0, 0);
        for layout in &self.layouts {
            if yes >= needed {
                return true;
            }
            if no > self.layouts.len().saturating_sub(needed) {
                return false;
            }
            if asked.admitted_by(layout) {
                yes += 1;
            } else {
                no += 1;
            }
        }
        yes >= needed
    }

    /// The share of the layouts that admit a demonstration as `asked`.
    fn share(&self, asked: &Asked<'_>) -> f64 {
        let yes = self.layouts.iter().filter(|l| asked.admitted_by(l)).count();
        yes as f64 / self.layouts.len() as f64
    }
}

/// A demonstration of `invariant` ([`demonstrable`]) whose strokes keep clear of the `reserved`
/// boxes, pushed only by the `hands` whose arms keep clear of them from each slot centre
/// (indexed as [`crate::layout::slot_centres`], then [`Hand::index`]).
struct Asked<'a> {
    invariant: &'a Invariant,
    reserved: Option<&'a [[f64; 3]; N_BOXES]>,
    shoulders: &'a [[f64; 3]; 2],
    hands: &'a [[bool; 2]; 4],
}

impl Asked<'_> {
    /// Whether `layout` (its boxes and the slot centre of each) admits it.
    fn admitted_by(&self, (boxes, centre): &([[f64; 3]; N_BOXES], [usize; N_BOXES])) -> bool {
        let clear = |b: usize, d: crate::direction::Direction, h: Hand| {
            let stroke = crate::layout::Stroke::of_push([boxes[b][0], boxes[b][1]], d);
            self.hands[centre[b]][h.index()]
                && self
                    .reserved
                    .is_none_or(|r| r.iter().all(|r| stroke.passes([r[0], r[1]])))
        };
        demonstrable(self.invariant, boxes, self.shoulders, &[], &clear)
    }
}

/// Whether the pushes `done` of a demonstration of `invariant`, the boxes now at `boxes`, can
/// be followed by the rest of its pushes, each one of the demonstrator's candidates
/// ([`crate::demonstrator::candidate_pushes`], with close-far clear) that is clear of the other
/// boxes ([`Demonstrator::push_is_clear`]) and `clear` by the caller's account, each push
/// carrying its box as the demonstrator predicts. The demonstrator's own look-ahead, without
/// the planning.
fn demonstrable(
    invariant: &Invariant,
    boxes: &[[f64; 3]; N_BOXES],
    shoulders: &[[f64; 3]; 2],
    done: &[crate::Push],
    clear: &dyn Fn(usize, crate::direction::Direction, Hand) -> bool,
) -> bool {
    use crate::demonstrator::{
        candidate_pushes, close_far_is_clear, predicted_after, pushes_per_demonstration,
    };
    let k = done.len();
    if k >= pushes_per_demonstration(invariant) {
        return true;
    }
    candidate_pushes(invariant, k, boxes, shoulders, done)
        .into_iter()
        .any(|(b, d, h)| {
            if !(close_far_is_clear(boxes[b], shoulders)
                && Demonstrator::push_is_clear(boxes, b, d)
                && clear(b, d, h))
            {
                return false;
            }
            let push = crate::Push {
                box_index: b,
                direction: d,
                hand: h,
                closer: is_closer(h, boxes[b], shoulders),
            };
            let after = [done, &[push]].concat();
            demonstrable(
                invariant,
                &predicted_after(boxes, b, d),
                shoulders,
                &after,
                clear,
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::direction::Direction;
    use rand::{Rng, SeedableRng};

    fn setup() -> (DemonstrationLayouts, [[f64; 3]; 2], f64) {
        let scene = Scene::builtin().unwrap();
        let shoulders = Demonstrator::new(&scene).unwrap().shoulders();
        let z = scene.layout().table_height + scene.layout().boxes[0].half_size;
        let jitter = crate::task::TaskSpec::load("box-direction")
            .unwrap()
            .layout
            .jitter_m;
        (DemonstrationLayouts::draw(jitter, z), shoulders, z)
    }

    fn ask<'a>(
        invariant: &'a Invariant,
        reserved: Option<&'a [[f64; 3]; N_BOXES]>,
        shoulders: &'a [[f64; 3]; 2],
        hands: &'a [[bool; 2]; 4],
    ) -> Asked<'a> {
        Asked {
            invariant,
            reserved,
            shoulders,
            hands,
        }
    }

    fn invariants() -> Vec<Invariant> {
        let mut all: Vec<Invariant> = Direction::ALL.map(Invariant::Direction).to_vec();
        all.extend([
            Invariant::Box(1),
            Invariant::Sequence([2, 0, 1]),
            Invariant::Hand(Hand::Left),
            Invariant::ClosestHand,
        ]);
        all
    }

    #[test]
    fn the_early_stopping_count_agrees_with_the_whole_count() {
        let (samples, shoulders, z) = setup();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = samples.layouts.len() as f64;
        for invariant in invariants() {
            for _ in 0..3 {
                let r = BoxLayout::reserved(&mut rng, |_| true).unwrap();
                let reserved = r.positions.map(|p| [p[0], p[1], z]);
                let hands: [[bool; 2]; 4] =
                    std::array::from_fn(|_| [rng.random_bool(0.8), rng.random_bool(0.8)]);
                let share = samples.share(&ask(&invariant, Some(&reserved), &shoulders, &hands));
                let ceiling = samples.share(&ask(&invariant, None, &shoulders, &[[true; 2]; 4]));
                // Reserving boxes and barring hands only takes layouts away.
                assert!(share <= ceiling, "{invariant}: {share} > {ceiling}");
                let count = (share * n).round() as usize;
                for t in 0..=40 {
                    let t = t as f64 / 40.0;
                    let needed = (t * n).ceil() as usize;
                    assert_eq!(
                        samples.share_reaches(
                            t,
                            &ask(&invariant, Some(&reserved), &shoulders, &hands)
                        ),
                        count >= needed,
                        "{invariant}: share {share}, threshold {t}"
                    );
                }
            }
        }
    }

    #[test]
    fn reserved_boxes_across_a_slot_s_strokes_leave_no_demonstration() {
        let (samples, shoulders, z) = setup();
        let all = [[true; 2]; 4];
        let d1 = Invariant::Direction(Direction::ALL[0]);
        assert_eq!(Direction::ALL[0].unit(), [1.0, 0.0]);
        assert!(samples.share(&ask(&d1, None, &shoulders, &all)) > 0.5);
        // A row of boxes 12 cm beyond the left slot in +x, 5 cm apart: the left box's
        // stroke in d1 ends within RELOCATION_CLEARANCE of one of them however the slot is
        // jittered (up to MAX_LAYOUT_JITTER).
        let left = crate::layout::SLOTS[0];
        let reserved = [-0.05, 0.0, 0.05].map(|dy| [left[0] + 0.12, left[1] + dy, z]);
        assert_eq!(
            samples.share(&ask(&d1, Some(&reserved), &shoulders, &all)),
            0.0
        );
        // Barring both hands from the left slot does the same.
        let mut hands = all;
        hands[0] = [false, false];
        assert_eq!(samples.share(&ask(&d1, None, &shoulders, &hands)), 0.0);
        // A direction whose strokes pass beside the row (−y) is hindered only where the
        // jitter brings the left box near it.
        let d7 = Invariant::Direction(Direction::ALL[6]);
        let u = Direction::ALL[6].unit();
        assert!(u[0].abs() < 1e-12 && u[1] == -1.0, "{u:?}");
        let hindered = samples.share(&ask(&d7, Some(&reserved), &shoulders, &all));
        let ceiling = samples.share(&ask(&d7, None, &shoulders, &all));
        assert!(
            0.0 < hindered && hindered < ceiling,
            "{hindered} of {ceiling}"
        );
    }

    #[test]
    fn some_directions_allow_less_than_the_share_with_nothing_reserved() {
        // Why RESERVED_CEILING_FRACTION: pushing all three boxes toward the robot (d5) is
        // clear in fewer than RESERVED_DEMONSTRABLE_SHARE of the demonstrations' layouts.
        let (samples, shoulders, _) = setup();
        let all = [[true; 2]; 4];
        let ceilings: Vec<f64> = Direction::ALL
            .iter()
            .map(|&d| samples.share(&ask(&Invariant::Direction(d), None, &shoulders, &all)))
            .collect();
        assert!(ceilings[4] < RESERVED_DEMONSTRABLE_SHARE, "{ceilings:?}");
        assert!(
            ceilings
                .iter()
                .filter(|&&c| c >= RESERVED_DEMONSTRABLE_SHARE / RESERVED_CEILING_FRACTION)
                .count()
                == 7,
            "{ceilings:?}"
        );
    }
}
