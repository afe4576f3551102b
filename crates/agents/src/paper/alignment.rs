//! Time alignment of a gesture's training examples before they are segmented
//! ([`TimeAlignment::Barycentre`](super::gesture::TimeAlignment::Barycentre)).
//!
//! The paper cuts every demonstration into N intervals of equal length of its own time. A
//! person's repetitions are paced unevenly (the benchmark's performer warps its schedule by
//! up to ±6 % of the letter at mid-letter, `imitgym_env::gesture::WARP_SPREAD`), so the n-th
//! point of one repetition is a little before a corner and that of another a little after;
//! the models' state means average them and the reproduction cuts the corner. Here the
//! drawings are first aligned to their common time warp: each drawing's normalised shape
//! ([`shape`]) is aligned to the shapes' DTW barycentre ([`dtw_barycentre`], the time warping
//! the env's score uses to build its template from the same demonstrations), and each drawing
//! is resampled along the barycentre's time. Segmenting the aligned drawings at equal
//! intervals then puts the same point of the letter at the same n in every example, and the
//! HMMs encode the letter rather than the spread of its pacing. Amplitude, speed and the
//! models are as the paper's; only the time axis of the training set is shared.

use imitgym_env::gesture::{SCORE_POINTS, dtw_barycentre, shape, warp_onto};
use ndarray::{Array2, ArrayView2};

use super::discretise::segment_points;

/// Points each drawing is resampled at for its alignment: the env score's 200
/// ([`SCORE_POINTS`]), one every 15 ms of a 3 s letter, far finer than any N the sweep tried
/// (N ≤ 20), so the alignment's whole-point steps do not show in the segmentation.
pub const ALIGNMENT_POINTS: usize = SCORE_POINTS;

/// The drawings (each T_i × C angles, cut to the drawing) aligned in time to their DTW
/// barycentre: each ([`ALIGNMENT_POINTS`] × C) holds at point k the mean of the drawing's
/// angles aligned to the barycentre's point k. `None` for no drawings, drawings with
/// different channels, or one that does not move.
pub fn align_drawings(drawings: &[ArrayView2<f64>]) -> Option<Vec<Array2<f64>>> {
    let shapes = drawings
        .iter()
        .map(|d| shape(*d, (0, d.nrows()), ALIGNMENT_POINTS))
        .collect::<Option<Vec<_>>>()?;
    let views: Vec<ArrayView2<f64>> = shapes.iter().map(|s| s.view()).collect();
    let (_, paths) = dtw_barycentre(&views)?;
    Some(
        drawings
            .iter()
            .zip(&paths)
            .map(|(d, path)| {
                warp_onto(
                    path,
                    segment_points(*d, ALIGNMENT_POINTS).view(),
                    ALIGNMENT_POINTS,
                )
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::Array2;

    /// A corner: channel 0 rises then holds, channel 1 holds then rises; the corner at
    /// `corner` (a share of the drawing).
    fn corner(samples: usize, corner: f64) -> Array2<f64> {
        Array2::from_shape_fn((samples, 2), |(i, c)| {
            let x = i as f64 / (samples - 1) as f64;
            let (a, b) = if x < corner {
                (x / corner, 0.0)
            } else {
                (1.0, (x - corner) / (1.0 - corner))
            };
            if c == 0 { a } else { b }
        })
    }

    #[test]
    fn aligned_drawings_put_the_corner_at_the_same_point() {
        // Two repetitions with the corner at 40 % and 60 % of their time: cut at equal
        // intervals of their own time, their middle points differ by a fifth of the range;
        // aligned, they agree.
        let early = corner(300, 0.4);
        let late = corner(260, 0.6);
        let own = |d: &Array2<f64>| segment_points(d.view(), 9);
        let gap =
            |p: &Array2<f64>, q: &Array2<f64>| (p - q).iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(gap(&own(&early), &own(&late)) > 0.15);
        let aligned = align_drawings(&[early.view(), late.view()]).unwrap();
        assert_eq!(aligned[0].dim(), (ALIGNMENT_POINTS, 2));
        let cut: Vec<Array2<f64>> = aligned
            .iter()
            .map(|a| segment_points(a.view(), 9))
            .collect();
        assert!(gap(&cut[0], &cut[1]) < 0.05, "{:?}", cut);
        // The ends stay where the drawings start and end.
        for a in &aligned {
            assert!(a[(0, 0)].abs() < 0.02 && (a[(ALIGNMENT_POINTS - 1, 1)] - 1.0).abs() < 0.02);
        }
    }

    #[test]
    fn one_drawing_is_its_own_barycentre_and_stillness_does_not_align() {
        let d = corner(300, 0.5);
        let aligned = align_drawings(&[d.view()]).unwrap();
        let own = segment_points(d.view(), ALIGNMENT_POINTS);
        let gap = (&aligned[0] - &own)
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        assert!(gap < 1e-9, "{gap}");
        let still = Array2::<f64>::zeros((100, 2));
        assert!(align_drawings(&[d.view(), still.view()]).is_none());
        assert!(align_drawings(&[]).is_none());
    }
}
