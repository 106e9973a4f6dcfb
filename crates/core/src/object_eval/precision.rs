//! Precision@k of a ranked grasp list: the fraction of the first `k` grasps that are valid.
//! A detector that returns fewer than `k` grasps is charged for the missing ones (we divide by
//! `k`, not by the number returned): a robot asking for `k` grasps gets only the valid ones.

/// Valid grasps among the first `k` of `valid` (best first), divided by `k`. `k = 0` gives 0.
pub fn precision_at_k(valid: &[bool], k: usize) -> f64 {
    if k == 0 {
        return 0.0;
    }
    valid.iter().take(k).filter(|&&v| v).count() as f64 / k as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_the_first_k() {
        let v = [true, false, true, true, false, true];
        assert_eq!(precision_at_k(&v, 1), 1.0);
        assert_eq!(precision_at_k(&v, 2), 0.5);
        assert_eq!(precision_at_k(&v, 5), 0.6);
    }

    #[test]
    fn missing_grasps_are_failures() {
        // Three valid grasps returned where ten were asked for: 3/10, not 3/3.
        assert_eq!(precision_at_k(&[true, true, true], 10), 0.3);
        assert_eq!(precision_at_k(&[true, true, true], 5), 0.6);
        assert_eq!(precision_at_k(&[], 1), 0.0);
        assert_eq!(precision_at_k(&[true], 0), 0.0);
    }
}
