//! A short vector kept inline, of any length up to a fixed capacity: the per-step read-outs
//! (joint angles, hand positions) of robots with any number of joints and hands, without an
//! allocation per step.

use std::fmt;
use std::ops::{Deref, DerefMut};

/// The most actuated joints an imitator may have: the read-outs of every step are kept inline
/// at this capacity (see [`InlineVec`]). Published humanoids have 25–45 (the DB humanoid 30);
/// a robot with more is refused with [`crate::SimError::BadElement`] when its scene loads.
pub const MAX_JOINTS: usize = 64;

/// One value per actuated joint, in joint order.
pub type JointValues = InlineVec<f64, MAX_JOINTS>;
/// One point per hand the robot has (right, then left).
pub type HandValues = InlineVec<[f64; 3], 2>;
/// For each hand the robot has, whether it touches each box.
pub type HandContacts = InlineVec<[bool; crate::N_BOXES], 2>;

/// Up to `N` values of `T`, stored inline (no allocation), read as a slice.
#[derive(Clone, Copy)]
pub struct InlineVec<T: Copy + Default, const N: usize> {
    len: usize,
    data: [T; N],
}

impl<T: Copy + Default, const N: usize> InlineVec<T, N> {
    /// `len` default values.
    ///
    /// # Panics
    /// If `len > N` (callers size it from a layout, which is checked against the capacity).
    pub fn with_len(len: usize) -> Self {
        assert!(len <= N, "{len} values do not fit in an InlineVec of {N}");
        InlineVec {
            len,
            data: [T::default(); N],
        }
    }

    /// A copy of `values`.
    ///
    /// # Panics
    /// If `values.len() > N`.
    pub fn from_slice(values: &[T]) -> Self {
        let mut v = Self::with_len(values.len());
        v.copy_from_slice(values);
        v
    }

    /// The values as a `Vec`.
    pub fn to_vec(&self) -> Vec<T> {
        self.deref().to_vec()
    }
}

impl<T: Copy + Default, const N: usize> Default for InlineVec<T, N> {
    fn default() -> Self {
        Self::with_len(0)
    }
}

impl<T: Copy + Default, const N: usize> Deref for InlineVec<T, N> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        &self.data[..self.len]
    }
}

impl<T: Copy + Default, const N: usize> DerefMut for InlineVec<T, N> {
    fn deref_mut(&mut self) -> &mut [T] {
        &mut self.data[..self.len]
    }
}

impl<T: Copy + Default + PartialEq, const N: usize> PartialEq for InlineVec<T, N> {
    fn eq(&self, other: &Self) -> bool {
        self.deref() == other.deref()
    }
}

impl<T: Copy + Default + fmt::Debug, const N: usize> fmt::Debug for InlineVec<T, N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

impl<T: Copy + Default, const N: usize, const M: usize> From<[T; M]> for InlineVec<T, N> {
    fn from(values: [T; M]) -> Self {
        Self::from_slice(&values)
    }
}

impl<T: Copy + Default + serde::Serialize, const N: usize> serde::Serialize for InlineVec<T, N> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.iter())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_as_the_slice_it_holds() {
        let mut v: InlineVec<f64, 4> = InlineVec::from_slice(&[1.0, 2.0]);
        assert_eq!(&*v, &[1.0, 2.0]);
        v[1] = 5.0;
        assert_eq!(v.to_vec(), vec![1.0, 5.0]);
        assert_eq!(v, InlineVec::from([1.0, 5.0]));
        assert_ne!(v, InlineVec::from([1.0, 5.0, 0.0]));
        assert_eq!(format!("{v:?}"), "[1.0, 5.0]");
    }

    #[test]
    #[should_panic(expected = "do not fit")]
    fn refuses_more_than_its_capacity() {
        let _ = InlineVec::<f64, 2>::from_slice(&[0.0; 3]);
    }
}
