//! Accuracy, balanced accuracy, confusion (graspable = positive) and a breakdown per sample kind.
use super::calibration::Calibration;
use crate::scorer::PairScorer;
use crate::synth::{Sample, SampleKind};
use crate::Result;
use serde::Serialize;
use std::collections::BTreeMap;

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Confusion {
    pub tp: usize,
    pub fp: usize,
    pub tn: usize,
    #[serde(rename = "fn")]
    pub fn_: usize,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct KindStats {
    pub count: usize,
    pub correct: usize,
    pub accuracy: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    pub scorer: String,
    pub pairs: usize,
    pub threshold: f32,
    pub accuracy: f64,
    pub balanced_accuracy: f64,
    pub confusion: Confusion,
    pub precision_graspable: f64,
    pub recall_graspable: f64,
    pub precision_not_graspable: f64,
    pub recall_not_graspable: f64,
    /// Keyed by [`SampleKind::name`]; "positive" is the graspable class.
    pub per_kind: BTreeMap<String, KindStats>,
    pub calibration: Calibration,
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

impl Report {
    /// Builds the report from scores (grasp probabilities) and the samples' truth.
    pub fn from_scores(scorer: &str, samples: &[Sample], scores: &[f32], threshold: f32) -> Self {
        let mut c = Confusion::default();
        let mut per_kind: BTreeMap<String, KindStats> = BTreeMap::new();
        for (s, &score) in samples.iter().zip(scores) {
            let predicted = score > threshold;
            let truth = s.truth.graspable;
            match (truth, predicted) {
                (true, true) => c.tp += 1,
                (false, true) => c.fp += 1,
                (false, false) => c.tn += 1,
                (true, false) => c.fn_ += 1,
            }
            let k = per_kind.entry(s.truth.kind.name().to_string()).or_default();
            k.count += 1;
            k.correct += (predicted == truth) as usize;
        }
        for k in per_kind.values_mut() {
            k.accuracy = ratio(k.correct, k.count);
        }
        let n = samples.len();
        let (rp, rn) = (ratio(c.tp, c.tp + c.fn_), ratio(c.tn, c.tn + c.fp));
        Report {
            scorer: scorer.to_string(),
            pairs: n,
            threshold,
            accuracy: ratio(c.tp + c.tn, n),
            balanced_accuracy: (rp + rn) / 2.0,
            confusion: c,
            precision_graspable: ratio(c.tp, c.tp + c.fp),
            recall_graspable: rp,
            precision_not_graspable: ratio(c.tn, c.tn + c.fn_),
            recall_not_graspable: rn,
            per_kind,
            calibration: Calibration::new(
                scores,
                &samples
                    .iter()
                    .map(|s| s.truth.graspable)
                    .collect::<Vec<_>>(),
            ),
        }
    }

    /// A human-readable table.
    pub fn to_text(&self) -> String {
        let c = &self.confusion;
        let mut s = format!(
            "scorer {} on {} pairs (threshold {:.2})\n\
             accuracy           {:6.2} %\n\
             balanced accuracy  {:6.2} %\n\
             graspable          precision {:6.2} %  recall {:6.2} %\n\
             not graspable      precision {:6.2} %  recall {:6.2} %\n\
             confusion          tp {}  fp {}  tn {}  fn {}\n\
             per kind:\n",
            self.scorer,
            self.pairs,
            self.threshold,
            100.0 * self.accuracy,
            100.0 * self.balanced_accuracy,
            100.0 * self.precision_graspable,
            100.0 * self.recall_graspable,
            100.0 * self.precision_not_graspable,
            100.0 * self.recall_not_graspable,
            c.tp,
            c.fp,
            c.tn,
            c.fn_,
        );
        for kind in SampleKind::ALL {
            if let Some(k) = self.per_kind.get(kind.name()) {
                s += &format!(
                    "  {:<12} {:5} pairs  {:6.2} %\n",
                    kind.name(),
                    k.count,
                    100.0 * k.accuracy
                );
            }
        }
        s += &self.calibration.to_text();
        s
    }
}

/// Scores `samples` with `scorer` and reports at `threshold`.
pub fn evaluate(scorer: &dyn PairScorer, samples: &[Sample], threshold: f32) -> Result<Report> {
    let pairs: Vec<_> = samples.iter().map(|s| s.pair.clone()).collect();
    let scores = scorer.score_pairs(&pairs)?;
    Ok(Report::from_scores(
        scorer.name(),
        samples,
        &scores,
        threshold,
    ))
}
