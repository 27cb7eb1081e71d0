//! Statistics every benchmark reports: min, median and max over rounds, and comparisons that
//! say "within noise" when the spreads overlap instead of naming a winner.
//!
//! These machines are shared: the same benchmark varies severalfold minutes apart, so one
//! number per variant says little. Variants are measured in alternation (A B A B, see
//! [`alternate`]) so a slow patch of the machine hits both, and a ratio comes with its spread.

use std::fmt;
use std::time::Duration;

/// Min, median and max of a set of samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Spread {
    /// The smallest sample.
    pub min: f64,
    /// The median (the upper one of an even count).
    pub median: f64,
    /// The largest sample.
    pub max: f64,
}

impl Spread {
    /// The spread of `samples` (NaN-free; at least one).
    pub fn of(samples: &[f64]) -> Spread {
        assert!(!samples.is_empty(), "a spread needs samples");
        let mut v = samples.to_vec();
        v.sort_by(f64::total_cmp);
        Spread { min: v[0], median: v[v.len() / 2], max: v[v.len() - 1] }
    }

    /// The spread of durations, in milliseconds.
    pub fn of_ms(samples: &[Duration]) -> Spread {
        Spread::of(&samples.iter().map(|d| d.as_secs_f64() * 1e3).collect::<Vec<_>>())
    }

    /// Whether the two ranges share a value: no winner can be named.
    pub fn overlaps(&self, other: &Spread) -> bool {
        self.min <= other.max && other.min <= self.max
    }
}

impl fmt::Display for Spread {
    /// `median (min-max)`, to three significant figures.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} ({}-{})", sig3(self.median), sig3(self.min), sig3(self.max))
    }
}

/// `x` with three significant figures (no exponent for the magnitudes benchmarks print).
pub fn sig3(x: f64) -> String {
    let digits = if x == 0.0 { 0 } else { (2 - x.abs().log10().floor() as i32).max(0) as usize };
    format!("{x:.digits$}")
}

/// How much larger `slow` is than `fast` (the median ratio, with the range from the most
/// favourable to the least favourable pairing), or "within noise" when their spreads overlap.
pub fn ratio(fast: &Spread, slow: &Spread) -> String {
    if fast.overlaps(slow) {
        return format!("within noise ({} vs {})", fast, slow);
    }
    let r = |a: f64, b: f64| if a > 0.0 { b / a } else { f64::INFINITY };
    let (lo, mid, hi) = (r(fast.max, slow.min), r(fast.median, slow.median), r(fast.min, slow.max));
    format!("{}x ({}-{}x)", sig3(mid), sig3(lo.min(hi)), sig3(lo.max(hi)))
}

/// Runs `rounds` rounds, each calling every variant once in order (A B A B ...), and returns
/// each variant's samples.
pub fn alternate<T, E>(
    rounds: usize,
    variants: &mut [&mut dyn FnMut() -> Result<T, E>],
) -> Result<Vec<Vec<T>>, E> {
    let mut samples: Vec<Vec<T>> = variants.iter().map(|_| Vec::with_capacity(rounds)).collect();
    for _ in 0..rounds.max(1) {
        for (variant, out) in variants.iter_mut().zip(&mut samples) {
            out.push(variant()?);
        }
    }
    Ok(samples)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_of_unsorted_samples() {
        let s = Spread::of(&[3.0, 1.0, 2.0, 10.0]);
        assert_eq!((s.min, s.median, s.max), (1.0, 3.0, 10.0));
        assert_eq!(Spread::of(&[5.0]).to_string(), "5.00 (5.00-5.00)");
    }

    #[test]
    fn overlapping_spreads_are_within_noise_and_apart_ones_get_a_ratio() {
        let a = Spread { min: 1.0, median: 1.1, max: 1.3 };
        let b = Spread { min: 1.2, median: 1.5, max: 1.9 };
        assert!(ratio(&a, &b).starts_with("within noise"), "{}", ratio(&a, &b));
        let c = Spread { min: 2.0, median: 2.2, max: 2.6 };
        assert_eq!(ratio(&a, &c), "2.00x (1.54-2.60x)");
    }

    #[test]
    fn variants_alternate_within_each_round() {
        let order = std::cell::RefCell::new(Vec::new());
        let mut a = || -> Result<u8, ()> {
            order.borrow_mut().push('a');
            Ok(1)
        };
        let mut b = || -> Result<u8, ()> {
            order.borrow_mut().push('b');
            Ok(2)
        };
        let samples = alternate(3, &mut [&mut a, &mut b]).unwrap();
        assert_eq!(order.into_inner(), vec!['a', 'b', 'a', 'b', 'a', 'b']);
        assert_eq!(samples, vec![vec![1, 1, 1], vec![2, 2, 2]]);
    }
}
