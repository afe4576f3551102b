//! The Viterbi algorithm (Rabiner 1989, Section III-B), in log space, and the jointly most
//! likely state and symbol sequence that the paper reproduces gestures from.

use crate::error::{HmmError, Result};
use crate::model::DiscreteHmm;
use crate::sample::Generated;

impl DiscreteHmm {
    /// The most likely state path q* = argmax_q P(q, O | λ) and its log-probability
    /// ln P(q*, O | λ). Ties go to the lowest state index (as NumPy's `argmax`). For an
    /// impossible sequence the log-probability is `-inf` and the path is all zeros.
    ///
    /// # Errors
    /// [`HmmError::EmptySequence`], [`HmmError::SymbolOutOfRange`].
    pub fn viterbi(&self, seq: &[usize]) -> Result<(Vec<usize>, f64)> {
        self.check_sequence(seq, 0)?;
        let n = self.n_states();
        let logs = self.logs();
        let log_b = |o: usize| &logs.emission_by_symbol[o * n..(o + 1) * n];
        Ok(best_path(self, seq.len(), |t| log_b(seq[t])))
    }

    /// The jointly most likely state and symbol sequence of length `len`,
    /// argmax over (q, O) of P(q, O | λ): what the paper uses to reproduce a gesture.
    ///
    /// Given the states, the best symbol of each state is its most likely one, independently
    /// of the rest; so this is Viterbi with b_j(o_t) replaced by max_k b_j(k), followed by the
    /// most likely symbol of each state on the path. Ties go to the lowest index.
    ///
    /// # Errors
    /// [`HmmError::ZeroLength`] if `len` is 0.
    pub fn most_likely_sequence(&self, len: usize) -> Result<Generated> {
        if len == 0 {
            return Err(HmmError::ZeroLength);
        }
        let (n, m) = (self.n_states(), self.n_symbols());
        // Best symbol of each state and its log-probability.
        let (best_symbol, best_log_b): (Vec<usize>, Vec<f64>) = (0..n)
            .map(|i| {
                let row = &self.emission()[i * m..(i + 1) * m];
                let k = argmax(row);
                (k, row[k].ln())
            })
            .unzip();
        let (states, log_probability) = best_path(self, len, |_| &best_log_b);
        let symbols = states.iter().map(|&q| best_symbol[q]).collect();
        Ok(Generated {
            states,
            symbols,
            log_probability,
        })
    }

    /// ln P(q, O | λ) of a state path and a symbol sequence of the same length.
    ///
    /// # Errors
    /// [`HmmError::EmptySequence`], [`HmmError::SymbolOutOfRange`],
    /// [`HmmError::StateOutOfRange`], [`HmmError::LengthMismatch`].
    pub fn joint_log_probability(&self, states: &[usize], symbols: &[usize]) -> Result<f64> {
        self.check_sequence(symbols, 0)?;
        if states.len() != symbols.len() {
            return Err(HmmError::LengthMismatch {
                states: states.len(),
                symbols: symbols.len(),
            });
        }
        let n = self.n_states();
        if let Some(position) = states.iter().position(|&q| q >= n) {
            return Err(HmmError::StateOutOfRange {
                position,
                state: states[position],
                n_states: n,
            });
        }
        let logs = self.logs();
        let log_b = |q: usize, o: usize| logs.emission_by_symbol[o * n + q];
        let mut lp = logs.initial[states[0]] + log_b(states[0], symbols[0]);
        for t in 1..states.len() {
            lp += logs.transition_t[states[t] * n + states[t - 1]] + log_b(states[t], symbols[t]);
        }
        Ok(lp)
    }
}

/// Max-product recursion over `len` steps with per-step log emission weights `log_b(t)`
/// (length `n_states`); returns the best path and its log-probability.
fn best_path<'a>(
    m: &DiscreteHmm,
    len: usize,
    log_b: impl Fn(usize) -> &'a [f64],
) -> (Vec<usize>, f64) {
    let n = m.n_states();
    let logs = m.logs();
    let mut delta: Vec<f64> = logs
        .initial
        .iter()
        .zip(log_b(0))
        .map(|(p, b)| p + b)
        .collect();
    let mut next = vec![0.0; n];
    let mut psi = vec![0usize; len * n];
    for t in 1..len {
        let b = log_b(t);
        for j in 0..n {
            let col = &logs.transition_t[j * n..(j + 1) * n];
            let (mut best, mut arg) = (f64::NEG_INFINITY, 0);
            for (i, (&d, &a)) in delta.iter().zip(col).enumerate() {
                let v = d + a;
                if v > best {
                    best = v;
                    arg = i;
                }
            }
            next[j] = best + b[j];
            psi[t * n + j] = arg;
        }
        std::mem::swap(&mut delta, &mut next);
    }
    let last = argmax(&delta);
    let log_probability = delta[last];
    let mut path = vec![0; len];
    path[len - 1] = last;
    for t in (1..len).rev() {
        path[t - 1] = psi[t * n + path[t]];
    }
    if log_probability == f64::NEG_INFINITY {
        path.fill(0);
    }
    (path, log_probability)
}

/// Index of the first maximum (NaN-free input); 0 if all are `-inf`.
fn argmax(v: &[f64]) -> usize {
    let mut arg = 0;
    for (i, &x) in v.iter().enumerate() {
        if x > v[arg] {
            arg = i;
        }
    }
    arg
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> DiscreteHmm {
        DiscreteHmm::new(
            vec![0.6, 0.4],
            vec![vec![0.7, 0.3], vec![0.4, 0.6]],
            vec![vec![0.5, 0.4, 0.1], vec![0.1, 0.3, 0.6]],
        )
        .unwrap()
    }

    #[test]
    fn viterbi_log_probability_is_the_joint_probability_of_its_path() {
        let m = model();
        let seq = [0, 0, 2, 2, 1, 0];
        let (path, lp) = m.viterbi(&seq).unwrap();
        assert!((m.joint_log_probability(&path, &seq).unwrap() - lp).abs() < 1e-12);
        // Brute force over all 64 paths (checked with a Python one-liner) gives this path.
        assert_eq!(path, [0, 0, 1, 1, 0, 0]);
        assert!(lp <= m.log_likelihood(&seq).unwrap());
    }

    #[test]
    fn viterbi_of_an_impossible_sequence() {
        let m = DiscreteHmm::new(
            vec![1.0, 0.0],
            vec![vec![0.0, 1.0], vec![0.0, 1.0]],
            vec![vec![1.0, 0.0], vec![0.0, 1.0]],
        )
        .unwrap();
        assert_eq!(m.viterbi(&[0, 0]).unwrap(), (vec![0, 0], f64::NEG_INFINITY));
        assert_eq!(m.viterbi(&[0, 1, 1]).unwrap(), (vec![0, 1, 1], 0.0));
    }

    #[test]
    fn most_likely_sequence_of_a_deterministic_chain() {
        // 0 → 1 → 2 → 2 …, state i emits symbol 2 − i most of the time.
        let m = DiscreteHmm::new(
            vec![1.0, 0.0, 0.0],
            vec![
                vec![0.1, 0.9, 0.0],
                vec![0.0, 0.1, 0.9],
                vec![0.0, 0.0, 1.0],
            ],
            vec![
                vec![0.1, 0.1, 0.8],
                vec![0.2, 0.7, 0.1],
                vec![0.6, 0.3, 0.1],
            ],
        )
        .unwrap();
        let g = m.most_likely_sequence(5).unwrap();
        assert_eq!(g.states, [0, 1, 2, 2, 2]);
        assert_eq!(g.symbols, [2, 1, 0, 0, 0]);
        let lp = m.joint_log_probability(&g.states, &g.symbols).unwrap();
        assert!((lp - g.log_probability).abs() < 1e-12);
        assert_eq!(m.most_likely_sequence(0), Err(HmmError::ZeroLength));
    }

    #[test]
    fn joint_log_probability_checks_its_input() {
        let m = model();
        assert_eq!(
            m.joint_log_probability(&[0], &[0, 1]),
            Err(HmmError::LengthMismatch {
                states: 1,
                symbols: 2
            })
        );
        assert_eq!(
            m.joint_log_probability(&[0, 2], &[0, 1]),
            Err(HmmError::StateOutOfRange {
                position: 1,
                state: 2,
                n_states: 2
            })
        );
        assert!(m.viterbi(&[]).is_err());
        assert!(m.viterbi(&[3]).is_err());
    }
}
