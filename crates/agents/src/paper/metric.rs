//! The paper's metric J (eq. 1 with the level metrics of Section 4.2) between the
//! demonstrations D and the reproduction D′.
//!
//! The paper writes J₁&₂ = ‖X_O − X′_O‖ (the objects' trajectories), J₃ = ‖X − X′‖ (the hand
//! relative to the object, Z = X − X_O in its control policy) and J₄ = Σₙ ‖θₙ − θ′ₙ‖ (the
//! joint angles at the segmentation points), and J = Σ w · J with the weights of eq. 2–3. It
//! leaves open how trajectories of different scenes and lengths are compared. Here:
//!
//! - A **hit's paths** are sampled at [`METRIC_POINTS`] equal times from the event's start to
//!   its end: the box's position relative to where it stood at the start (X_O − X_O(t₀)), and
//!   the hitting hand relative to the box (Z = X − X_O). Relative paths, because the
//!   reproduction's boxes stand elsewhere than the demonstrations' (the relocated layout).
//! - **J₁&₂** (m): over the reproduction's hits, the mean of the root-mean-square distance
//!   between its object path and the nearest one among the demonstrations' hits (the
//!   demonstrated hit it imitates best). **J₃** (m): the same for Z. A reproduction without a
//!   hit is compared as one hit whose paths stay at zero.
//! - **J₄** (rad): Σ over joints and points of |θᵢₙ − θ′ᵢₙ| between the reproduction's
//!   segmentation points and the demonstrations' mean ones ([`joint_metric`]).
//! - **J** = w₁&₂ J₁&₂ + w₃ J₃ + w₄ J₄ with the level weights of [`super::strategy::weights`].

use std::collections::BTreeMap;

use imitgym_env::Event;
use imitgym_sim::Recording;
use ndarray::{ArrayView1, ArrayView2};

/// Samples per hit at which the paths are compared: 20 over a push's 0.5–1 s (a box sample
/// every 25–50 ms at 60 Hz, so no sample is invented far from a measured one).
pub const METRIC_POINTS: usize = 20;

/// A hit's paths: the object relative to its start, and the hand relative to the object.
#[derive(Debug, Clone, PartialEq)]
struct HitPaths {
    object: Vec<[f64; 3]>,
    hand: Vec<[f64; 3]>,
}

impl HitPaths {
    fn zero() -> Self {
        HitPaths {
            object: vec![[0.0; 3]; METRIC_POINTS],
            hand: vec![[0.0; 3]; METRIC_POINTS],
        }
    }
}

/// The index and fraction of `t` in the increasing `times` (clamped to the ends).
fn locate(times: ArrayView1<f64>, t: f64) -> (usize, f64) {
    let n = times.len();
    if n < 2 || t <= times[0] {
        return (0, 0.0);
    }
    if t >= times[n - 1] {
        return (n - 2, 1.0);
    }
    let i = times
        .as_slice()
        .map_or_else(
            || times.iter().position(|&x| x > t).unwrap_or(n - 1),
            |s| s.partition_point(|&x| x <= t),
        )
        .clamp(1, n - 1)
        - 1;
    let span = times[i + 1] - times[i];
    (
        i,
        if span > 0.0 {
            (t - times[i]) / span
        } else {
            0.0
        },
    )
}

fn box_at(rec: &Recording, b: usize, t: f64) -> [f64; 3] {
    let (i, f) = locate(rec.box_time.view(), t);
    let j = (i + 1).min(rec.box_time.len().saturating_sub(1));
    std::array::from_fn(|k| (1.0 - f) * rec.box_pos[[i, b, k]] + f * rec.box_pos[[j, b, k]])
}

fn hand_at(rec: &Recording, h: usize, t: f64) -> [f64; 3] {
    let (i, f) = locate(rec.joint_time.view(), t);
    let j = (i + 1).min(rec.joint_time.len().saturating_sub(1));
    std::array::from_fn(|k| (1.0 - f) * rec.hand_pos[[i, h, k]] + f * rec.hand_pos[[j, h, k]])
}

fn hit_paths(rec: &Recording, e: &Event) -> HitPaths {
    let start = box_at(rec, e.box_index, e.start);
    let mut object = Vec::with_capacity(METRIC_POINTS);
    let mut hand = Vec::with_capacity(METRIC_POINTS);
    for k in 0..METRIC_POINTS {
        let t = e.start + (e.end - e.start) * k as f64 / (METRIC_POINTS - 1) as f64;
        let b = box_at(rec, e.box_index, t);
        let x = hand_at(rec, e.hand.index(), t);
        object.push(std::array::from_fn(|c| b[c] - start[c]));
        hand.push(std::array::from_fn(|c| x[c] - b[c]));
    }
    HitPaths { object, hand }
}

/// Root-mean-square distance between two paths of equal length.
fn rms(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let n = a.len().min(b.len()).max(1) as f64;
    let s: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).powi(2)).sum::<f64>())
        .sum();
    (s / n).sqrt()
}

/// J₁&₂ and J₃ (m) of a manipulation reproduction (see the [module docs](self)); `None` when
/// the demonstrations have no hit to compare with.
pub fn manipulation_metric(
    demonstrations: &[(&Recording, &[Event])],
    reproduction: &Recording,
    reproduction_events: &[Event],
) -> Option<(f64, f64)> {
    let shown: Vec<HitPaths> = demonstrations
        .iter()
        .flat_map(|(rec, events)| events.iter().map(|e| hit_paths(rec, e)))
        .collect();
    if shown.is_empty() {
        return None;
    }
    let done: Vec<HitPaths> = if reproduction_events.is_empty() {
        vec![HitPaths::zero()]
    } else {
        reproduction_events
            .iter()
            .map(|e| hit_paths(reproduction, e))
            .collect()
    };
    let nearest = |d: &HitPaths, part: fn(&HitPaths) -> &[[f64; 3]]| {
        shown
            .iter()
            .map(|s| rms(part(s), part(d)))
            .fold(f64::INFINITY, f64::min)
    };
    let n = done.len() as f64;
    let j12 = done.iter().map(|d| nearest(d, |p| &p.object)).sum::<f64>() / n;
    let j3 = done.iter().map(|d| nearest(d, |p| &p.hand)).sum::<f64>() / n;
    Some((j12, j3))
}

/// J₄ (rad): Σ over joints and points of |θᵢₙ − θ′ᵢₙ| between the reproduction's
/// segmentation points and the mean of the demonstrations' (all `points × joints`).
pub fn joint_metric(demonstrations: &[ArrayView2<f64>], reproduction: ArrayView2<f64>) -> f64 {
    if demonstrations.is_empty() {
        return f64::NAN;
    }
    let n = demonstrations.len() as f64;
    let mut total = 0.0;
    for ((i, j), &r) in reproduction.indexed_iter() {
        let mean = demonstrations
            .iter()
            .map(|d| d.get((i, j)).copied().unwrap_or(f64::NAN))
            .sum::<f64>()
            / n;
        total += (mean - r).abs();
    }
    total
}

/// The metric map a [`imitgym_env::Discovery`] reports: `J_1&2`, `J_3`, `J_4` where measured,
/// and `J = Σ w · J` over those with the level weights `w_1&2`, `w_3`, `w_4` of `weights`.
pub fn metric_map(
    j12_j3: Option<(f64, f64)>,
    j4: Option<f64>,
    weights: &BTreeMap<String, f64>,
) -> BTreeMap<String, f64> {
    let w = |k: &str| weights.get(k).copied().unwrap_or(0.0);
    let mut m = BTreeMap::new();
    let mut j = 0.0;
    if let Some((j12, j3)) = j12_j3 {
        m.insert("J_1&2".to_string(), j12);
        m.insert("J_3".to_string(), j3);
        j += w("w_1&2") * j12 + w("w_3") * j3;
    }
    if let Some(j4) = j4 {
        m.insert("J_4".to_string(), j4);
        j += w("w_4") * j4;
    }
    if !m.is_empty() {
        m.insert("J".to_string(), j);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn locate_interpolates_and_clamps() {
        let t = array![0.0, 1.0, 2.0];
        assert_eq!(locate(t.view(), -1.0), (0, 0.0));
        assert_eq!(locate(t.view(), 0.5), (0, 0.5));
        assert_eq!(locate(t.view(), 1.0), (1, 0.0));
        assert_eq!(locate(t.view(), 1.75), (1, 0.75));
        assert_eq!(locate(t.view(), 9.0), (1, 1.0));
    }

    #[test]
    fn joint_metric_is_the_l1_distance_to_the_mean() {
        let a = array![[0.0, 1.0], [2.0, 3.0]];
        let b = array![[2.0, 1.0], [2.0, 5.0]];
        let mean_itself = array![[1.0, 1.0], [2.0, 4.0]];
        assert_eq!(joint_metric(&[a.view(), b.view()], mean_itself.view()), 0.0);
        let off = array![[1.5, 1.0], [2.0, 3.0]];
        assert!((joint_metric(&[a.view(), b.view()], off.view()) - 1.5).abs() < 1e-12);
    }

    #[test]
    fn the_map_weighs_what_was_measured() {
        let mut w = BTreeMap::new();
        w.insert("w_1&2".to_string(), 0.75);
        w.insert("w_3".to_string(), 0.25);
        let m = metric_map(Some((0.02, 0.04)), None, &w);
        assert!((m["J"] - (0.75 * 0.02 + 0.25 * 0.04)).abs() < 1e-15);
        assert!(!m.contains_key("J_4"));
        assert!(metric_map(None, None, &w).is_empty());
    }
}
