//! imitgym-sim. (Being written.)
