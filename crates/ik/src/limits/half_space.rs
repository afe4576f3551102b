//! A linearised half-space for a site: keep the hand above the table top.

use nalgebra::{DMatrixViewMut, DVectorViewMut, Vector3};

use super::{Limit, Shape};
use crate::error::{IkError, check_finite, check_param};
use crate::state::State;

/// Keep the hand site 2 cm above the table top: the site sits at the end of the plate, and
/// 2 cm covers the plate's half-thickness plus the linearisation error of the steps (reaching
/// for targets 20 cm under the table, the real hand ate 0.8 mm into the margin at worst).
/// Measured by `tests/qp_properties.rs::hand_stays_above_the_table`.
pub const TABLE_MARGIN: f64 = 0.02;

/// Allow the site to cover 85 % of its remaining distance to the plane in one step, the
/// default of mink's `CollisionAvoidanceLimit`: the approach slows down before the plane,
/// which absorbs the linearisation error. Measured by
/// `tests/qp_properties.rs::hand_stays_above_the_table`.
pub const HALF_SPACE_GAIN: f64 = 0.85;

/// `n̂ · p(q + Δq) ≥ offset + margin`, linearised at `q`:
/// `−n̂ᵀ J_p Δq ≤ gain · (n̂ · p − offset − margin)`, with `n̂ = normal / |normal|`.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteHalfSpace {
    /// Site index in the [`Kinematics`](crate::Kinematics).
    pub site: usize,
    /// Outward normal of the allowed side (normalised on use).
    pub normal: Vector3<f64>,
    /// Plane offset along the unit normal (m): the plane is `n̂ · p = offset`.
    pub offset: f64,
    /// Distance kept from the plane (m), `>= 0`.
    pub margin: f64,
    /// Fraction of the remaining distance allowed per step, in `(0, 1]`.
    pub gain: f64,
}

impl SiteHalfSpace {
    /// Keep `site` above the horizontal plane `z = height` by [`TABLE_MARGIN`]: the z row of
    /// the site's Jacobian.
    pub fn above(site: usize, height: f64) -> Self {
        Self {
            site,
            normal: Vector3::z(),
            offset: height,
            margin: TABLE_MARGIN,
            gain: HALF_SPACE_GAIN,
        }
    }

    /// Signed distance (m) of `position` above the plane, minus the margin: `>= 0` is allowed.
    pub fn clearance(&self, position: &Vector3<f64>) -> f64 {
        self.normal.normalize().dot(position) - self.offset - self.margin
    }
}

impl Limit for SiteHalfSpace {
    fn validate(&self, _shape: &Shape<'_>) -> Result<(), IkError> {
        check_finite("SiteHalfSpace::normal", self.normal.as_slice())?;
        let norm = self.normal.norm();
        check_param(
            "SiteHalfSpace::normal norm",
            norm,
            norm > 1e-12,
            "a non-zero normal",
        )?;
        check_param(
            "SiteHalfSpace::offset",
            self.offset,
            self.offset.is_finite(),
            "finite",
        )?;
        check_param(
            "SiteHalfSpace::margin",
            self.margin,
            self.margin.is_finite() && self.margin >= 0.0,
            "margin >= 0",
        )?;
        check_param(
            "SiteHalfSpace::gain",
            self.gain,
            self.gain > 0.0 && self.gain <= 1.0,
            "gain in (0, 1]",
        )
    }

    fn site(&self) -> Option<usize> {
        Some(self.site)
    }

    fn rows(&self, _shape: &Shape<'_>) -> usize {
        1
    }

    fn pattern(&self, shape: &Shape<'_>) -> Vec<(usize, usize)> {
        (0..shape.dof).map(|j| (0, j)).collect()
    }

    fn evaluate(
        &self,
        state: &State<'_>,
        mut g: DMatrixViewMut<'_, f64>,
        mut h: DVectorViewMut<'_, f64>,
    ) {
        let Some(frame) = state.frames.get(self.site) else {
            // The solver computes the frame of every limit's site; unreachable. An inert row.
            g.fill(0.0);
            h[0] = 1.0;
            return;
        };
        let n = self.normal.normalize();
        // −nᵀ J into the row, by the product's own kernel (no temporary row).
        let mut row = g.rows_mut(0, 1);
        row.gemm(1.0, &n.transpose(), &frame.jac_pos, 0.0);
        row.neg_mut();
        h[0] = self.gain * self.clearance(&frame.position);
    }
}
