//! Differential IK. (Being written.)
