//! Verdicts on a goal that respect noise: a ratio measured in blocks (see
//! [`super::harness`]) meets its goal only when its worst block does.

use std::fmt;

use serde::Serialize;

use super::harness::Spread;

/// Which way of a goal is good.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Better {
    /// A ratio at most the goal meets it (times).
    Lower,
    /// A ratio at least the goal meets it (speed-ups).
    Higher,
}

/// What the blocks say about a goal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Every block meets it, the worst one included.
    Met,
    /// Some blocks meet it and some do not: the spread straddles the goal.
    WithinNoise,
    /// No block meets it.
    Missed,
    /// No block gave a finite ratio.
    NotMeasured,
}

impl Verdict {
    /// Both goals: met only when both are, missed when either is.
    pub fn and(self, other: Self) -> Self {
        use Verdict::*;
        match (self, other) {
            (NotMeasured, _) | (_, NotMeasured) => NotMeasured,
            (Missed, _) | (_, Missed) => Missed,
            (WithinNoise, _) | (_, WithinNoise) => WithinNoise,
            (Met, Met) => Met,
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Verdict::Met => "met",
            Verdict::WithinNoise => "within noise",
            Verdict::Missed => "missed",
            Verdict::NotMeasured => "not measured",
        })
    }
}

/// The verdict of per-block `ratios` on `goal`: met only when the worst block meets it,
/// within noise when the blocks fall on both sides of it, missed when none meets it.
/// Non-finite ratios are left out; none left is [`Verdict::NotMeasured`].
pub fn verdict(ratios: &[f64], goal: f64, better: Better) -> Verdict {
    let s = Spread::of(ratios);
    if s.median.is_nan() {
        return Verdict::NotMeasured;
    }
    let (worst, best) = match better {
        Better::Lower => (s.max, s.min),
        Better::Higher => (s.min, s.max),
    };
    let meets = |r: f64| match better {
        Better::Lower => r <= goal,
        Better::Higher => r >= goal,
    };
    if meets(worst) {
        Verdict::Met
    } else if meets(best) {
        Verdict::WithinNoise
    } else {
        Verdict::Missed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lower_is_better_verdicts() {
        let goal = 2.0;
        let v = |r: &[f64]| verdict(r, goal, Better::Lower);
        assert_eq!(v(&[1.2, 1.5, 1.9]), Verdict::Met, "all below");
        assert_eq!(v(&[1.2, 2.0]), Verdict::Met, "the goal itself meets it");
        assert_eq!(v(&[1.5, 1.9, 2.3]), Verdict::WithinNoise, "straddles");
        assert_eq!(v(&[2.1, 2.5, 3.0]), Verdict::Missed, "all above");
        // The median alone would say met: the worst block decides.
        assert_eq!(v(&[1.0, 1.0, 1.0, 1.0, 2.5]), Verdict::WithinNoise);
    }

    #[test]
    fn higher_is_better_verdicts() {
        let v = |r: &[f64]| verdict(r, 1.0, Better::Higher);
        assert_eq!(v(&[1.1, 1.3]), Verdict::Met, "all above");
        assert_eq!(v(&[0.9, 1.2]), Verdict::WithinNoise, "straddles");
        assert_eq!(v(&[0.5, 0.99]), Verdict::Missed, "all below");
    }

    #[test]
    fn no_finite_ratio_is_not_measured() {
        assert_eq!(verdict(&[], 1.0, Better::Lower), Verdict::NotMeasured);
        assert_eq!(
            verdict(&[f64::NAN, f64::INFINITY], 1.0, Better::Higher),
            Verdict::NotMeasured
        );
        assert_eq!(
            verdict(&[f64::NAN, 0.5], 1.0, Better::Lower),
            Verdict::Met,
            "the finite ones decide"
        );
    }

    #[test]
    fn verdicts_combine_to_the_worse_and_print_as_words() {
        use Verdict::*;
        assert_eq!(Met.and(Met), Met);
        assert_eq!(Met.and(WithinNoise), WithinNoise);
        assert_eq!(WithinNoise.and(Missed), Missed);
        assert_eq!(Missed.and(NotMeasured), NotMeasured);
        let words: Vec<String> = [Met, WithinNoise, Missed, NotMeasured]
            .iter()
            .map(ToString::to_string)
            .collect();
        assert_eq!(words, ["met", "within noise", "missed", "not measured"]);
    }
}
