//! Small vector helpers on `[f32; 3]` and a PCA plane fit (nalgebra's symmetric eigensolver).
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

pub type P3 = [f32; 3];

pub fn sub(a: P3, b: P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub fn add(a: P3, b: P3) -> P3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub fn scale(a: P3, s: f32) -> P3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub fn dot(a: P3, b: P3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn cross(a: P3, b: P3) -> P3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub fn norm(a: P3) -> f32 {
    dot(a, a).sqrt()
}
/// Unit vector along `a`; `a` itself when it is (near) zero.
pub fn normalize(a: P3) -> P3 {
    let n = norm(a);
    if n > 1e-12 {
        scale(a, 1.0 / n)
    } else {
        a
    }
}
pub fn mean(points: impl IntoIterator<Item = P3>) -> P3 {
    let (mut s, mut n) = ([0.0f64; 3], 0usize);
    for p in points {
        for k in 0..3 {
            s[k] += p[k] as f64;
        }
        n += 1;
    }
    let n = n.max(1) as f64;
    [(s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32]
}

/// `n`, or `-n` when it points away from `reference` (orients a normal toward a viewpoint, the
/// outside, or another normal).
pub fn oriented_toward(n: P3, reference: P3) -> P3 {
    if dot(n, reference) < 0.0 {
        scale(n, -1.0)
    } else {
        n
    }
}

/// A unit vector perpendicular to unit `n`, chosen deterministically (Gram–Schmidt against the world
/// axis least aligned with `n`).
pub fn any_perpendicular(n: P3) -> P3 {
    let a = n.map(f32::abs);
    let axis = if a[0] <= a[1] && a[0] <= a[2] {
        [1.0, 0.0, 0.0]
    } else if a[1] <= a[2] {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    normalize(sub(axis, scale(n, dot(axis, n))))
}

/// The smallest signed distance from `(u, v)` to the lines of the edges of the counter-clockwise
/// convex polygon `poly`: inside, every edge has the point on its left and this is the distance to
/// the boundary; outside it is negative (at least minus the distance to the polygon).
pub fn margin_in(poly: &[(f32, f32)], u: f32, v: f32) -> f32 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let (ex, ey) = (b.0 - a.0, b.1 - a.1);
            let len = ex.hypot(ey).max(1e-6);
            (ex * (v - a.1) - ey * (u - a.0)) / len
        })
        .fold(f32::INFINITY, f32::min)
}

/// The convex hull of `points`, counter-clockwise, without collinear points (Andrew's monotone
/// chain).
pub fn convex_hull(mut points: Vec<(f32, f32)>) -> Vec<(f32, f32)> {
    points.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let turn = |o: (f32, f32), a: (f32, f32), b: (f32, f32)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    // The lower chain left to right, then the upper one right to left; each drops the points
    // that do not turn left, and its last point, which the other chain starts with.
    let chain = |hull: &mut Vec<(f32, f32)>, p: (f32, f32), start: usize| {
        while hull.len() >= start + 2 && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
        {
            hull.pop();
        }
        hull.push(p);
    };
    let mut hull = Vec::with_capacity(2 * points.len());
    for &p in &points {
        chain(&mut hull, p, 0);
    }
    hull.pop();
    let start = hull.len();
    for &p in points.iter().rev() {
        chain(&mut hull, p, start);
    }
    hull.pop();
    hull
}

/// Principal axes of a point set: `(centroid, axes)` with `axes[0]` the direction of largest spread
/// and `axes[2]` the plane normal (sign arbitrary).
pub fn pca(points: &[P3]) -> (P3, [P3; 3]) {
    let c = mean(points.iter().copied());
    let mut m = Matrix3::<f64>::zeros();
    for p in points {
        let d = Vector3::new(
            (p[0] - c[0]) as f64,
            (p[1] - c[1]) as f64,
            (p[2] - c[2]) as f64,
        );
        m += d * d.transpose();
    }
    let eig = SymmetricEigen::new(m);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    let axis = |k: usize| {
        let v = eig.eigenvectors.column(order[k]);
        normalize([v[0] as f32, v[1] as f32, v[2] as f32])
    };
    (c, [axis(0), axis(1), axis(2)])
}

/// Angle between two vectors in degrees, robust to rounding.
pub fn angle_deg(a: P3, b: P3) -> f32 {
    let c = dot(normalize(a), normalize(b)).clamp(-1.0, 1.0);
    c.acos().to_degrees()
}

/// Axis-aligned bounds `(min, max)` of the finite points; `None` when there are none.
pub fn bounds(points: &[P3]) -> Option<(P3, P3)> {
    let mut it = points.iter().filter(|p| p.iter().all(|v| v.is_finite()));
    let first = *it.next()?;
    let (mut lo, mut hi) = (first, first);
    for p in it {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    Some((lo, hi))
}
