//! Discrete hidden Markov models. (Being written.)
