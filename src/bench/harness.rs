//! The one way every suite times the things it compares: warm-up rounds, then blocks
//! in which each thing gives one sample, in an order that rotates block by block, so a
//! slow spell of a shared machine falls on all of them alike and none is always first
//! after another's traces in the caches. Per thing: the median and the spread over
//! blocks; per block: the ratio against a baseline.

use std::convert::Infallible;

use serde::Serialize;

use crate::headless::median;

/// How a suite samples what it compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Harness {
    /// Rounds of one sample of every thing, in the same rotating order, not kept.
    pub warmup: usize,
    /// Blocks kept: each thing gives one sample per block (at least one block runs).
    pub blocks: usize,
}

/// The order of block `block` of `things` things: `0..things` rotated left by
/// `block mod things`, so every thing takes every place once in `things` blocks.
pub fn block_order(things: usize, block: usize) -> impl Iterator<Item = usize> {
    (0..things).map(move |i| (i + block) % things)
}

impl Harness {
    /// Samples things `0..things` through `sample`: `warmup` rounds thrown away, then
    /// `blocks` blocks kept, each calling `sample(k)` once per thing in
    /// [`block_order`]. The first error stops the run.
    pub fn run<T, E>(
        &self,
        things: usize,
        mut sample: impl FnMut(usize) -> Result<T, E>,
    ) -> Result<Blocks<T>, E> {
        for round in 0..self.warmup {
            for k in block_order(things, round) {
                sample(k)?;
            }
        }
        let blocks = self.blocks.max(1);
        let mut per: Vec<Vec<T>> = (0..things).map(|_| Vec::with_capacity(blocks)).collect();
        for block in 0..blocks {
            // Warm-up rounds took the first orders: blocks go on rotating from there.
            for k in block_order(things, self.warmup + block) {
                per[k].push(sample(k)?);
            }
        }
        Ok(Blocks { per })
    }

    /// [`Harness::run`] for samples that cannot fail.
    pub fn run_plain<T>(&self, things: usize, mut sample: impl FnMut(usize) -> T) -> Blocks<T> {
        match self.run::<T, Infallible>(things, |k| Ok(sample(k))) {
            Ok(blocks) => blocks,
            Err(never) => match never {},
        }
    }
}

/// Every thing's samples, one per block, in block order.
#[derive(Clone, Debug, PartialEq)]
pub struct Blocks<T> {
    per: Vec<Vec<T>>,
}

impl<T> Blocks<T> {
    /// Blocks from samples already taken, per thing (for tests and reuse).
    pub fn from_samples(per: Vec<Vec<T>>) -> Self {
        Self { per }
    }

    /// Thing `k`'s samples, one per block.
    pub fn of(&self, k: usize) -> &[T] {
        &self.per[k]
    }

    /// How many things were sampled.
    pub fn things(&self) -> usize {
        self.per.len()
    }

    /// One value of every sample, e.g. one column of a sample that holds several.
    pub fn map<U>(&self, f: impl Fn(&T) -> U) -> Blocks<U> {
        Blocks {
            per: self
                .per
                .iter()
                .map(|s| s.iter().map(&f).collect())
                .collect(),
        }
    }
}

impl Blocks<f64> {
    /// Median over blocks of thing `k` (NaN without samples).
    pub fn median(&self, k: usize) -> f64 {
        median(&self.per[k])
    }

    /// Smallest, median and largest sample of thing `k`.
    pub fn spread(&self, k: usize) -> Spread {
        Spread::of(&self.per[k])
    }

    /// Per block, thing `k`'s sample over `base`'s in the same block.
    pub fn ratios(&self, k: usize, base: usize) -> Vec<f64> {
        let (a, b) = (&self.per[k], &self.per[base]);
        a.iter().zip(b).map(|(a, b)| a / b).collect()
    }

    /// The spread of [`Blocks::ratios`].
    pub fn ratio(&self, k: usize, base: usize) -> Spread {
        Spread::of(&self.ratios(k, base))
    }
}

/// Smallest, median and largest of some values (NaN each when none is finite).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    /// Smallest finite value.
    pub min: f64,
    /// Median of the finite values.
    pub median: f64,
    /// Largest finite value.
    pub max: f64,
}

impl Spread {
    /// The spread of the finite `values`: a block whose baseline measured 0 gives an
    /// infinite ratio, which says nothing about the others.
    pub fn of(values: &[f64]) -> Self {
        let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        if finite.is_empty() {
            return Self {
                min: f64::NAN,
                median: f64::NAN,
                max: f64::NAN,
            };
        }
        Self {
            min: finite.iter().copied().fold(f64::INFINITY, f64::min),
            median: median(&finite),
            max: finite.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }

    /// `median (min–max)` with `decimals` decimals, or `—` when nothing was measured.
    pub fn text(&self, decimals: usize) -> String {
        if self.median.is_nan() {
            return "—".into();
        }
        let d = decimals;
        format!("{:.d$} ({:.d$}–{:.d$})", self.median, self.min, self.max)
    }

    /// A ratio's spread as `1.23× (1.10–1.40)`, or `—` when nothing was measured.
    pub fn times(&self, decimals: usize) -> String {
        if self.median.is_nan() {
            return "—".into();
        }
        let d = decimals;
        format!("{:.d$}× ({:.d$}–{:.d$})", self.median, self.min, self.max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_rotate_the_order_and_warm_up_is_not_kept() {
        let mut calls = Vec::new();
        let h = Harness {
            warmup: 1,
            blocks: 3,
        };
        let blocks = h.run_plain(3, |k| {
            calls.push(k);
            calls.len() as f64
        });
        assert_eq!(
            calls,
            [0, 1, 2, 1, 2, 0, 2, 0, 1, 0, 1, 2],
            "the warm-up round, then blocks rotating on from it"
        );
        // Thing 0 ran 6th, 8th and 10th (the warm-up's call is not kept).
        assert_eq!(blocks.of(0), [6.0, 8.0, 10.0]);
        assert_eq!(blocks.of(1), [4.0, 9.0, 11.0]);
        assert_eq!(blocks.things(), 3);
        let never = h.run_plain(0, |_| 1.0);
        assert_eq!(never.things(), 0, "nothing to compare runs nothing");
    }

    #[test]
    fn every_thing_takes_every_place_once_in_as_many_blocks() {
        for n in 1..6 {
            for place in 0..n {
                let mut seen: Vec<usize> = (0..n)
                    .map(|b| block_order(n, b).nth(place).unwrap())
                    .collect();
                seen.sort_unstable();
                assert_eq!(seen, (0..n).collect::<Vec<_>>(), "n {n} place {place}");
            }
        }
    }

    #[test]
    fn an_error_stops_the_run() {
        let h = Harness {
            warmup: 0,
            blocks: 4,
        };
        let mut calls = 0;
        let out = h.run(2, |k| {
            calls += 1;
            if calls == 3 { Err("broke") } else { Ok(k) }
        });
        assert_eq!(out, Err("broke"));
        assert_eq!(calls, 3);
    }

    #[test]
    fn medians_spreads_and_ratios_are_per_block() {
        // A machine that slows down by half in the last two blocks: every block's
        // ratio still sees thing 1 at 0.9 of thing 0.
        let b = Blocks::from_samples(vec![
            vec![100.0, 100.0, 150.0, 150.0, 100.0],
            vec![90.0, 90.0, 135.0, 135.0, 90.0],
        ]);
        assert_eq!(b.median(0), 100.0);
        assert_eq!(
            b.spread(1),
            Spread {
                min: 90.0,
                median: 90.0,
                max: 135.0
            }
        );
        let r = b.ratio(1, 0);
        assert!(
            (r.min - 0.9).abs() < 1e-12 && (r.max - 0.9).abs() < 1e-12,
            "{r:?}"
        );
        assert_eq!(b.ratios(0, 0), [1.0; 5]);
        let doubled = b.map(|v| v * 2.0);
        assert_eq!(doubled.of(0)[0], 200.0);
    }

    #[test]
    fn spreads_skip_non_finite_values() {
        let s = Spread::of(&[3.0, f64::INFINITY, 1.0, f64::NAN, 2.0]);
        assert_eq!(
            s,
            Spread {
                min: 1.0,
                median: 2.0,
                max: 3.0
            }
        );
        assert!(Spread::of(&[]).median.is_nan());
        assert_eq!(Spread::of(&[]).text(2), "—");
        assert_eq!(s.text(1), "2.0 (1.0–3.0)");
        assert_eq!(s.times(2), "2.00× (1.00–3.00)");
    }
}
