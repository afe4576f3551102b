//! The eight compass directions of a box's planar displacement, d(1..8) of the paper.

/// A compass direction in the table plane: d1 = +x (away from the robot), counter-clockwise
/// by 45° (d3 = +y, the robot's left; d5 = −x; d7 = −y).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Direction(u8);

impl Direction {
    /// All eight, d1..d8.
    pub const ALL: [Direction; 8] = [
        Direction(0),
        Direction(1),
        Direction(2),
        Direction(3),
        Direction(4),
        Direction(5),
        Direction(6),
        Direction(7),
    ];

    /// d(k) for k in 1..=8.
    pub fn from_number(k: u8) -> Option<Self> {
        (1..=8).contains(&k).then(|| Direction(k - 1))
    }

    /// The paper's number, 1..=8.
    pub fn number(self) -> u8 {
        self.0 + 1
    }

    /// 0..8, for indexing counters.
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// The unit vector (x, y).
    pub fn unit(self) -> [f64; 2] {
        let a = self.angle();
        [a.cos(), a.sin()]
    }

    /// The angle from +x, counter-clockwise (rad).
    pub fn angle(self) -> f64 {
        f64::from(self.0) * std::f64::consts::FRAC_PI_4
    }

    /// The signed angle (rad, counter-clockwise, in [−π, π]) from this direction to the planar
    /// displacement (dx, dy): how far a push in this direction drifted.
    pub fn deviation(self, dx: f64, dy: f64) -> f64 {
        let u = self.unit();
        (u[0] * dy - u[1] * dx).atan2(u[0] * dx + u[1] * dy)
    }

    /// The nearest compass direction of a planar displacement, `None` for a zero vector.
    pub fn of(dx: f64, dy: f64) -> Option<Self> {
        if !(dx.is_finite() && dy.is_finite()) || (dx == 0.0 && dy == 0.0) {
            return None;
        }
        let sector = (dy.atan2(dx) / std::f64::consts::FRAC_PI_4).round() as i64;
        Some(Direction(sector.rem_euclid(8) as u8))
    }
}

/// Serialised as the paper's number, 1..=8.
impl serde::Serialize for Direction {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(self.number())
    }
}

impl std::fmt::Display for Direction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const NAMES: [&str; 8] = ["+x", "+x+y", "+y", "-x+y", "-x", "-x-y", "-y", "+x-y"];
        write!(f, "d{} ({})", self.number(), NAMES[self.index()])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_direction_round_trips() {
        for d in Direction::ALL {
            let [x, y] = d.unit();
            assert_eq!(Direction::of(x, y), Some(d));
            // 20 degrees off still snaps back.
            let a = d.angle() + 0.35;
            assert_eq!(Direction::of(a.cos(), a.sin()), Some(d));
        }
        assert_eq!(Direction::of(0.0, 0.0), None);
        assert_eq!(Direction::from_number(9), None);
        assert_eq!(Direction::from_number(3).unwrap().unit()[1], 1.0);
    }
}
