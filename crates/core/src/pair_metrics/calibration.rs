//! Are the scores probabilities? A reliability curve (10 equal-width score bins: mean score
//! against the observed fraction graspable) and the expected calibration error (ECE: the
//! pair-weighted mean gap between the two). Ranking grasps by score only makes sense if a higher
//! score means a more likely grasp.
use serde::Serialize;

/// Bins of the reliability curve.
pub const BINS: usize = 10;

#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ReliabilityBin {
    /// `[lo, hi)` of the scores in the bin (the last bin includes 1).
    pub lo: f64,
    pub hi: f64,
    pub pairs: usize,
    pub mean_score: f64,
    pub fraction_graspable: f64,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Calibration {
    pub bins: Vec<ReliabilityBin>,
    /// Expected calibration error.
    pub ece: f64,
}

impl Calibration {
    /// From grasp probabilities and the truth of each pair.
    pub fn new(scores: &[f32], graspable: &[bool]) -> Self {
        let mut bins: Vec<ReliabilityBin> = (0..BINS)
            .map(|b| ReliabilityBin {
                lo: b as f64 / BINS as f64,
                hi: (b + 1) as f64 / BINS as f64,
                ..Default::default()
            })
            .collect();
        for (&s, &g) in scores.iter().zip(graspable) {
            let b = ((s.clamp(0.0, 1.0) as f64 * BINS as f64) as usize).min(BINS - 1);
            let bin = &mut bins[b];
            bin.pairs += 1;
            bin.mean_score += s as f64;
            bin.fraction_graspable += g as u8 as f64;
        }
        let total = scores.len().max(1) as f64;
        let mut ece = 0.0;
        for b in bins.iter_mut().filter(|b| b.pairs > 0) {
            b.mean_score /= b.pairs as f64;
            b.fraction_graspable /= b.pairs as f64;
            ece += b.pairs as f64 / total * (b.mean_score - b.fraction_graspable).abs();
        }
        Self { bins, ece }
    }

    /// The curve as text rows.
    pub fn to_text(&self) -> String {
        let mut s = format!("calibration (reliability curve), ECE {:.3}:\n", self.ece);
        for b in self.bins.iter().filter(|b| b.pairs > 0) {
            s += &format!(
                "  score {:.1}–{:.1}  {:5} pairs  mean score {:.3}  graspable {:.3}\n",
                b.lo, b.hi, b.pairs, b.mean_score, b.fraction_graspable
            );
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_calibrated_scorer_has_no_gap_and_an_overconfident_one_does() {
        // Scores 0.25 on pairs of which a quarter are graspable, 0.75 on three quarters.
        let scores = [0.25f32; 8]
            .iter()
            .chain(&[0.75f32; 8])
            .copied()
            .collect::<Vec<_>>();
        let truth: Vec<bool> = (0..16)
            .map(|i| if i < 8 { i < 2 } else { i < 14 })
            .collect();
        let c = Calibration::new(&scores, &truth);
        assert!(c.ece < 1e-9, "{c:?}");
        assert_eq!(c.bins[2].pairs, 8);
        assert!((c.bins[7].fraction_graspable - 0.75).abs() < 1e-9);
        // Always 1.0 on a half-graspable set: a gap of 0.5 everywhere.
        let c = Calibration::new(&[1.0; 10], &[true, false].repeat(5));
        assert!((c.ece - 0.5).abs() < 1e-9);
        assert_eq!(c.bins[9].pairs, 10, "a score of 1 falls in the last bin");
    }
}
