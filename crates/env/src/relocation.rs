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
/// between them include both hands and both close-far values (nuisances of s21). And every
/// reserved box can be pushed some way by the robot's own plan ([`Demonstrator::can_push`]).
/// `None` for a gesture. The demonstrator's planners are reset first: the draw does not depend
/// on what it planned before.
pub(crate) fn reserved_layout(
    rng: &mut ChaCha8Rng,
    invariant: &Invariant,
    scene: &Scene,
    dt: f64,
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
    let mut check = |positions: &[[f64; 2]; N_BOXES], room: usize| -> Result<bool, EnvError> {
        if !(room_for(positions, z, room)
            && sweep_clearance(&mut clearance, &at_rest, positions, z, max)? >= max)
        {
            return Ok(false);
        }
        // The (hand, closer) pairs with which the box in each slot can still be pushed.
        let mut ways: Vec<Vec<(Hand, bool)>> = vec![Vec::new(); slots.len()];
        for (i, slot) in slots.iter().enumerate() {
            let strokes_clear = allowed.iter().any(|&d| {
                let stroke = Stroke::of_push(*slot, d);
                positions.iter().all(|p| stroke.passes(*p))
            });
            if !strokes_clear {
                continue;
            }
            let at = [slot[0], slot[1], z];
            if matches!(invariant, Invariant::Direction(_)) {
                for (hand, sweep) in &arms[i] {
                    if sweep_clearance(&mut clearance, sweep, positions, z, max)? >= max {
                        ways[i].push((*hand, is_closer(*hand, at, &shoulders)));
                    }
                }
            } else {
                ways[i].extend(Hand::BOTH.map(|h| (h, is_closer(h, at, &shoulders))));
            }
        }
        let middle = !ways[2].is_empty() || !ways[3].is_empty();
        let every_slot = !ways[0].is_empty() && !ways[1].is_empty() && middle;
        // s21's hands and close-far must vary over its pushes.
        let all: Vec<(Hand, bool)> = ways.concat();
        let varied = Hand::BOTH.iter().all(|h| all.iter().any(|w| w.0 == *h))
            && [true, false].iter().all(|c| all.iter().any(|w| w.1 == *c));
        Ok(every_slot && varied && every_box_can_be_pushed(demonstrator, positions, z)?)
    };
    // Two boxes with room in every direction where the regions allow it; one where they do
    // not (s21 in d4 or d6 leaves one far corner free, and only a corner box can go +x).
    let mut layout = None;
    for room in [RESERVED_ROOM, 1] {
        layout = drawn_checked(
            |feasible| BoxLayout::reserved(rng, feasible),
            |positions| check(positions, room),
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
