//! Shadow mistakes by class: in shadow, at an edge, lit, by what the ray test says at
//! and around each sample.

use super::Sample;

/// Pixels of one class, and how many of them the map got wrong.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Tally {
    /// Pixels counted.
    pub pixels: usize,
    /// Of those, wrong.
    pub wrong: usize,
}

impl Tally {
    /// Share wrong, % (0 of none).
    pub fn percent(&self) -> f64 {
        100.0 * self.wrong as f64 / self.pixels.max(1) as f64
    }
}

/// Samples by what the ray test says around them: a map that is right on open floor and
/// wrong at every edge must not hide behind the floor's share of the pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Classes {
    /// In shadow by the ray test, and so is every sample next to it.
    pub shadowed: Tally,
    /// The ray test differs from that of some sample next to it: a shadow's edge.
    pub edge: Tally,
    /// Lit by the ray test, and so is every sample next to it.
    pub lit: Tally,
}

impl Classes {
    /// Every sample.
    pub fn all(&self) -> Tally {
        Tally {
            pixels: self.shadowed.pixels + self.edge.pixels + self.lit.pixels,
            wrong: self.shadowed.wrong + self.edge.wrong + self.lit.wrong,
        }
    }
}

/// Sorts `samples`, taken on a grid `step` pixels apart, into [`Classes`]: a sample is
/// an edge when one of its eight neighbours on the grid that was sampled too has the
/// other ray-test answer.
pub fn classify(samples: &[Sample], step: u32) -> Classes {
    let answers: std::collections::HashMap<(u32, u32), bool> =
        samples.iter().map(|s| ((s.x, s.y), s.lit)).collect();
    let step = step.max(1) as i64;
    let mut out = Classes::default();
    for s in samples {
        let differs = (-1..=1i64).any(|dy| {
            (-1..=1i64).any(|dx| {
                let (x, y) = (s.x as i64 + dx * step, s.y as i64 + dy * step);
                (x >= 0 && y >= 0)
                    && answers
                        .get(&(x as u32, y as u32))
                        .is_some_and(|&lit| lit != s.lit)
            })
        });
        let class = match (differs, s.lit) {
            (true, _) => &mut out.edge,
            (false, false) => &mut out.shadowed,
            (false, true) => &mut out.lit,
        };
        class.pixels += 1;
        class.wrong += usize::from(s.wrong());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: u32, y: u32, lit: bool, visibility: f64) -> Sample {
        Sample {
            x,
            y,
            visibility,
            lit,
        }
    }

    #[test]
    fn samples_next_to_the_other_answer_are_edges() {
        // A 4 × 1 strip on a grid 2 px apart: shadow, shadow | lit, lit. The two in the
        // middle are the edge; the map is wrong at one edge sample and one lit one.
        let samples = [
            at(0, 0, false, 0.0),
            at(2, 0, false, 1.0),
            at(4, 0, true, 1.0),
            at(6, 0, true, 0.2),
        ];
        let c = classify(&samples, 2);
        assert_eq!(
            c.shadowed,
            Tally {
                pixels: 1,
                wrong: 0
            }
        );
        assert_eq!(
            c.edge,
            Tally {
                pixels: 2,
                wrong: 1
            }
        );
        assert_eq!(
            c.lit,
            Tally {
                pixels: 1,
                wrong: 1
            }
        );
        assert_eq!(
            c.all(),
            Tally {
                pixels: 4,
                wrong: 2
            }
        );
        assert_eq!(c.edge.percent(), 50.0);
        // Diagonal neighbours count; samples two steps away do not.
        let c = classify(&[at(0, 0, true, 1.0), at(2, 2, false, 0.0)], 2);
        assert_eq!(c.edge.pixels, 2);
        let c = classify(&[at(0, 0, true, 1.0), at(4, 0, false, 0.0)], 2);
        assert_eq!((c.lit.pixels, c.shadowed.pixels, c.edge.pixels), (1, 1, 0));
        assert_eq!(Tally::default().percent(), 0.0, "no pixels, no share");
    }
}
