//! What tasks and limits see at one tick: the configuration, the joint limits, the step and the
//! frames of the sites they refer to (computed once per tick by the solver).

use nalgebra::Vector3;

use crate::error::IkError;
use crate::kinematics::{Kinematics, SiteFrame};

/// The frames of a fixed list of sites at the current configuration.
#[derive(Debug, Clone, Default)]
pub struct Frames {
    sites: Vec<usize>,
    frames: Vec<SiteFrame>,
}

impl Frames {
    /// An empty set for the given sites (duplicates are removed, order kept).
    pub(crate) fn for_sites(sites: impl IntoIterator<Item = usize>) -> Self {
        let mut unique = Vec::new();
        for s in sites {
            if !unique.contains(&s) {
                unique.push(s);
            }
        }
        Self {
            sites: unique,
            frames: Vec::new(),
        }
    }

    /// Recomputes every frame at `q` (already validated), checking each frame's shape.
    pub(crate) fn update<K: Kinematics + ?Sized>(
        &mut self,
        kin: &mut K,
        q: &[f64],
    ) -> Result<(), IkError> {
        // The storage is kept from tick to tick (and rebuilt for another chain's length).
        if self.frames.len() != self.sites.len()
            || self.frames.iter().any(|f| f.jac_pos.ncols() != q.len())
        {
            self.frames = self
                .sites
                .iter()
                .map(|_| SiteFrame::zeros(q.len()))
                .collect();
        }
        let computed = kin.frames_into(q, &self.sites, &mut self.frames);
        if let Err(e) = computed.and_then(|()| {
            self.frames
                .iter()
                .try_for_each(|frame| frame.validate(q.len()))
        }) {
            // No frame of this tick is trusted after a failure.
            self.frames.clear();
            return Err(e);
        }
        Ok(())
    }

    /// The frame of `site`, if it is one of the sites this set tracks and has been computed.
    pub fn get(&self, site: usize) -> Option<&SiteFrame> {
        let i = self.sites.iter().position(|&s| s == site)?;
        self.frames.get(i)
    }
}

/// The state of one tick, as handed to [`Task::evaluate`](crate::tasks::Task::evaluate) and
/// [`Limit::evaluate`](crate::limits::Limit::evaluate).
#[derive(Debug, Clone, Copy)]
pub struct State<'a> {
    /// Current configuration (rad).
    pub q: &'a [f64],
    /// Lower joint limits (rad).
    pub lower: &'a [f64],
    /// Upper joint limits (rad).
    pub upper: &'a [f64],
    /// Duration of the step (s): velocity limits allow `|Δq| ≤ v_max · dt`.
    pub dt: f64,
    /// Frames of the sites the tasks and limits refer to.
    pub frames: &'a Frames,
}

/// Largest distance (m) between a site position and its target, over all pairs.
pub(crate) fn position_residual<'a>(
    frames: &Frames,
    pairs: impl Iterator<Item = (usize, &'a Vector3<f64>)>,
) -> f64 {
    pairs
        .map(|(site, target)| {
            frames
                .get(site)
                .map_or(f64::INFINITY, |f| (f.position - target).norm())
        })
        .fold(0.0, f64::max)
}
