//! Where the hand is during the lift and the shake: smooth (1 − cos) profiles, so every motion
//! starts and ends at rest and the stated peak accelerations are the only ones applied.
use super::config::{ShakeKind, ShakeStage};
use rapier3d::prelude::*;
use std::f32::consts::PI;

/// `(1 − cos πu)/2` for `u ∈ [0, 1]`: 0 → 1 with zero velocity at both ends.
fn ease(u: f32) -> f32 {
    (1.0 - (PI * u.clamp(0.0, 1.0)).cos()) / 2.0
}

/// The hand lifted by `s · height` along world +z.
pub fn lifted(start: &Isometry<Real>, height: f32, u: f32) -> Isometry<Real> {
    Translation::new(0.0, 0.0, height * ease(u)) * start
}

/// The hand `t` seconds into shake `stage`, from `base` (the lifted pose): a translation
/// `(A/2)(1 − cos ωt)` along a world axis, or a rotation by that angle about a hand axis through
/// the grasp centre. Back at `base` when the period ends.
pub fn shaken(base: &Isometry<Real>, stage: &ShakeStage, t: f32) -> Isometry<Real> {
    let w = 2.0 * PI * stage.frequency_hz;
    let t = t.clamp(0.0, stage.duration_s());
    let d = stage.amplitude() / 2.0 * (1.0 - (w * t).cos());
    let mut axis = Vector::zeros();
    axis[stage.axis] = 1.0;
    match stage.kind {
        ShakeKind::Translate => Translation::from(axis * d) * base,
        ShakeKind::Rotate => base * Isometry::rotation(axis * d),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::config::default_shake;

    #[test]
    fn motions_start_and_end_at_the_base_pose() {
        let base = Isometry::translation(0.1, 0.2, 0.3);
        for s in default_shake() {
            let end = shaken(&base, &s, s.duration_s());
            assert!((end.translation.vector - base.translation.vector).norm() < 1e-5);
            assert!(end.rotation.angle_to(&base.rotation) < 1e-5);
            // Finite-difference acceleration at t = 0 is the stated peak.
            let h = 1e-3;
            let p = |t| match s.kind {
                ShakeKind::Translate => shaken(&base, &s, t).translation.vector[s.axis],
                ShakeKind::Rotate => shaken(&base, &s, t).rotation.angle_to(&base.rotation),
            };
            let a = (p(2.0 * h) - 2.0 * p(h) + p(0.0)) / (h * h);
            assert!(
                (a - s.peak_acceleration).abs() < 0.05 * s.peak_acceleration,
                "{a} {s:?}"
            );
        }
        let top = lifted(&base, 0.1, 1.0);
        assert!((top.translation.z - 0.4).abs() < 1e-6);
        assert!((lifted(&base, 0.1, 0.0).translation.z - 0.3).abs() < 1e-6);
    }
}
