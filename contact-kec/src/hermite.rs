//! A C1 piecewise cubic Hermite interpolant with Bessel (local quadratic)
//! slopes, used for one branch of an equivalent profile between two jumps.
//! Local slopes mean a kink elsewhere never rings into this branch.

use std::sync::atomic::{AtomicUsize, Ordering};

use wheel_rail::hermite::{basis, basis_d1, basis_d2};

/// Piecewise cubic Hermite interpolant on strictly increasing knots.
pub(crate) struct HermiteBranch {
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) d: Vec<f64>,
    /// The interval of the last lookup, tried first by [`Self::interval`]
    /// (consecutive evaluations are close in s). Only a hint: the interval
    /// found is the binary search's whatever it holds, so a relaxed atomic
    /// shared by threads is enough.
    hint: AtomicUsize,
}

/// The knots, values and slopes (the search hint is no part of the value).
impl std::fmt::Debug for HermiteBranch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HermiteBranch")
            .field("x", &self.x)
            .field("y", &self.y)
            .field("d", &self.d)
            .finish()
    }
}

impl Clone for HermiteBranch {
    fn clone(&self) -> Self {
        Self {
            x: self.x.clone(),
            y: self.y.clone(),
            d: self.d.clone(),
            hint: AtomicUsize::new(self.hint.load(Ordering::Relaxed)),
        }
    }
}

impl HermiteBranch {
    /// Builds the interpolant; `x` strictly increasing, at least 2 points.
    pub(crate) fn new(x: Vec<f64>, y: Vec<f64>) -> Self {
        let n = x.len();
        debug_assert!(n >= 2 && y.len() == n);
        let mut d = vec![0.0; n];
        if n == 2 {
            let s = (y[1] - y[0]) / (x[1] - x[0]);
            d[0] = s;
            d[1] = s;
        } else {
            let h: Vec<f64> = (0..n - 1).map(|i| x[i + 1] - x[i]).collect();
            let del: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
            for i in 1..n - 1 {
                d[i] = (h[i] * del[i - 1] + h[i - 1] * del[i]) / (h[i - 1] + h[i]);
            }
            // Three-point one-sided end slopes (derivative of the end parabola).
            d[0] = del[0] + (del[0] - del[1]) * h[0] / (h[0] + h[1]);
            let m = n - 2;
            d[n - 1] = del[m] + (del[m] - del[m - 1]) * h[m] / (h[m] + h[m - 1]);
        }
        Self {
            x,
            y,
            d,
            hint: AtomicUsize::new(0),
        }
    }

    /// First knot.
    pub(crate) fn start(&self) -> f64 {
        self.x[0]
    }

    /// Last knot.
    pub(crate) fn end(&self) -> f64 {
        self.x[self.x.len() - 1]
    }

    /// Value, first and second derivative at `t`; linear extrapolation
    /// outside the knots. O(log n), no allocation.
    #[inline]
    pub(crate) fn eval(&self, t: f64) -> (f64, f64, f64) {
        let n = self.x.len();
        if t < self.x[0] {
            return (self.y[0] + self.d[0] * (t - self.x[0]), self.d[0], 0.0);
        }
        if t > self.x[n - 1] {
            return (
                self.y[n - 1] + self.d[n - 1] * (t - self.x[n - 1]),
                self.d[n - 1],
                0.0,
            );
        }
        let i = self.interval(t);
        let h = self.x[i + 1] - self.x[i];
        let u = (t - self.x[i]) / h;
        let (y0, y1, d0, d1) = (self.y[i], self.y[i + 1], self.d[i] * h, self.d[i + 1] * h);
        let [h00, h10, h01, h11] = basis(u);
        let v = h00 * y0 + h10 * d0 + h01 * y1 + h11 * d1;
        let [g00, g10, g01, g11] = basis_d1(u);
        let dv = g00 * y0 + g10 * d0 + g01 * y1 + g11 * d1;
        let [k00, k10, k01, k11] = basis_d2(u);
        let ddv = k00 * y0 + k10 * d0 + k01 * y1 + k11 * d1;
        (v, dv / h, ddv / (h * h))
    }
}

impl HermiteBranch {
    /// [`interval`] on the knots, trying the last lookup's interval and its
    /// neighbours before the binary search: the same index (the knots are
    /// strictly increasing, so the interval holding `t` is unique), O(1)
    /// for a slowly moving `t`.
    #[inline]
    pub(crate) fn interval(&self, t: f64) -> usize {
        let x = &self.x;
        let last = x.len().saturating_sub(2);
        let hint = self.hint.load(Ordering::Relaxed).min(last);
        // `i` is the answer iff x[i] <= t < x[i+1], with the clamps at both ends.
        let holds = |i: usize| (i == 0 || x[i] <= t) && (i == last || t < x[i + 1]);
        let i = if holds(hint) {
            hint
        } else if hint < last && holds(hint + 1) {
            hint + 1
        } else if hint > 0 && holds(hint - 1) {
            hint - 1
        } else {
            interval(x, t)
        };
        self.hint.store(i, Ordering::Relaxed);
        i
    }
}

/// Index `i` of the interval `[x[i], x[i+1]]` holding `t` (clamped), O(log n).
/// Kept out of line (the hinted [`HermiteBranch::interval`] rarely needs
/// it), so that the hinted search inlines into its callers.
#[cold]
#[inline(never)]
pub(crate) fn interval(x: &[f64], t: f64) -> usize {
    let n = x.len();
    x.partition_point(|&v| v <= t)
        .saturating_sub(1)
        .min(n.saturating_sub(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hinted interval equals the binary search's for any sequence of
    /// points (near, far, on knots, outside, NaN), whatever the hint holds.
    #[test]
    fn hinted_interval_equals_the_binary_search() {
        let x: Vec<f64> = (0..40).map(|i| (i as f64 * 0.37).powf(1.3)).collect();
        let b = HermiteBranch::new(x.clone(), x.iter().map(|v| v.sin()).collect());
        let mut ts: Vec<f64> = vec![-1.0, 0.0, f64::NAN, x[39], x[39] + 1.0, x[17], x[18]];
        ts.extend((0..500).map(|k| -0.5 + (k as f64 * 0.7).sin().abs() * (x[39] + 1.0)));
        ts.extend((0..300).map(|k| 3.0 + k as f64 * 1e-3));
        for &t in &ts {
            assert_eq!(b.interval(t), interval(&x, t), "t = {t}");
        }
    }

    #[test]
    fn reproduces_quadratic_exactly_and_is_c1() {
        // Bessel slopes are exact for parabolas, so the interpolant is too.
        let x: Vec<f64> = vec![0.0, 0.3, 0.7, 1.0, 1.6, 2.0];
        let y: Vec<f64> = x.iter().map(|t| 1.0 - 2.0 * t + 0.5 * t * t).collect();
        let b = HermiteBranch::new(x, y);
        for k in 0..=200 {
            let t = k as f64 * 0.01;
            let (v, dv, ddv) = b.eval(t);
            assert!((v - (1.0 - 2.0 * t + 0.5 * t * t)).abs() < 1e-13, "t={t}");
            assert!((dv - (-2.0 + t)).abs() < 1e-12, "t={t}");
            assert!((ddv - 1.0).abs() < 1e-9, "t={t} ddv={ddv}");
        }
    }
}
