//! Two-contact force closure under Coulomb friction (point contacts with friction), in the
//! antipodal form graspnetAPI and Dex-Net use: the pair holds iff the line between the contacts
//! lies inside both friction cones, i.e. each inward normal is within atan(μ) of the line.
use crate::geometry::{angle_deg, norm, scale, sub, P3};

/// The larger of the two friction-cone angles in degrees: angle(−n1, p2 − p1) and
/// angle(−n2, p1 − p2), with outward normals. 180 when the input is degenerate (coincident
/// points, zero or non-finite vectors), so such pairs never pass a threshold.
pub fn antipodal_angle_deg(p1: P3, n1_outward: P3, p2: P3, n2_outward: P3) -> f32 {
    let d = sub(p2, p1);
    let ok = |v: P3| v.iter().all(|c| c.is_finite()) && norm(v) > 1e-12;
    if !(ok(d) && ok(n1_outward) && ok(n2_outward)) {
        return 180.0;
    }
    let a1 = angle_deg(scale(n1_outward, -1.0), d);
    let a2 = angle_deg(scale(n2_outward, -1.0), scale(d, -1.0));
    let a = a1.max(a2);
    if a.is_finite() {
        a
    } else {
        180.0
    }
}

/// Whether the two contacts are force-closed for friction coefficient `mu` (μ < 0 or NaN: never).
pub fn force_closure(p1: P3, n1_outward: P3, p2: P3, n2_outward: P3, mu: f32) -> bool {
    if mu.is_nan() || mu < 0.0 {
        return false;
    }
    antipodal_angle_deg(p1, n1_outward, p2, n2_outward) <= mu.atan().to_degrees() + 1e-4
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::normalize;

    #[test]
    fn antipodal_box_contacts() {
        let (p1, n1, p2, n2) = (
            [-0.025, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.025, 0.0, 0.0],
            [1.0, 0.0, 0.0],
        );
        assert!(force_closure(p1, n1, p2, n2, 0.2));
        assert!(antipodal_angle_deg(p1, n1, p2, n2) < 1e-3);
        // Normals pointing inward (a hollow, or swapped contacts) can never hold.
        assert!(!force_closure(p1, n2, p2, n1, 10.0));
    }

    #[test]
    fn forty_five_degree_normals_need_mu_one() {
        let p1 = [0.0, 0.0, 0.0];
        let p2 = [0.1, 0.0, 0.0];
        let n1 = normalize([-1.0, 1.0, 0.0]);
        let n2 = normalize([1.0, 1.0, 0.0]);
        assert!((antipodal_angle_deg(p1, n1, p2, n2) - 45.0).abs() < 1e-3);
        assert!(!force_closure(p1, n1, p2, n2, 0.2), "atan 0.2 = 11.3°");
        assert!(force_closure(p1, n1, p2, n2, 1.0));
        assert!(force_closure(p1, n1, p2, n2, 1.5));
    }

    #[test]
    fn sphere_diameter_is_valid() {
        let c = [0.3, -0.2, 0.1];
        let u = normalize([1.0, 2.0, -0.5]);
        let r = 0.07;
        let p1 = [c[0] - u[0] * r, c[1] - u[1] * r, c[2] - u[2] * r];
        let p2 = [c[0] + u[0] * r, c[1] + u[1] * r, c[2] + u[2] * r];
        assert!(force_closure(
            p1,
            normalize(sub(p1, c)),
            p2,
            normalize(sub(p2, c)),
            0.2
        ));
        assert!(force_closure(
            p1,
            normalize(sub(p1, c)),
            p2,
            normalize(sub(p2, c)),
            0.0
        ));
    }

    #[test]
    fn degenerate_input_never_holds() {
        let n = [1.0, 0.0, 0.0];
        assert_eq!(antipodal_angle_deg([0.0; 3], n, [0.0; 3], n), 180.0);
        assert!(!force_closure(
            [0.0; 3],
            [f32::NAN; 3],
            [1.0, 0.0, 0.0],
            n,
            1.0
        ));
        assert!(!force_closure(
            [-1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            n,
            f32::NAN
        ));
    }
}
