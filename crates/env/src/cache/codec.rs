//! The binary form of one episode's demonstrations in the on-disk cache: little-endian,
//! length-prefixed, every `f64` as its bits (so that a decoded entry is bit-identical to the
//! one encoded). Every struct is destructured without `..`, so that a field added to one of
//! them fails to compile here until the codec (and [`CACHE_FORMAT`](super::CACHE_FORMAT))
//! follows.

use imitgym_sim::{BOX_RATE_HZ, Hand, JOINT_RATE_HZ, N_BOXES, Recording, derivatives};
use ndarray::{Array, Array1, Array2, Array3, Dimension, IxDyn};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rayon::prelude::*;

use crate::demonstrator::Push;
use crate::direction::Direction;
use crate::env::Demonstrated;
use crate::events::Event;
use crate::gesture::{GestureVariation, Letter};
use crate::invariant::Invariant;
use crate::layout::BoxLayout;
use crate::observed::{DemonstrationTruth, GestureTruth, ObservedDemonstration};

/// Why bytes do not decode.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct DecodeError(pub(crate) String);

type Result<T> = std::result::Result<T, DecodeError>;

/// Positions with their velocities and accelerations.
type Motion<D> = (Array<f64, D>, Array<f64, D>, Array<f64, D>);

/// Whether two arrays hold the same bits (NaNs included).
fn same_bits<D: Dimension>(a: &Array<f64, D>, b: &Array<f64, D>) -> bool {
    a.shape() == b.shape() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Appends values to a buffer.
#[derive(Debug, Default)]
pub(crate) struct Enc(pub(crate) Vec<u8>);

impl Enc {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn len(&mut self, v: usize) {
        self.u64(v as u64);
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn bool(&mut self, v: bool) {
        self.u8(u8::from(v));
    }
    /// A count, then each item as its length in bytes and its bytes ([`Dec::items`] decodes
    /// them at once).
    fn items<T>(&mut self, items: &[T], put: fn(&mut Enc, &T)) {
        self.len(items.len());
        for t in items {
            // The item's length, written over once its bytes are in.
            let at = self.0.len();
            self.len(0);
            put(self, t);
            let len = (self.0.len() - at - 8) as u64;
            self.0[at..at + 8].copy_from_slice(&len.to_le_bytes());
        }
    }
    fn f64s<'a>(&mut self, shape: &[usize], values: impl Iterator<Item = &'a f64>) {
        self.len(shape.len());
        for &d in shape {
            self.len(d);
        }
        for &v in values {
            self.0.extend_from_slice(&v.to_bits().to_le_bytes());
        }
    }
    fn a1(&mut self, a: &Array1<f64>) {
        self.f64s(a.shape(), a.iter());
    }
    fn a2(&mut self, a: &Array2<f64>) {
        self.f64s(a.shape(), a.iter());
    }
    /// Positions, then their velocities and accelerations: as the dt they derive from
    /// (tag 1) when [`derivatives`] of the positions gives them bit for bit, as they are
    /// (tag 0) otherwise.
    fn motion<D: Dimension>(
        &mut self,
        pos: &Array<f64, D>,
        vel: &Array<f64, D>,
        acc: &Array<f64, D>,
        dt: f64,
    ) {
        self.f64s(pos.shape(), pos.iter());
        let (v, a) = derivatives(pos, dt);
        if same_bits(&v, vel) && same_bits(&a, acc) {
            self.u8(1);
            self.f64(dt);
        } else {
            self.u8(0);
            self.f64s(vel.shape(), vel.iter());
            self.f64s(acc.shape(), acc.iter());
        }
    }
    fn b3(&mut self, a: &Array3<bool>) {
        self.len(3);
        for &d in a.shape() {
            self.len(d);
        }
        for &v in a {
            self.bool(v);
        }
    }
}

/// Reads values back, failing on anything short or out of range.
pub(crate) struct Dec<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Dec<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Dec { buf, pos: 0 }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.buf.len())
            .ok_or_else(|| DecodeError(format!("truncated at byte {}", self.pos)))?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }
    fn u64(&mut self) -> Result<u64> {
        let b = self.take(8)?;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    /// A length or index, bounded by what the rest of the buffer could hold.
    fn len(&mut self) -> Result<usize> {
        let v = self.u64()?;
        usize::try_from(v)
            .ok()
            .filter(|&v| v <= self.buf.len())
            .ok_or_else(|| DecodeError(format!("length {v} at byte {}", self.pos)))
    }
    fn index(&mut self, bound: usize, what: &str) -> Result<usize> {
        let v = self.len()?;
        if v < bound {
            Ok(v)
        } else {
            Err(DecodeError(format!("{what} {v} out of range")))
        }
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn bool(&mut self) -> Result<bool> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(DecodeError(format!("bool {v}"))),
        }
    }
    /// What [`Enc::items`] wrote, each item decoded by `get` from its own bytes (which it
    /// must use up), on rayon's threads: a demonstration's arrays are most of an entry, and
    /// the fresh pages they fill most of a read's time (the performance issue's item 2).
    fn items<T: Send>(&mut self, what: &str, get: fn(&mut Dec<'_>) -> Result<T>) -> Result<Vec<T>> {
        let n = self.len()?;
        let slices = (0..n)
            .map(|_| {
                let len = self.len()?;
                self.take(len)
            })
            .collect::<Result<Vec<_>>>()?;
        slices
            .into_par_iter()
            .enumerate()
            .map(|(k, bytes)| {
                let mut d = Dec::new(bytes);
                get(&mut d)
                    .and_then(|t| d.finish().map(|()| t))
                    .map_err(|e| DecodeError(format!("{what} {k}: {}", e.0)))
            })
            .collect()
    }
    fn shape(&mut self, rank: usize) -> Result<Vec<usize>> {
        let r = self.len()?;
        if r != rank {
            return Err(DecodeError(format!("an array of rank {r}, not {rank}")));
        }
        let shape = (0..rank).map(|_| self.len()).collect::<Result<Vec<_>>>()?;
        // Never allocate more elements than the rest of the buffer could hold.
        shape
            .iter()
            .try_fold(1usize, |a, &d| a.checked_mul(d))
            .filter(|&n| n <= self.buf.len() - self.pos)
            .ok_or_else(|| DecodeError(format!("array shape {shape:?}")))?;
        Ok(shape)
    }
    fn values(&mut self, shape: &[usize]) -> Result<Vec<f64>> {
        let n: usize = shape.iter().product();
        let bytes = self.take(n.checked_mul(8).ok_or_else(|| DecodeError("size".into()))?)?;
        Ok(bytes
            .chunks_exact(8)
            .map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().expect("8 bytes"))))
            .collect())
    }
    fn a1(&mut self) -> Result<Array1<f64>> {
        self.array()
    }
    fn a2(&mut self) -> Result<Array2<f64>> {
        self.array()
    }
    /// What [`Enc::motion`] wrote: positions, velocities, accelerations.
    fn motion<D: Dimension>(&mut self) -> Result<Motion<D>> {
        let pos = self.array::<D>()?;
        match self.u8()? {
            1 => {
                let dt = self.f64()?;
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(DecodeError(format!("time step {dt}")));
                }
                let (vel, acc) = derivatives(&pos, dt);
                Ok((pos, vel, acc))
            }
            0 => {
                let vel = self.array::<D>()?;
                let acc = self.array::<D>()?;
                if vel.shape() != pos.shape() || acc.shape() != pos.shape() {
                    return Err(DecodeError("derivatives of another shape".into()));
                }
                Ok((pos, vel, acc))
            }
            t => Err(DecodeError(format!("derivative tag {t}"))),
        }
    }
    fn array<D: Dimension>(&mut self) -> Result<Array<f64, D>> {
        let rank = D::NDIM.ok_or_else(|| DecodeError("an array of no fixed rank".into()))?;
        let s = self.shape(rank)?;
        let v = self.values(&s)?;
        Array::from_shape_vec(IxDyn(&s), v)
            .map_err(|e| DecodeError(e.to_string()))?
            .into_dimensionality::<D>()
            .map_err(|e| DecodeError(e.to_string()))
    }
    fn b3(&mut self) -> Result<Array3<bool>> {
        let s = self.shape(3)?;
        let n: usize = s.iter().product();
        let bytes = self.take(n)?;
        if let Some(v) = bytes.iter().find(|&&b| b > 1) {
            return Err(DecodeError(format!("bool {v}")));
        }
        let v = bytes.iter().map(|&b| b == 1).collect();
        Array3::from_shape_vec((s[0], s[1], s[2]), v).map_err(|e| DecodeError(e.to_string()))
    }
    pub(crate) fn finish(&self) -> Result<()> {
        if self.pos == self.buf.len() {
            Ok(())
        } else {
            Err(DecodeError(format!(
                "{} bytes left over",
                self.buf.len() - self.pos
            )))
        }
    }
}

fn put_hand(e: &mut Enc, h: Hand) {
    e.len(h.index());
}
fn get_hand(d: &mut Dec<'_>) -> Result<Hand> {
    Ok(Hand::BOTH[d.index(2, "hand")?])
}
fn put_direction(e: &mut Enc, v: Direction) {
    e.len(v.index());
}
fn get_direction(d: &mut Dec<'_>) -> Result<Direction> {
    Ok(Direction::ALL[d.index(8, "direction")?])
}
fn put_letter(e: &mut Enc, l: Letter) {
    e.len(l.index());
}
fn get_letter(d: &mut Dec<'_>) -> Result<Letter> {
    let i = d.index(Letter::ALL.len(), "letter")?;
    Letter::from_index(i).ok_or_else(|| DecodeError(format!("letter {i}")))
}
fn put_boxes(e: &mut Enc, b: &[usize; N_BOXES]) {
    for &v in b {
        e.len(v);
    }
}
fn get_boxes(d: &mut Dec<'_>) -> Result<[usize; N_BOXES]> {
    let mut out = [0; N_BOXES];
    for v in &mut out {
        *v = d.index(N_BOXES, "box")?;
    }
    Ok(out)
}

fn put_invariant(e: &mut Enc, inv: &Invariant) {
    match *inv {
        Invariant::Box(b) => {
            e.u8(0);
            e.len(b);
        }
        Invariant::Sequence(s) => {
            e.u8(1);
            put_boxes(e, &s);
        }
        Invariant::Direction(v) => {
            e.u8(2);
            put_direction(e, v);
        }
        Invariant::Hand(h) => {
            e.u8(3);
            put_hand(e, h);
        }
        Invariant::ClosestHand => e.u8(4),
        Invariant::Letter(l) => {
            e.u8(5);
            put_letter(e, l);
        }
    }
}
fn get_invariant(d: &mut Dec<'_>) -> Result<Invariant> {
    Ok(match d.u8()? {
        0 => Invariant::Box(d.index(N_BOXES, "box")?),
        1 => Invariant::Sequence(get_boxes(d)?),
        2 => Invariant::Direction(get_direction(d)?),
        3 => Invariant::Hand(get_hand(d)?),
        4 => Invariant::ClosestHand,
        5 => Invariant::Letter(get_letter(d)?),
        t => return Err(DecodeError(format!("invariant tag {t}"))),
    })
}

fn put_recording(e: &mut Enc, r: &Recording) {
    let Recording {
        box_time,
        box_pos,
        box_vel,
        box_acc,
        joint_time,
        joint_pos,
        joint_vel,
        joint_acc,
        hand_pos,
        hand_vel,
        hand_acc,
        contacts,
    } = r;
    e.a1(box_time);
    e.motion(box_pos, box_vel, box_acc, 1.0 / BOX_RATE_HZ);
    e.a1(joint_time);
    e.motion(joint_pos, joint_vel, joint_acc, 1.0 / JOINT_RATE_HZ);
    e.motion(hand_pos, hand_vel, hand_acc, 1.0 / JOINT_RATE_HZ);
    e.b3(contacts);
}
fn get_recording(d: &mut Dec<'_>) -> Result<Recording> {
    let box_time = d.a1()?;
    let (box_pos, box_vel, box_acc) = d.motion()?;
    let joint_time = d.a1()?;
    let (joint_pos, joint_vel, joint_acc) = d.motion()?;
    let (hand_pos, hand_vel, hand_acc) = d.motion()?;
    Ok(Recording {
        box_time,
        box_pos,
        box_vel,
        box_acc,
        joint_time,
        joint_pos,
        joint_vel,
        joint_acc,
        hand_pos,
        hand_vel,
        hand_acc,
        contacts: d.b3()?,
    })
}

fn put_event(e: &mut Enc, ev: &Event) {
    let Event {
        start,
        end,
        box_index,
        direction,
        hand,
        closer,
        displacement,
    } = ev;
    e.f64(*start);
    e.f64(*end);
    e.len(*box_index);
    put_direction(e, *direction);
    put_hand(e, *hand);
    e.bool(*closer);
    e.f64(displacement[0]);
    e.f64(displacement[1]);
}
fn get_event(d: &mut Dec<'_>) -> Result<Event> {
    Ok(Event {
        start: d.f64()?,
        end: d.f64()?,
        box_index: d.index(N_BOXES, "box")?,
        direction: get_direction(d)?,
        hand: get_hand(d)?,
        closer: d.bool()?,
        displacement: [d.f64()?, d.f64()?],
    })
}

fn put_observed(e: &mut Enc, o: &ObservedDemonstration) {
    match o {
        ObservedDemonstration::Manipulation { recording, events } => {
            e.u8(0);
            put_recording(e, recording);
            e.len(events.len());
            for ev in events {
                put_event(e, ev);
            }
        }
        ObservedDemonstration::Gesture { time, joints } => {
            e.u8(1);
            e.a1(time);
            e.a2(joints);
        }
    }
}
fn get_observed(d: &mut Dec<'_>) -> Result<ObservedDemonstration> {
    Ok(match d.u8()? {
        0 => {
            let recording = get_recording(d)?;
            let n = d.len()?;
            let events = (0..n).map(|_| get_event(d)).collect::<Result<Vec<_>>>()?;
            ObservedDemonstration::Manipulation { recording, events }
        }
        1 => ObservedDemonstration::Gesture {
            time: d.a1()?,
            joints: d.a2()?,
        },
        t => return Err(DecodeError(format!("demonstration tag {t}"))),
    })
}

fn put_layout(e: &mut Enc, l: &BoxLayout) {
    let BoxLayout {
        slot_of,
        middle_side,
        positions,
    } = l;
    put_boxes(e, slot_of);
    e.f64(*middle_side);
    for p in positions {
        e.f64(p[0]);
        e.f64(p[1]);
    }
}
fn get_layout(d: &mut Dec<'_>) -> Result<BoxLayout> {
    let slot_of = get_boxes(d)?;
    let middle_side = d.f64()?;
    let mut positions = [[0.0; 2]; N_BOXES];
    for p in &mut positions {
        *p = [d.f64()?, d.f64()?];
    }
    Ok(BoxLayout {
        slot_of,
        middle_side,
        positions,
    })
}

fn put_truth(e: &mut Enc, t: &DemonstrationTruth) {
    let DemonstrationTruth {
        layout,
        pushes,
        gesture,
    } = t;
    put_layout(e, layout);
    e.len(pushes.len());
    for p in pushes {
        let Push {
            box_index,
            direction,
            hand,
            closer,
        } = p;
        e.len(*box_index);
        put_direction(e, *direction);
        put_hand(e, *hand);
        e.bool(*closer);
    }
    match gesture {
        None => e.u8(0),
        Some(GestureTruth {
            letter,
            variation,
            recording,
        }) => {
            e.u8(1);
            put_letter(e, *letter);
            let GestureVariation {
                amplitude,
                speed,
                warp,
                noise_std,
            } = variation;
            for v in [amplitude, speed, warp, noise_std] {
                e.f64(*v);
            }
            put_recording(e, recording);
        }
    }
}
fn get_truth(d: &mut Dec<'_>) -> Result<DemonstrationTruth> {
    let layout = get_layout(d)?;
    let n = d.len()?;
    let pushes = (0..n)
        .map(|_| {
            Ok(Push {
                box_index: d.index(N_BOXES, "box")?,
                direction: get_direction(d)?,
                hand: get_hand(d)?,
                closer: d.bool()?,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let gesture = match d.u8()? {
        0 => None,
        1 => Some(GestureTruth {
            letter: get_letter(d)?,
            variation: GestureVariation {
                amplitude: d.f64()?,
                speed: d.f64()?,
                warp: d.f64()?,
                noise_std: d.f64()?,
            },
            recording: get_recording(d)?,
        }),
        t => return Err(DecodeError(format!("gesture tag {t}"))),
    };
    Ok(DemonstrationTruth {
        layout,
        pushes,
        gesture,
    })
}

fn put_rng(e: &mut Enc, rng: &ChaCha8Rng) {
    e.0.extend_from_slice(&rng.get_seed());
    e.u64(rng.get_stream());
    e.0.extend_from_slice(&rng.get_word_pos().to_le_bytes());
}
fn get_rng(d: &mut Dec<'_>) -> Result<ChaCha8Rng> {
    let seed: [u8; 32] = d.take(32)?.try_into().expect("32 bytes");
    let stream = d.u64()?;
    let pos = u128::from_le_bytes(d.take(16)?.try_into().expect("16 bytes"));
    let mut rng = ChaCha8Rng::from_seed(seed);
    rng.set_stream(stream);
    rng.set_word_pos(pos);
    Ok(rng)
}

/// One episode's demonstrations as bytes.
pub(crate) fn encode(d: &Demonstrated) -> Vec<u8> {
    let Demonstrated {
        invariant,
        observed,
        truth,
        rng,
        relocated,
    } = d;
    let mut e = Enc::default();
    put_invariant(&mut e, invariant);
    e.items(&observed[..], put_observed);
    e.items(&truth[..], put_truth);
    put_rng(&mut e, rng);
    put_layout(&mut e, &relocated.0);
    e.bool(relocated.1);
    e.0
}

/// The demonstrations `bytes` encode.
pub(crate) fn decode(bytes: &[u8]) -> Result<Demonstrated> {
    let mut d = Dec::new(bytes);
    let invariant = get_invariant(&mut d)?;
    let observed = d.items("observed demonstration", get_observed)?;
    let truth = d.items("demonstration's truth", get_truth)?;
    let rng = get_rng(&mut d)?;
    let layout = get_layout(&mut d)?;
    let kept = d.bool()?;
    d.finish()?;
    Ok(Demonstrated {
        invariant,
        observed: observed.into(),
        truth: truth.into(),
        rng,
        relocated: (layout, kept),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A recording of `t` joint samples whose derivatives are the recorder's.
    fn recording(t: usize) -> Recording {
        let nb = t * 6 / 10;
        let wave = |i: usize, k: usize| ((i * 7 + k * 13) as f64 * 0.011).sin();
        let box_pos = Array3::from_shape_fn((nb, N_BOXES, 3), |(i, b, c)| wave(i, b * 3 + c));
        let joint_pos = Array2::from_shape_fn((t, 30), |(i, j)| wave(i, j));
        let hand_pos = Array3::from_shape_fn((t, 2, 3), |(i, h, c)| wave(i, 40 + h * 3 + c));
        let (box_vel, box_acc) = derivatives(&box_pos, 1.0 / BOX_RATE_HZ);
        let (joint_vel, joint_acc) = derivatives(&joint_pos, 1.0 / JOINT_RATE_HZ);
        let (hand_vel, hand_acc) = derivatives(&hand_pos, 1.0 / JOINT_RATE_HZ);
        Recording {
            box_time: Array1::from_shape_fn(nb, |i| i as f64 / BOX_RATE_HZ),
            box_pos,
            box_vel,
            box_acc,
            joint_time: Array1::from_shape_fn(t, |i| i as f64 / JOINT_RATE_HZ),
            joint_pos,
            joint_vel,
            joint_acc,
            hand_pos,
            hand_vel,
            hand_acc,
            contacts: Array3::from_shape_fn((t, 2, N_BOXES), |(i, h, b)| (i + h + b) % 5 == 0),
        }
    }

    fn round_trip(r: &Recording) -> (Recording, usize) {
        let mut e = Enc::default();
        put_recording(&mut e, r);
        let mut d = Dec::new(&e.0);
        let back = get_recording(&mut d).expect("decodes");
        d.finish().expect("whole");
        (back, e.0.len())
    }

    fn bits<D: Dimension>(a: &Array<f64, D>) -> Vec<u64> {
        a.iter().map(|v| v.to_bits()).collect()
    }

    fn assert_same(a: &Recording, b: &Recording) {
        for (x, y) in [
            (&a.box_pos, &b.box_pos),
            (&a.box_vel, &b.box_vel),
            (&a.box_acc, &b.box_acc),
            (&a.hand_pos, &b.hand_pos),
            (&a.hand_vel, &b.hand_vel),
            (&a.hand_acc, &b.hand_acc),
        ] {
            assert_eq!(x.shape(), y.shape());
            assert_eq!(bits(x), bits(y));
        }
        for (x, y) in [
            (&a.joint_pos, &b.joint_pos),
            (&a.joint_vel, &b.joint_vel),
            (&a.joint_acc, &b.joint_acc),
        ] {
            assert_eq!(x.shape(), y.shape());
            assert_eq!(bits(x), bits(y));
        }
        assert_eq!(bits(&a.box_time), bits(&b.box_time));
        assert_eq!(bits(&a.joint_time), bits(&b.joint_time));
        assert_eq!(a.contacts, b.contacts);
    }

    #[test]
    fn derived_velocities_and_accelerations_are_stored_as_their_time_step() {
        let r = recording(500);
        let (back, len) = round_trip(&r);
        assert_same(&r, &back);
        let positions = 8 * (r.box_pos.len() + r.joint_pos.len() + r.hand_pos.len());
        let times = 8 * (r.box_time.len() + r.joint_time.len());
        // Positions, times and contacts, the shapes and three (tag, dt) pairs: nothing more.
        assert!(
            len < positions + times + r.contacts.len() + 200,
            "{len} bytes for {positions} bytes of positions"
        );
    }

    #[test]
    fn derivatives_that_are_not_the_positions_are_stored_as_they_are() {
        let mut r = recording(300);
        let (_, derived_len) = round_trip(&r);
        r.joint_vel[[17, 4]] += 1e-12;
        r.hand_acc[[0, 1, 2]] = f64::NAN;
        let (back, len) = round_trip(&r);
        assert_same(&r, &back);
        let extra = 8 * 2 * (r.joint_pos.len() + r.hand_pos.len());
        assert!(len >= derived_len + extra, "{len} against {derived_len}");
    }

    /// Items decoded at once come back in order; an item whose length prefix does not match
    /// its bytes fails, naming the item, whether the prefix claims too many bytes or too few.
    #[test]
    fn items_decode_in_order_and_a_wrong_length_names_the_item() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let layouts: Vec<BoxLayout> = (0..7)
            .map(|_| BoxLayout::shuffled(&mut rng, 0.02))
            .collect();
        let mut e = Enc::default();
        e.items(&layouts, put_layout);
        let mut d = Dec::new(&e.0);
        assert_eq!(d.items("layout", get_layout).expect("decodes"), layouts);
        d.finish().expect("whole");
        // Item 2's length prefix: after the count and items 0 and 1, each a prefix and its bytes.
        let item_len = (e.0.len() - 8) / layouts.len() - 8;
        let at = 8 + 2 * (8 + item_len);
        assert_eq!(e.0[at..at + 8], (item_len as u64).to_le_bytes());
        for (claimed, expect) in [(item_len + 1, "left over"), (item_len - 1, "truncated")] {
            let mut bytes = e.0.clone();
            bytes[at..at + 8].copy_from_slice(&(claimed as u64).to_le_bytes());
            // Keep every later prefix where it was: one byte more or less in item 2's bytes.
            if claimed > item_len {
                bytes.insert(at + 8 + item_len, 0);
            } else {
                bytes.remove(at + 8 + item_len - 1);
            }
            let err = Dec::new(&bytes).items("layout", get_layout).unwrap_err();
            assert!(
                err.0.starts_with("layout 2: ") && err.0.contains(expect),
                "{}",
                err.0
            );
        }
    }

    #[test]
    fn a_bad_time_step_or_tag_does_not_decode() {
        let r = recording(50);
        let mut e = Enc::default();
        put_recording(&mut e, &r);
        // The box motion's tag follows the box times and positions, each an array with a
        // rank and a shape before its values.
        let tag_at = 8 * (1 + 1 + r.box_time.len()) + 8 * (1 + 3 + r.box_pos.len());
        assert_eq!(e.0[tag_at], 1);
        for (byte, value) in [(tag_at, 7u8), (tag_at + 8, 0xff)] {
            let mut bytes = e.0.clone();
            bytes[byte] = value;
            let err = get_recording(&mut Dec::new(&bytes))
                .map(|_| ())
                .unwrap_err();
            assert!(
                err.0.contains("tag") || err.0.contains("time step"),
                "{}",
                err.0
            );
        }
    }
}
