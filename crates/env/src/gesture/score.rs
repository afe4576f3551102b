//! Scoring a gesture reproduction. (The paper's discretisation of joint trajectories for its
//! HMMs, Section 4.2.3, is the paper's agent's: `imitgym_agents::paper::discretise`.)
//!
//! # The score
//!
//! The invariant of the gesture task is the letter's shape in joint space; amplitude, speed
//! and pacing are free (Section 5: the HMM encoding "is normalized in time and amplitude. This
//! allows us to vary the amplitude and speed of the gesture at will"). The score is a distance
//! between *shapes*, [`gesture_error_percent`]:
//!
//! 1. **Motion.** The trajectory is [`smooth`]ed over ±[`SMOOTHING_HALF_WINDOW`] samples; its
//!    [`joint_speed`] is the norm over the joints of the smoothed velocity. Runs of at least
//!    [`MIN_SEGMENT_SAMPLES`] samples faster than [`ACTIVE_SPEED`], each widened to where its
//!    speed stops falling or reaches [`REST_SPEED`], are its [`motion_segments`]. None: no
//!    motion.
//! 2. **Shape.** A stretch of the smoothed trajectory is resampled at [`SCORE_POINTS`] equal
//!    time steps from its start to its end (so its duration, i.e. the speed, is free); each
//!    joint is centred on its mid-range and divided by its half-range (so the amplitude is
//!    free), a joint moving less than [`MIN_RELATIVE_RANGE`] of the most-moving one being
//!    divided by that fraction of its half-range instead. Per-joint ranges, as the paper's
//!    per-joint HMMs normalise, absorb most of the arm's kinematic nonlinearity (a letter drawn
//!    smaller does not shrink every joint by the same factor); ranges rather than means and
//!    standard deviations, because they do not depend on the pacing.
//! 3. **Template.** A demonstration's stretch is its [`active_span`], from its first motion
//!    segment's start to its last one's end. The [`gesture_template`] is the mean of the
//!    demonstrations' shapes, each aligned in time to the mean first (as in step 4), normalised
//!    again.
//! 4. **Error.** [`shape_error_percent`]: the mean L1 distance between the template and a
//!    shape along their best alignment in time (dynamic time warping within ±[`DTW_BAND`] of
//!    the length, so that uneven pacing is free but the strokes must come in their order at
//!    about their share of the letter), after re-centring each joint by its median difference
//!    along the alignment (a joint's mid-range moves a little with the amplitude, through the
//!    arm's nonlinearity), relative to the template's mean L1 norm, as `100 · min(1, ·)`. 0 is
//!    the template itself; an unrelated or reversed motion is near 100.
//! 5. **Imitation.** The imitation is a whole episode: it may hold an approach to the
//!    letter's first point, the letter, a return to rest. Its candidate stretches are the
//!    unions of consecutive motion segments (from the start of one to the end of the same or a
//!    later one); each is scored on its shape and on the extra motion outside it
//!    ([`gesture_terms`]), and the best stretch counts. An imitator must therefore come to rest
//!    (speed below [`ACTIVE_SPEED`]) before and after the letter, as the demonstrator does, for
//!    the letter to be scored on its own, and must not draw anything else. No motion scores
//!    100.
//!
//! The paper's own metric J₄ = Σₙ |θᵢₙ − θ′ᵢₙ| compares the N + 1 points of N = 7 fixed intervals
//! directly; the paper notes that this fixed segmentation distorts the trajectories (Section
//! 5). The score keeps its normalisation in time and amplitude but aligns in time, so that the
//! demonstrator's pacing, which is not the invariant, does not count as an error.

use ndarray::{Array2, ArrayView2};

use imitgym_sim::JOINT_RATE_HZ;

/// Joint speed (rad/s, norm over the joints of the smoothed velocity) above which a trajectory
/// is moving. The letters' joint speeds peak at 0.5 (C) to 1.1 rad/s (B) at speed 1 (0.4 at
/// the slowest repetition of C); with [`JOINT_NOISE_STD`](super::JOINT_NOISE_STD) = 3 mrad
/// the smoothed speed of a still arm is about 0.02 rad/s, 5 times lower, so noise never
/// starts a segment, and the pen's stops at the corners still split a letter into its strokes
/// (`tests/gesture.rs::rest_posture_scores_high`, `varied_performances_agree`).
pub const ACTIVE_SPEED: f64 = 0.1;

/// Speed (rad/s) at which a motion segment is taken to start and end: each run above
/// [`ACTIVE_SPEED`] is widened outward while the speed keeps falling, down to 0.02 rad/s, the
/// smoothed speed of a still arm under [`JOINT_NOISE_STD`](super::JOINT_NOISE_STD) of noise,
/// so that clean and noisy trajectories are cut at the same point of their strokes
/// (`tests/gesture.rs::smaller_and_faster_letter_scores_low`).
pub const REST_SPEED: f64 = 0.02;

/// Half-width of the moving average applied before differentiating and comparing (samples):
/// ±5 samples (±50 ms at 100 Hz) cut the noise on the speed about twentyfold (differentiated
/// over the same ±5 samples) and on the angles threefold, while blurring a stop at a stroke
/// end by only 50 ms. ±8 and ±12 scored within 0.3 % of it while this was chosen.
pub const SMOOTHING_HALF_WINDOW: usize = 5;

/// Shortest motion segment (samples, 50 ms at 100 Hz): a shorter run above
/// [`ACTIVE_SPEED`] is a twitch or noise, not a stroke.
pub const MIN_SEGMENT_SAMPLES: usize = 5;

/// Points at which shapes are compared: 200, one every 15 ms of a 3 s letter. The time
/// alignment can only shift by whole points, which leaves an error floor that falls with the
/// number of points: a smooth test signal against itself warped as by
/// [`WARP_SPREAD`](super::WARP_SPREAD) scored 6 % at 50 points and 1.9 % at 200, the letters
/// about 1 % at 200, while this was chosen (`tests/gesture.rs::varied_performances_agree`
/// measures the outcome).
pub const SCORE_POINTS: usize = 200;

/// Half-width of the band of the time alignment in [`shape_error_percent`], as a fraction of
/// the shape's length: ±20 % (±40 of the 200 points). A repetition's pacing is free within it
/// (the time warps of [`WARP_SPREAD`](super::WARP_SPREAD) shift the pen by at most 6 %, the
/// tracking lag at different speeds by less), while the strokes must still come in their order
/// and at roughly their share of the letter (`tests/gesture.rs::varied_performances_agree`,
/// `letters_are_told_apart`).
pub const DTW_BAND: f64 = 0.2;

/// Rounds of aligning the demonstrations to their running mean in [`gesture_template`]: two.
/// The first removes the blur of averaging repetitions paced differently (the oracle's B
/// scored 3.1 % without it, 1.4 % with it, while this was chosen); later rounds change the
/// scores by under 0.1 % (`tests/gesture.rs::varied_performances_agree`,
/// `reproduction_plan_scores_low`).
pub const TEMPLATE_ALIGNMENT_ROUNDS: usize = 2;

/// Smallest range of a joint relative to the most-moving joint that the shape normalisation
/// magnifies to full size: 1/4. All four joints move at least two thirds as much as the
/// most-moving one in every letter, so this never acts on the demonstrator's letters; it
/// keeps an almost still joint (in an imitation, say) from having its noise or drift blown up
/// to the size of a stroke.
pub const MIN_RELATIVE_RANGE: f64 = 0.25;

/// Most motion segments of an imitation that are searched: beyond 32 the segments separated by
/// the shortest pauses are merged first, which bounds the search at 528 candidate stretches.
pub const MAX_SEGMENTS: usize = 32;

/// `traj` (T × J) smoothed by a moving average over ±[`SMOOTHING_HALF_WINDOW`] samples (the
/// window shrinks at the ends).
pub fn smooth(traj: ArrayView2<f64>) -> Array2<f64> {
    let (t, j) = traj.dim();
    let h = SMOOTHING_HALF_WINDOW;
    let mut prefix = Array2::<f64>::zeros((t + 1, j));
    for i in 0..t {
        for c in 0..j {
            prefix[(i + 1, c)] = prefix[(i, c)] + traj[(i, c)];
        }
    }
    Array2::from_shape_fn((t, j), |(i, c)| {
        let (a, b) = (i.saturating_sub(h), (i + h + 1).min(t));
        (prefix[(b, c)] - prefix[(a, c)]) / (b - a) as f64
    })
}

/// Joint speed (rad/s) of a trajectory already [`smooth`]ed, sampled at 100 Hz: the norm over
/// the joints of its velocity differentiated over ±[`SMOOTHING_HALF_WINDOW`] samples.
fn smoothed_speed(smooth: &Array2<f64>) -> Vec<f64> {
    let (t, j) = smooth.dim();
    let h = SMOOTHING_HALF_WINDOW;
    (0..t)
        .map(|i| {
            let (a, b) = (i.saturating_sub(h), (i + h).min(t.saturating_sub(1)));
            if b <= a {
                return 0.0;
            }
            let dt = (b - a) as f64 / JOINT_RATE_HZ;
            (0..j)
                .map(|c| ((smooth[(b, c)] - smooth[(a, c)]) / dt).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect()
}

/// Joint speed of `traj` (T × J, sampled at 100 Hz), rad/s, one value per sample: the norm
/// over the joints of the velocity of [`smooth`]`(traj)`, differentiated over
/// ±[`SMOOTHING_HALF_WINDOW`] samples (clipped at the ends).
pub fn joint_speed(traj: ArrayView2<f64>) -> Vec<f64> {
    smoothed_speed(&smooth(traj))
}

/// The motion segments of `traj` (T × J at 100 Hz): maximal runs of samples faster than
/// [`ACTIVE_SPEED`], at least [`MIN_SEGMENT_SAMPLES`] long, each widened outward while its
/// speed keeps falling and is above [`REST_SPEED`], as half-open index ranges `(start, end)`
/// in time order (two neighbours can share their boundary sample). Empty for a still (or
/// non-finite) trajectory.
pub fn motion_segments(traj: ArrayView2<f64>) -> Vec<(usize, usize)> {
    if traj.iter().any(|v| !v.is_finite()) {
        return Vec::new();
    }
    segments_of(&smoothed_speed(&smooth(traj)))
}

fn segments_of(speed: &[f64]) -> Vec<(usize, usize)> {
    let mut segments = Vec::new();
    let mut start = None;
    for (i, &s) in speed.iter().chain(std::iter::once(&0.0)).enumerate() {
        match (start, s > ACTIVE_SPEED) {
            (None, true) => start = Some(i),
            (Some(a), false) => {
                if i - a >= MIN_SEGMENT_SAMPLES {
                    segments.push(extend_to_minima(speed, a, i));
                }
                start = None;
            }
            _ => {}
        }
    }
    segments
}

/// Widens the run `start..end` above the threshold to where the motion really starts and
/// stops: outward while the speed keeps falling and is above [`REST_SPEED`]. Without this, a
/// slower or smaller repetition would lose a longer piece of its first and last stroke to the
/// threshold.
fn extend_to_minima(speed: &[f64], mut start: usize, mut end: usize) -> (usize, usize) {
    while start > 0 && speed[start - 1] < speed[start] && speed[start - 1] > REST_SPEED {
        start -= 1;
    }
    while end < speed.len() && speed[end] < speed[end - 1] && speed[end] > REST_SPEED {
        end += 1;
    }
    (start, end)
}

/// The active span of `traj`: from the start of its first motion segment to the end of its
/// last (half-open), or `None` without motion.
pub fn active_span(traj: ArrayView2<f64>) -> Option<(usize, usize)> {
    let segments = motion_segments(traj);
    Some((segments.first()?.0, segments.last()?.1))
}

/// The normalised shape of `traj[start..end]` (T × J at 100 Hz, a half-open span): the
/// trajectory [`smooth`]ed, resampled at `points` equal time steps (linear interpolation, first
/// and last sample included), each joint centred on its mid-range and divided by its
/// half-range (see [`MIN_RELATIVE_RANGE`]). `None` for non-finite values, fewer than two
/// samples, `points < 2` or a stretch that does not move at all.
pub fn shape(traj: ArrayView2<f64>, span: (usize, usize), points: usize) -> Option<Array2<f64>> {
    if traj.iter().any(|v| !v.is_finite()) {
        return None;
    }
    resampled_shape(&smooth(traj), span, points)
}

fn resampled_shape(
    smooth: &Array2<f64>,
    (start, end): (usize, usize),
    points: usize,
) -> Option<Array2<f64>> {
    let end = end.min(smooth.nrows());
    if end < start + 2 || points < 2 {
        return None;
    }
    let j = smooth.ncols();
    let mut out = Array2::zeros((points, j));
    let span = (end - 1 - start) as f64;
    for k in 0..points {
        let x = start as f64 + span * k as f64 / (points - 1) as f64;
        let i = (x.floor() as usize).min(end - 2);
        let f = x - i as f64;
        for c in 0..j {
            out[(k, c)] = (1.0 - f) * smooth[(i, c)] + f * smooth[(i + 1, c)];
        }
    }
    normalise(out)
}

/// Centres each column on its mid-range and divides it by its half-range (at least
/// [`MIN_RELATIVE_RANGE`] of the largest); `None` if nothing moves.
fn normalise(mut a: Array2<f64>) -> Option<Array2<f64>> {
    if a.is_empty() {
        return None;
    }
    let mut halves = Vec::new();
    for mut col in a.columns_mut() {
        let lo = col.fold(f64::INFINITY, |m, &v| m.min(v));
        let hi = col.fold(f64::NEG_INFINITY, |m, &v| m.max(v));
        col -= 0.5 * (lo + hi);
        halves.push(0.5 * (hi - lo));
    }
    let biggest = halves.iter().cloned().fold(0.0, f64::max);
    if !(biggest.is_finite() && biggest > 0.0) {
        return None;
    }
    for (mut col, h) in a.columns_mut().into_iter().zip(halves) {
        col /= h.max(MIN_RELATIVE_RANGE * biggest);
    }
    Some(a)
}

/// The template of a set of demonstrations (each T_i × J at 100 Hz): the mean of their
/// active spans' shapes ([`SCORE_POINTS`] points), each first aligned in time to the running
/// mean by the same time warping as [`shape_error_percent`] ([`TEMPLATE_ALIGNMENT_ROUNDS`]
/// rounds, DTW barycentre averaging: [`dtw_barycentre`]), then normalised again. Without the
/// alignment, averaging repetitions paced differently would blur the corners of the letter.
/// Demonstrations without motion, or with another number of joints than the first usable
/// one, are left out; `None` if none is usable.
pub fn gesture_template(demos: &[ArrayView2<f64>]) -> Option<Array2<f64>> {
    let shapes: Vec<Array2<f64>> = demos
        .iter()
        .filter_map(|d| shape(*d, active_span(*d)?, SCORE_POINTS))
        .collect();
    let j = shapes.first()?.ncols();
    let shapes: Vec<ArrayView2<f64>> = shapes
        .iter()
        .filter(|s| s.ncols() == j)
        .map(|s| s.view())
        .collect();
    barycentre(&shapes)
}

/// The DTW barycentre of `shapes` (each P × J, as from [`shape`]; the same P and J), as in
/// [`gesture_template`]: their mean, then [`TEMPLATE_ALIGNMENT_ROUNDS`] rounds of averaging
/// each shape's points aligned to the current mean ([`shape_error_percent`]'s time warping),
/// normalised after each round; with each shape's alignment to it, as (barycentre, shape)
/// index pairs from (0, 0) to (P − 1, P − 1). `None` for no shapes, shapes of different
/// dimensions, or a mean that does not move.
pub fn dtw_barycentre(shapes: &[ArrayView2<f64>]) -> Option<(Array2<f64>, Vec<Alignment>)> {
    let template = barycentre(shapes)?;
    let paths = shapes
        .iter()
        .map(|s| align(template.view(), *s).map(|(_, path)| path))
        .collect::<Option<Vec<_>>>()?;
    Some((template, paths))
}

/// An alignment in time of two shapes: (first, second) index pairs from (0, 0) to the last
/// of both, each step advancing one or both.
pub type Alignment = Vec<(usize, usize)>;

/// `series` (rows in the second index of `path`) carried onto the first index of `path`, an
/// [`Alignment`] to a shape of `len` rows: row a of the result is the mean of the rows of
/// `series` aligned to a (zero where none is).
///
/// # Panics
/// If a pair of `path` is out of range (a first index ≥ `len`, a second ≥ `series.nrows()`).
pub fn warp_onto(path: &[(usize, usize)], series: ArrayView2<f64>, len: usize) -> Array2<f64> {
    let mut count = vec![0usize; len];
    let mut acc = Array2::<f64>::zeros((len, series.ncols()));
    for &(a, b) in path {
        count[a] += 1;
        let mut row = acc.row_mut(a);
        row += &series.row(b);
    }
    for (a, &n) in count.iter().enumerate() {
        let mut row = acc.row_mut(a);
        row /= n.max(1) as f64;
    }
    acc
}

/// [`dtw_barycentre`] without the final alignments.
fn barycentre(shapes: &[ArrayView2<f64>]) -> Option<Array2<f64>> {
    let dim = shapes.first()?.dim();
    if shapes.iter().any(|s| s.dim() != dim) {
        return None;
    }
    let (p, j) = dim;
    let mut sum = Array2::zeros((p, j));
    for s in shapes {
        sum += s;
    }
    let mut template = normalise(sum / shapes.len() as f64)?;
    for _ in 0..TEMPLATE_ALIGNMENT_ROUNDS {
        let mut sum = Array2::<f64>::zeros((p, j));
        for s in shapes {
            let (_, path) = align(template.view(), *s)?;
            sum += &warp_onto(&path, *s, p);
        }
        template = normalise(sum / shapes.len() as f64)?;
    }
    Some(template)
}

/// Error (percent) of the shape `candidate` against `template` (both P × J, as from
/// [`shape`]): the mean L1 distance (summed over the joints) between them along their best
/// alignment in time, relative to the template's mean L1 norm, as `100 · min(1, ·)`; 100 when
/// the dimensions differ or the template is zero. The alignment is dynamic time warping with
/// steps (1,0), (0,1) and (1,1), the diagonal step counted twice so that every alignment has
/// the same total weight 2P, within a band of ±[`DTW_BAND`]·P points; without warping the
/// error is `mean|T − S| / mean|T|`. Each joint of the candidate is then shifted by the median
/// of its differences from the template along the alignment (the offset that minimises the L1
/// distance) and aligned again; the lower cost counts. The shift is worth about a third of
/// the error of a letter drawn at 80 % amplitude, whose joints' mid-ranges move by a few
/// hundredths of their ranges (`tests/gesture.rs::smaller_and_faster_letter_scores_low`).
pub fn shape_error_percent(template: ArrayView2<f64>, candidate: ArrayView2<f64>) -> f64 {
    let p = template.nrows();
    let norm: f64 = template.iter().map(|v| v.abs()).sum::<f64>() / p.max(1) as f64;
    let Some((first, path)) = align(template, candidate) else {
        return 100.0;
    };
    if norm.is_nan() || norm <= 0.0 {
        return 100.0;
    }
    // Re-centre each joint by the median of its differences along the alignment (the offset
    // that minimises the L1 distance), then align again.
    let mut shifted = candidate.to_owned();
    for (c, mut col) in shifted.columns_mut().into_iter().enumerate() {
        let mut diffs: Vec<f64> = path
            .iter()
            .map(|&(a, b)| template[(a, c)] - candidate[(b, c)])
            .collect();
        diffs.sort_by(f64::total_cmp);
        col += diffs[diffs.len() / 2];
    }
    let cost = match align(template, shifted.view()) {
        Some((second, _)) => first.min(second),
        None => first,
    };
    100.0 * (cost / (2 * p) as f64 / norm).min(1.0)
}

/// The time warping of [`shape_error_percent`]: the least weighted cost of aligning
/// `candidate` to `template` (same shape, P ≥ 1 rows) and the alignment, as (template,
/// candidate) index pairs from (0, 0) to (P − 1, P − 1). `None` for mismatched or empty
/// shapes.
fn align(
    template: ArrayView2<f64>,
    candidate: ArrayView2<f64>,
) -> Option<(f64, Vec<(usize, usize)>)> {
    let (p, j) = template.dim();
    if candidate.dim() != (p, j) || p == 0 || j == 0 {
        return None;
    }
    let band = ((DTW_BAND * p as f64).round() as usize).max(1);
    let cost = |a: usize, b: usize| -> f64 {
        template
            .row(a)
            .iter()
            .zip(candidate.row(b).iter())
            .map(|(x, y)| (x - y).abs())
            .sum()
    };
    // g[a][b]: least weighted cost of aligning template[..=a] with candidate[..=b]; `from`
    // the step that reached it (0 diagonal, 1 from a − 1, 2 from b − 1).
    let mut g = Array2::from_elem((p, p), f64::INFINITY);
    let mut from = Array2::<u8>::zeros((p, p));
    for a in 0..p {
        for b in a.saturating_sub(band)..=(a + band).min(p - 1) {
            let c = cost(a, b);
            if a == 0 && b == 0 {
                g[(a, b)] = 2.0 * c;
                continue;
            }
            let steps = [
                (a > 0 && b > 0).then(|| g[(a - 1, b - 1)] + 2.0 * c),
                (a > 0).then(|| g[(a - 1, b)] + c),
                (b > 0).then(|| g[(a, b - 1)] + c),
            ];
            for (k, v) in steps.into_iter().enumerate() {
                if let Some(v) = v
                    && v < g[(a, b)]
                {
                    g[(a, b)] = v;
                    from[(a, b)] = k as u8;
                }
            }
        }
    }
    let total = g[(p - 1, p - 1)];
    if !total.is_finite() {
        return None;
    }
    let mut path = vec![(p - 1, p - 1)];
    let (mut a, mut b) = (p - 1, p - 1);
    while (a, b) != (0, 0) {
        match from[(a, b)] {
            0 => (a, b) = (a - 1, b - 1),
            1 => a -= 1,
            _ => b -= 1,
        }
        path.push((a, b));
    }
    path.reverse();
    Some((total, path))
}

/// How much longer than the direct (straight, joint-space) way there and back the motion
/// outside the scored stretch may be before it counts as extra motion: twice as long. An
/// approach from rest to the letter's first point planned as a straight line in Cartesian
/// space curves in joint space (the elbow swivels): measured with 5 % of the letter's length
/// as the only allowance, the oracle's approach counted as 38 % of a letter, and with 60 %
/// still 17 % on two of eight seeds. A second letter
/// drawn after the first is all extra, since it starts and ends near the same point.
pub const EXTRA_MOTION_ALLOWANCE: f64 = 1.0;

/// The two terms of a gesture reproduction's score, each in [0, 1]: `shape`, how far the
/// scored stretch of the motion is from the demonstrated letter ([`shape_error_percent`] /
/// 100), and `extra_motion`, how much the arm moved outside that stretch beyond going there
/// and back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GestureTerms {
    /// Shape error of the scored stretch (0 the template, 1 unrelated or no motion).
    pub shape: f64,
    /// Extra motion outside the stretch beyond the direct way there and back (with
    /// [`EXTRA_MOTION_ALLOWANCE`]), as a share of the stretch's path length (clipped to 1).
    pub extra_motion: f64,
}

impl GestureTerms {
    /// The error (percent): 100 × the larger term.
    pub fn error_percent(&self) -> f64 {
        100.0 * self.shape.max(self.extra_motion)
    }
}

/// Joint-space path length of `smooth[a..b]` (sum of the Euclidean norms of its steps).
fn path_length(smooth: &Array2<f64>, a: usize, b: usize) -> f64 {
    (a + 1..b.min(smooth.nrows()))
        .map(|i| {
            smooth
                .row(i)
                .iter()
                .zip(smooth.row(i - 1).iter())
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .sum()
}

fn distance(smooth: &Array2<f64>, a: usize, b: usize) -> f64 {
    smooth
        .row(a)
        .iter()
        .zip(smooth.row(b).iter())
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// How well `imitation` (T × J joint angles at 100 Hz, the whole episode) reproduces the
/// gesture of `demos` (each T_i × J at 100 Hz), scored on the *whole* motion.
///
/// Every stretch of the imitation from the start of one motion segment to the end of the same
/// or a later one is a candidate for the letter. For each, `shape` is its
/// [`shape_error_percent`] against the demonstrations' template, and `extra_motion` is the
/// joint-space path length of everything outside it (before and after) minus the direct
/// distances from where the episode started to the stretch's start and from the stretch's end
/// to where the episode ended (times 1 + [`EXTRA_MOTION_ALLOWANCE`]), relative to the stretch's
/// own path length (clipped to [0, 1]). So an approach to the letter and a return
/// are free, but a second letter, a repeated stroke or any wandering before or after the
/// letter is not: drawing all four letters in the horizon scores like none of them. The
/// stretch with the smallest larger term is scored.
///
/// Never fails: an imitation without motion, with non-finite values or with another number of
/// joints than the demonstrations scores `shape = 1`, and so does any imitation when no
/// demonstration moves.
pub fn gesture_terms(demos: &[ArrayView2<f64>], imitation: ArrayView2<f64>) -> GestureTerms {
    let worst = GestureTerms {
        shape: 1.0,
        extra_motion: 0.0,
    };
    let Some(template) = gesture_template(demos) else {
        return worst;
    };
    if imitation.ncols() != template.ncols() || imitation.nrows() < 2 {
        return worst;
    }
    if imitation.iter().any(|v| !v.is_finite()) {
        return worst;
    }
    let smoothed = smooth(imitation);
    let last = smoothed.nrows() - 1;
    let segments = merge_segments(segments_of(&smoothed_speed(&smoothed)), MAX_SEGMENTS);
    let mut best = worst;
    for a in 0..segments.len() {
        for b in a..segments.len() {
            let span = (segments[a].0, segments[b].1);
            let Some(s) = resampled_shape(&smoothed, span, SCORE_POINTS) else {
                continue;
            };
            let (start, end) = (span.0, span.1.min(smoothed.nrows()) - 1);
            let inside = path_length(&smoothed, start, end + 1);
            let outside =
                path_length(&smoothed, 0, start + 1) + path_length(&smoothed, end, last + 1);
            let direct = distance(&smoothed, 0, start) + distance(&smoothed, end, last);
            let extra = if inside > 0.0 {
                ((outside - (1.0 + EXTRA_MOTION_ALLOWANCE) * direct) / inside).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let terms = GestureTerms {
                shape: shape_error_percent(template.view(), s.view()) / 100.0,
                extra_motion: extra,
            };
            if terms.shape.max(terms.extra_motion) < best.shape.max(best.extra_motion) {
                best = terms;
            }
        }
    }
    best
}

/// The error (percent) of [`gesture_terms`]: 0 for the demonstrated shape at any amplitude
/// and speed with no other motion, about 100 for no motion or an unrelated one. See the
/// [module documentation](crate::gesture::score) for the shape's definition and its reasons.
pub fn gesture_error_percent(demos: &[ArrayView2<f64>], imitation: ArrayView2<f64>) -> f64 {
    gesture_terms(demos, imitation).error_percent()
}

/// Merges the segments separated by the shortest pauses until at most `max` remain.
fn merge_segments(mut segments: Vec<(usize, usize)>, max: usize) -> Vec<(usize, usize)> {
    while segments.len() > max.max(1) {
        let k = (0..segments.len() - 1)
            .min_by_key(|&k| segments[k + 1].0 - segments[k].1)
            .unwrap_or(0);
        segments[k].1 = segments[k + 1].1;
        segments.remove(k + 1);
    }
    segments
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(t: usize, amp: f64, periods: f64) -> Array2<f64> {
        Array2::from_shape_fn((t, 2), |(i, c)| {
            let x = i as f64 / (t - 1) as f64;
            amp * (2.0 * std::f64::consts::PI * periods * x + c as f64).sin()
        })
    }

    #[test]
    fn still_trajectories_have_no_motion() {
        let still = Array2::<f64>::from_elem((300, 4), 0.3);
        assert!(motion_segments(still.view()).is_empty());
        assert_eq!(
            gesture_error_percent(&[sine(300, 0.5, 1.0).view()], still.view()),
            100.0
        );
    }

    #[test]
    fn amplitude_and_duration_are_free() {
        let demo = sine(300, 0.5, 1.0);
        let fast_small = sine(180, 0.3, 1.0);
        let e = gesture_error_percent(&[demo.view()], fast_small.view());
        assert!(e < 1.0, "{e}");
        let backwards = demo.slice(ndarray::s![..;-1, ..]).to_owned();
        let e = gesture_error_percent(&[demo.view()], backwards.view());
        assert!(e > 50.0, "{e}");
    }

    #[test]
    fn malformed_imitations_score_100() {
        let demo = sine(300, 0.5, 1.0);
        let mut nan = demo.clone();
        nan[(10, 0)] = f64::NAN;
        assert_eq!(gesture_error_percent(&[demo.view()], nan.view()), 100.0);
        let wide = Array2::<f64>::zeros((300, 3));
        assert_eq!(gesture_error_percent(&[demo.view()], wide.view()), 100.0);
        assert_eq!(gesture_error_percent(&[], demo.view()), 100.0);
        let empty = Array2::<f64>::zeros((0, 2));
        assert_eq!(gesture_error_percent(&[demo.view()], empty.view()), 100.0);
    }

    #[test]
    fn many_segments_are_merged() {
        let segs: Vec<(usize, usize)> = (0..100).map(|k| (10 * k, 10 * k + 5)).collect();
        let merged = merge_segments(segs, MAX_SEGMENTS);
        assert_eq!(merged.len(), MAX_SEGMENTS);
        assert_eq!(merged.first().unwrap().0, 0);
        assert_eq!(merged.last().unwrap().1, 995);
    }
}
