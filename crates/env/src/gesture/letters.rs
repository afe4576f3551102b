//! The four stylized capital letters of the paper's gesture task (Fig. 5), as pen paths in a
//! unit drawing square.
//!
//! Coordinates are `[u, v]` with `u` to the right and `v` up as the demonstrator sees the
//! letter, both in `[-1, 1]`; [`DrawingPlane`](super::DrawingPlane) maps them into the world.
//! Each letter is one continuous path made of strokes; the pen comes to rest at every stroke
//! end (the corners and cusps, where a human hand stops too).

use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

use crate::EnvError;

/// Points per unit of path length in [`letter_strokes`]: the curved strokes are polylines with
/// a vertex every 0.02 units (2 mm at [`LETTER_HEIGHT`](super::LETTER_HEIGHT)), far finer
/// than the knots the demonstrator places on them ([`KNOT_SPACING`](super::KNOT_SPACING)).
pub const PATH_RESOLUTION: f64 = 50.0;

/// One of the paper's four stylized letters.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub enum Letter {
    /// A: up-stroke, down-stroke, back up the right leg, the bar.
    A,
    /// B: the stem upward, then the upper and the lower bowl.
    B,
    /// C: a single arc, counter-clockwise from the upper right to the lower right.
    C,
    /// D: the stem downward, then the bowl from the bottom back up to the top.
    D,
}

impl Letter {
    /// The four letters, in the paper's order.
    pub const ALL: [Letter; 4] = [Letter::A, Letter::B, Letter::C, Letter::D];

    /// 0 for A … 3 for D.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The letter with this index (0..4).
    pub fn from_index(index: usize) -> Option<Letter> {
        Self::ALL.get(index).copied()
    }

    /// The letter for `A`…`D` (either case).
    pub fn from_char(c: char) -> Option<Letter> {
        match c.to_ascii_uppercase() {
            'A' => Some(Letter::A),
            'B' => Some(Letter::B),
            'C' => Some(Letter::C),
            'D' => Some(Letter::D),
            _ => None,
        }
    }

    /// The capital letter.
    pub fn as_char(self) -> char {
        ['A', 'B', 'C', 'D'][self.index()]
    }
}

impl fmt::Display for Letter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.as_char())
    }
}

impl FromStr for Letter {
    type Err = EnvError;

    /// `"A"`…`"D"` (either case, surrounding spaces ignored).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        let mut chars = t.chars();
        match (chars.next(), chars.next()) {
            (Some(c), None) => Letter::from_char(c),
            _ => None,
        }
        .ok_or_else(|| EnvError::Option {
            name: "letter",
            value: s.to_string(),
            allowed: "one of A, B, C, D".into(),
        })
    }
}

/// The strokes of `letter`: each a polyline in the unit square, the next starting where the
/// previous ended. The pen stops at every stroke end.
///
/// The designs (chosen so that the four letters' four joint trajectories differ in their
/// time course, not only in their shape: `tests/gesture.rs::letters_are_told_apart`):
/// - **A** from the bottom left: up to the apex, down to the bottom right, back up the right
///   leg to the bar's height, then the bar leftward to the left leg.
/// - **B** from the bottom of the stem: up the stem, then the upper bowl clockwise back to the
///   stem's middle, then the (wider) lower bowl clockwise to the bottom.
/// - **C** one arc of an ellipse, counter-clockwise from 50° (upper right) to 310°.
/// - **D** from the top of the stem: down the stem, then the bowl counter-clockwise from the
///   bottom through the right back to the top (so that D runs opposite to B in height).
pub fn letter_strokes(letter: Letter) -> Vec<Vec<[f64; 2]>> {
    match letter {
        Letter::A => {
            let (foot, bar) = (0.75, -0.25);
            // Where the bar meets the legs: the legs run from (±foot, -1) to (0, 1).
            let bar_u = foot * (1.0 - bar) / 2.0;
            vec![
                line([-foot, -1.0], [0.0, 1.0]),
                line([0.0, 1.0], [foot, -1.0]),
                line([foot, -1.0], [bar_u, bar]),
                line([bar_u, bar], [-bar_u, bar]),
            ]
        }
        Letter::B => {
            let stem = -0.6;
            vec![
                line([stem, -1.0], [stem, 1.0]),
                // Half-ellipses right of the stem, from their top to their bottom.
                arc([stem, 0.5], [1.1, 0.5], PI / 2.0, -PI / 2.0),
                arc([stem, -0.5], [1.3, 0.5], PI / 2.0, -PI / 2.0),
            ]
        }
        Letter::C => vec![arc(
            [0.1, 0.0],
            [0.8, 1.0],
            50f64.to_radians(),
            310f64.to_radians(),
        )],
        Letter::D => {
            let stem = -0.6;
            vec![
                line([stem, 1.0], [stem, -1.0]),
                arc([stem, 0.0], [1.3, 1.0], -PI / 2.0, PI / 2.0),
            ]
        }
    }
}

/// The letter's pen path: its [`letter_strokes`] joined into one continuous polyline (the
/// shared point between two strokes appears once).
pub fn letter_path(letter: Letter) -> Vec<[f64; 2]> {
    let mut path: Vec<[f64; 2]> = Vec::new();
    for stroke in letter_strokes(letter) {
        let skip = usize::from(!path.is_empty());
        path.extend(stroke.into_iter().skip(skip));
    }
    path
}

/// Length of a polyline.
pub(crate) fn polyline_length(points: &[[f64; 2]]) -> f64 {
    points.windows(2).map(|w| dist(w[0], w[1])).sum()
}

/// The point at arc length `s` along a polyline (clamped to its ends).
pub(crate) fn point_at_length(points: &[[f64; 2]], s: f64) -> [f64; 2] {
    let mut left = s.max(0.0);
    for w in points.windows(2) {
        let d = dist(w[0], w[1]);
        if left <= d && d > 0.0 {
            let f = left / d;
            return [
                w[0][0] + f * (w[1][0] - w[0][0]),
                w[0][1] + f * (w[1][1] - w[0][1]),
            ];
        }
        left -= d;
    }
    points.last().copied().unwrap_or([0.0, 0.0])
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// A straight stroke with vertices at [`PATH_RESOLUTION`].
fn line(from: [f64; 2], to: [f64; 2]) -> Vec<[f64; 2]> {
    let n = ((dist(from, to) * PATH_RESOLUTION).ceil() as usize).max(1);
    (0..=n)
        .map(|k| {
            let f = k as f64 / n as f64;
            [
                from[0] + f * (to[0] - from[0]),
                from[1] + f * (to[1] - from[1]),
            ]
        })
        .collect()
}

/// An arc of the ellipse with `centre` and semi-axes `radii` from angle `a0` to `a1` (rad,
/// from +u toward +v), vertices at about [`PATH_RESOLUTION`].
fn arc(centre: [f64; 2], radii: [f64; 2], a0: f64, a1: f64) -> Vec<[f64; 2]> {
    let approx_len = (a1 - a0).abs() * radii[0].max(radii[1]);
    let n = ((approx_len * PATH_RESOLUTION).ceil() as usize).max(2);
    (0..=n)
        .map(|k| {
            let a = a0 + (a1 - a0) * k as f64 / n as f64;
            [
                centre[0] + radii[0] * a.cos(),
                centre[1] + radii[1] * a.sin(),
            ]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_continuous_and_inside_the_square() {
        for letter in Letter::ALL {
            let strokes = letter_strokes(letter);
            for w in strokes.windows(2) {
                let (end, start) = (w[0].last().unwrap(), w[1][0]);
                assert!(dist(*end, start) < 1e-12, "{letter}: strokes do not join");
            }
            for p in letter_path(letter) {
                assert!(p[0].abs() <= 1.0 && p[1].abs() <= 1.0, "{letter}: {p:?}");
            }
            let path = letter_path(letter);
            for w in path.windows(2) {
                assert!(dist(w[0], w[1]) <= 1.5 / PATH_RESOLUTION, "{letter}: gap");
            }
        }
    }

    #[test]
    fn letters_parse() {
        for l in Letter::ALL {
            assert_eq!(l.to_string().parse::<Letter>().unwrap(), l);
            assert_eq!(Letter::from_index(l.index()), Some(l));
        }
        assert_eq!(" b ".parse::<Letter>().unwrap(), Letter::B);
        assert!("E".parse::<Letter>().is_err());
        assert!("AB".parse::<Letter>().is_err());
        assert!("".parse::<Letter>().is_err());
    }

    #[test]
    fn point_at_length_walks_the_path() {
        let p = line([0.0, 0.0], [1.0, 0.0]);
        assert!((point_at_length(&p, 0.25)[0] - 0.25).abs() < 1e-12);
        assert_eq!(point_at_length(&p, 5.0), [1.0, 0.0]);
        assert!((polyline_length(&p) - 1.0).abs() < 1e-12);
    }
}
