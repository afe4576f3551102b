//! ln of a long product of probabilities with few calls to `ln`.

/// Accumulates ln(x₁ · x₂ · …) for x in [0, 1] (probabilities, scaling factors): the factors are
/// multiplied, and the running product is moved into the logarithm only before it could
/// underflow. Tiny factors go to the logarithm directly. One `ln` per ~200 orders of magnitude
/// instead of one per factor; the rounding is that of the product, a few ulp per factor, as for
/// a sum of logarithms.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LogProduct {
    product: f64,
    log: f64,
}

/// Below this, a factor goes to the logarithm directly, so that `product · factor` stays
/// above [`FLUSH_BELOW`] · 1e-100 ≫ the smallest normal f64.
const DIRECT_BELOW: f64 = 1e-100;
/// Below this, the running product is moved into the logarithm.
const FLUSH_BELOW: f64 = 1e-150;

impl LogProduct {
    pub(crate) fn new() -> Self {
        Self {
            product: 1.0,
            log: 0.0,
        }
    }

    #[inline]
    pub(crate) fn push(&mut self, x: f64) {
        if x < DIRECT_BELOW {
            self.log += x.ln();
        } else {
            self.product *= x;
            if self.product < FLUSH_BELOW {
                self.log += self.product.ln();
                self.product = 1.0;
            }
        }
    }

    /// ln of the product so far; `-inf` once a factor was 0.
    #[inline]
    pub(crate) fn ln(&self) -> f64 {
        self.log + self.product.ln()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equals_the_sum_of_logs() {
        let xs: Vec<f64> = (1..5000)
            .map(|i| ((i * 7919) % 1000) as f64 / 1000.0 + 1e-3)
            .chain([1e-120, 3e-200, 0.5])
            .collect();
        let mut p = LogProduct::new();
        xs.iter().for_each(|&x| p.push(x));
        let direct: f64 = xs.iter().map(|x| x.ln()).sum();
        assert!(
            (p.ln() - direct).abs() < 1e-12 * direct.abs(),
            "{} {direct}",
            p.ln()
        );
    }

    #[test]
    fn zero_gives_minus_infinity() {
        let mut p = LogProduct::new();
        p.push(0.5);
        p.push(0.0);
        p.push(0.5);
        assert_eq!(p.ln(), f64::NEG_INFINITY);
        assert_eq!(LogProduct::new().ln(), 0.0);
    }
}
