//! ROC AUC from ranks (Mann–Whitney U): the probability that a random positive outscores a random
//! negative, ties counting one half. Rank-based so it needs no thresholds and no ROC curve.
use crate::{CoreError, Result};

/// AUC of `scores` (higher = more likely positive) against `labels`. `None` when one class is
/// absent (the AUC is undefined). Errors on mismatched lengths or non-finite scores.
pub fn rank_auc(scores: &[f32], labels: &[bool]) -> Result<Option<f64>> {
    if scores.len() != labels.len() {
        return Err(CoreError::Input(format!(
            "AUC: {} scores for {} labels",
            scores.len(),
            labels.len()
        )));
    }
    if let Some(i) = scores.iter().position(|s| !s.is_finite()) {
        return Err(CoreError::Input(format!("AUC: score {i} is not finite")));
    }
    let positives = labels.iter().filter(|&&l| l).count();
    let negatives = labels.len() - positives;
    if positives == 0 || negatives == 0 {
        return Ok(None);
    }
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| scores[a].total_cmp(&scores[b]));
    // Average 1-based ranks over runs of equal scores.
    let mut rank_sum_pos = 0.0f64;
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && scores[order[end]] == scores[order[start]] {
            end += 1;
        }
        let mean_rank = (start + 1 + end) as f64 / 2.0;
        rank_sum_pos += mean_rank * order[start..end].iter().filter(|&&i| labels[i]).count() as f64;
        start = end;
    }
    let p = positives as f64;
    let u = rank_sum_pos - p * (p + 1.0) / 2.0;
    Ok(Some(u / (p * negatives as f64)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_inverted_and_random_orderings() {
        let labels = [false, false, true, true];
        assert_eq!(rank_auc(&[0.1, 0.2, 0.8, 0.9], &labels).unwrap(), Some(1.0));
        assert_eq!(rank_auc(&[0.9, 0.8, 0.2, 0.1], &labels).unwrap(), Some(0.0));
        // One of the four positive/negative comparisons is lost: 3/4.
        assert_eq!(
            rank_auc(&[0.1, 0.85, 0.8, 0.9], &labels).unwrap(),
            Some(0.75)
        );
    }

    #[test]
    fn ties_count_one_half() {
        assert_eq!(
            rank_auc(&[0.5; 4], &[true, false, true, false]).unwrap(),
            Some(0.5)
        );
        // Positive 0.7 ties negative 0.7 (½), beats 0.2 (1); positive 0.9 beats both: 3.5/4.
        let auc = rank_auc(&[0.7, 0.7, 0.2, 0.9], &[true, false, false, true]).unwrap();
        assert_eq!(auc, Some(0.875));
    }

    #[test]
    fn undefined_and_bad_input() {
        assert_eq!(rank_auc(&[0.1, 0.2], &[true, true]).unwrap(), None);
        assert_eq!(rank_auc(&[], &[]).unwrap(), None);
        assert!(rank_auc(&[0.1], &[true, false]).is_err());
        assert!(rank_auc(&[f32::NAN, 0.1], &[true, false]).is_err());
    }
}
