//! The thesis' "independent analytic check" (Table 4.1): what fraction of the candidates a method
//! keeps satisfy the constraints of METHOD §1 (distance, antipodal angle, lateral offset) plus
//! outwardness, measured by [`GraspConstraints::violations`] on [`PairGeometry::measure`] of the
//! contact centres. Which normals it uses decides what it means, so callers pass them explicitly:
//! the evaluation reports both the mesh-true normals (is the pair really graspable?) and the
//! normals estimated from the cloud (did the scorer agree with its own input?).
use crate::constraints::{GraspConstraints, PairGeometry};
use crate::geometry::P3;
use serde::Serialize;
use std::collections::BTreeMap;

#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct AnalyticValidity {
    pub checked: usize,
    pub valid: usize,
    /// `100 · valid / checked`; `None` when nothing was kept.
    pub percent: Option<f64>,
    /// How often each constraint was violated (a pair may violate several).
    pub violations: BTreeMap<String, usize>,
}

/// Checks pairs of `(c1, n1, c2, n2)` (centres and outward unit normals).
pub fn analytic_validity(
    pairs: impl IntoIterator<Item = (P3, P3, P3, P3)>,
    constraints: &GraspConstraints,
) -> AnalyticValidity {
    let mut out = AnalyticValidity::default();
    for (c1, n1, c2, n2) in pairs {
        let v = constraints.violations(&PairGeometry::measure(c1, n1, c2, n2));
        out.checked += 1;
        if v.is_empty() {
            out.valid += 1;
        }
        for name in v.names() {
            *out.violations.entry(name.to_string()).or_default() += 1;
        }
    }
    out.percent = (out.checked > 0).then(|| 100.0 * out.valid as f64 / out.checked as f64);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_faces_pass_cup_walls_fail() {
        let c = GraspConstraints::default();
        let outer = (
            [0.0; 3],
            [-1.0, 0.0, 0.0],
            [0.05, 0.0, 0.0],
            [1.0, 0.0, 0.0],
        );
        let inner = (
            [0.0; 3],
            [1.0, 0.0, 0.0],
            [0.05, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
        );
        let v = analytic_validity([outer, outer, inner], &c);
        assert_eq!((v.checked, v.valid), (3, 2));
        assert!((v.percent.unwrap() - 66.666).abs() < 0.01);
        assert_eq!(v.violations.get("facing"), Some(&1));
        assert_eq!(analytic_validity([], &c).percent, None);
    }
}
