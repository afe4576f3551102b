//! The paper's discretisation of a joint trajectory for its HMMs (Section 4.2.3, Fig. 6): the
//! trajectory cut into N time intervals of equal length, the N + 1 points where they meet
//! (θ_{i,n}), each mapped to the nearest of M angles.
//!
//! The paper says "segmented into N time intervals" and numbers the points n ∈ [1, N]; N
//! intervals have N + 1 boundary points, and this crate keeps both ends (so that a spline
//! through the points starts and ends where the trajectory does): [`segment_points`] takes
//! the number of points, `N + 1`.

use ndarray::{Array2, ArrayView1, ArrayView2};

/// The paper's number of time intervals per joint trajectory, N = 7 (Section 4.2.3, Fig. 6:
/// "segmented into seven time intervals of fixed length"), which is also its number of HMM
/// states.
pub const PAPER_INTERVALS: usize = 7;

/// The paper's number of observation symbols (quantised angles) per joint, M = 5 (Section
/// 4.2.3 and Fig. 6).
pub const PAPER_SYMBOLS: usize = 5;

/// The paper's segmentation points θ_{i,n} (Section 4.2.3): the T × J trajectory sampled at
/// `n` equally spaced times from its first to its last sample, both included (so that a
/// spline through them starts and ends where the trajectory does), by linear interpolation;
/// shape `n × J`. `n = 1` gives the middle sample; an empty trajectory or `n = 0` gives an
/// empty array. To segment only the drawing, pass `joints` cut to its
/// [`active_span`](imitgym_env::gesture::active_span).
pub fn segment_points(joints: ArrayView2<f64>, n: usize) -> Array2<f64> {
    let (t, j) = joints.dim();
    if t == 0 || n == 0 {
        return Array2::zeros((0, j));
    }
    Array2::from_shape_fn((n, j), |(k, c)| {
        let x = if n == 1 {
            (t - 1) as f64 / 2.0
        } else {
            (t - 1) as f64 * k as f64 / (n - 1) as f64
        };
        let i = (x.floor() as usize).min(t.saturating_sub(2));
        let f = (x - i as f64).min(1.0);
        if t == 1 {
            joints[(0, c)]
        } else {
            (1.0 - f) * joints[(i, c)] + f * joints[(i + 1, c)]
        }
    })
}

/// The paper's M symbols (Section 4.2.3, "mapped into a set of M angles"): each angle goes to
/// the nearest of `m` levels evenly spaced from `lo` to `hi`, both included (level `k` is
/// [`level_angle`]`(k, ..)`), so that the extreme demonstrated angles are reproducible
/// exactly. Angles outside `[lo, hi]` go to the end levels, NaN to level 0; a range that is
/// empty or not finite (`!(hi > lo)`) puts every angle in the middle level `(m - 1) / 2`.
/// `m = 0` gives no symbols (an empty vector).
pub fn quantize(angles: ArrayView1<f64>, m: usize, lo: f64, hi: f64) -> Vec<usize> {
    if m == 0 {
        return Vec::new();
    }
    let top = (m - 1) as f64;
    let usable = hi > lo && lo.is_finite() && hi.is_finite();
    angles
        .iter()
        .map(|&a| {
            if !usable {
                (m - 1) / 2
            } else {
                // `as` saturates: NaN becomes 0.
                (((a - lo) / (hi - lo) * top).round().clamp(0.0, top)) as usize
            }
        })
        .collect()
}

/// The angle of symbol `symbol` of [`quantize`] with `m` levels on `[lo, hi]`: `lo + symbol ·
/// (hi − lo) / (m − 1)`, the midpoint `(lo + hi) / 2` when `m == 1` (or the range is empty),
/// clamped to the last level for a symbol beyond it.
pub fn level_angle(symbol: usize, m: usize, lo: f64, hi: f64) -> f64 {
    if m <= 1 || hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        return 0.5 * (lo + hi);
    }
    let k = symbol.min(m - 1) as f64;
    lo + k * (hi - lo) / (m - 1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{Array1, array};

    #[test]
    fn segment_points_include_both_ends() {
        let x = Array2::from_shape_fn((61, 1), |(i, _)| i as f64);
        let p = segment_points(x.view(), 7);
        assert_eq!(
            p.column(0).to_vec(),
            vec![0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
        );
        assert_eq!(segment_points(x.view(), 1)[(0, 0)], 30.0);
        assert_eq!(segment_points(x.view(), 0).nrows(), 0);
        let one = array![[2.0, 3.0]];
        assert_eq!(
            segment_points(one.view(), 3),
            array![[2.0, 3.0], [2.0, 3.0], [2.0, 3.0]]
        );
    }

    #[test]
    fn quantize_maps_to_nearest_level() {
        let a = Array1::from(vec![-1.0, 0.0, 0.1, 0.24, 0.26, 1.0, 2.0, f64::NAN]);
        let s = quantize(a.view(), 5, 0.0, 1.0);
        assert_eq!(s, vec![0, 0, 0, 1, 1, 4, 4, 0]);
        assert_eq!(quantize(a.view(), 5, 1.0, 1.0), vec![2; 8]);
        assert!(quantize(a.view(), 0, 0.0, 1.0).is_empty());
        for k in 0..5 {
            let angle = level_angle(k, 5, -0.5, 1.5);
            assert_eq!(
                quantize(Array1::from(vec![angle]).view(), 5, -0.5, 1.5),
                vec![k]
            );
        }
        assert_eq!(level_angle(9, 5, 0.0, 1.0), 1.0);
        assert_eq!(level_angle(0, 1, 0.0, 1.0), 0.5);
    }
}
