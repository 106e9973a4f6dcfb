//! What one sensor saw, as free space: a range image rebuilt from the cloud around its single
//! viewpoint. Along every pixel's ray the sensor measured the first surface, so the space between
//! the camera and that surface is observed empty and the space behind it is hidden. A hypothesised
//! point in observed empty space contradicts the measurement (Bohg et al., ICRA 2011, "Mind the
//! gap"); one behind the observed surface is consistent with it.
//!
//! The image is a pinhole image about the ray through the cloud's centroid, with square pixels of
//! an angle chosen from the cloud itself (1.5 × the median angular spacing of neighbouring points),
//! so a surface facing the camera leaves no empty pixels and a pixel holds no more than a few
//! points. Each pixel keeps the nearest range it received. It is rebuilt from the cloud (not taken
//! from the depth image) so the same test works on organised and unorganised clouds, after crop,
//! down-sampling and outlier removal, and in any frame.
use crate::cloud::index::CloudIndex;
use crate::geometry::{add, convex_hull, cross, dot, margin_in, norm, normalize, scale, sub, P3};

/// Largest side of the image (pixels): bounds memory whatever the cloud's spread.
const MAX_SIDE: usize = 2048;

/// Pixels beyond a contour point that must all look past it ([`RangeImage::contour`]).
pub const CONTOUR_PIXELS: usize = 3;

/// An occluding contour at a measured point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contour {
    /// Unit direction across the ray, away from the surface in the image.
    pub outward: P3,
    /// Nearest range measured in the pixels beyond (infinite: no return there).
    pub behind: f32,
}

/// Where a point lies relative to what the sensor measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Space {
    /// Between the camera and the surface measured along its ray: seen to be empty.
    Empty,
    /// Within the tolerance of the measured surface.
    Surface,
    /// Behind the measured surface: not seen.
    Hidden,
    /// Its ray has no measurement (outside the image, a hole, or behind the camera).
    Unknown,
}

/// The cloud's nearest range per pixel, seen from `viewpoint`.
#[derive(Clone, Debug)]
pub struct RangeImage {
    pub viewpoint: P3,
    /// Camera axes (x, y, z = towards the cloud's centroid).
    axes: [P3; 3],
    /// Pixel angle (tangent units per pixel).
    pixel: f32,
    /// Tangent-plane coordinates of pixel (0, 0).
    origin: (f32, f32),
    width: usize,
    height: usize,
    range: Vec<f32>,
    /// The convex hull of the measured pixels' centres (pixel units, counter-clockwise): the
    /// sensor's field of view as far as it returned anything.
    frame: Vec<(f32, f32)>,
    /// The same for the pixels on the table, once [`RangeImage::set_table`] has named it.
    table: Vec<(f32, f32)>,
}

impl RangeImage {
    /// The range image of `points` (finite, in front of `viewpoint`) seen from `viewpoint`.
    /// `None` when no point lies in front of the viewpoint.
    pub fn new(points: &[P3], viewpoint: P3) -> Option<Self> {
        let finite: Vec<P3> = points
            .iter()
            .copied()
            .filter(|p| p.iter().all(|v| v.is_finite()))
            .collect();
        if finite.is_empty() {
            return None;
        }
        let centroid = crate::geometry::mean(finite.iter().copied());
        let z = normalize(sub(centroid, viewpoint));
        if !z.iter().all(|v| v.is_finite()) || norm(z) < 0.5 {
            return None;
        }
        let x = normalize(cross(z, crate::geometry::any_perpendicular(z)));
        let y = cross(z, x);
        let axes = [x, y, z];
        let tan = |p: P3| {
            let d = sub(p, viewpoint);
            let zc = dot(d, z);
            (zc > 1e-6).then(|| (dot(d, x) / zc, dot(d, y) / zc))
        };
        let t: Vec<(f32, f32)> = finite.iter().filter_map(|&p| tan(p)).collect();
        if t.is_empty() {
            return None;
        }
        let pixel = angular_spacing(&finite, viewpoint) * 1.5;
        let (mut lo, mut hi) = ((f32::MAX, f32::MAX), (f32::MIN, f32::MIN));
        for &(a, b) in &t {
            lo = (lo.0.min(a), lo.1.min(b));
            hi = (hi.0.max(a), hi.1.max(b));
        }
        let span = (hi.0 - lo.0).max(hi.1 - lo.1);
        let pixel = pixel.max(span / (MAX_SIDE - 2) as f32).max(1e-6);
        let width = ((hi.0 - lo.0) / pixel) as usize + 1;
        let height = ((hi.1 - lo.1) / pixel) as usize + 1;
        let mut img = Self {
            viewpoint,
            axes,
            pixel,
            origin: lo,
            width,
            height,
            range: vec![f32::INFINITY; width * height],
            frame: Vec::new(),
            table: Vec::new(),
        };
        for &p in &finite {
            if let Some((k, r)) = img.pixel_of(p) {
                img.range[k] = img.range[k].min(r);
            }
        }
        img.frame = img.hull_where(|_, _| true);
        Some(img)
    }

    /// The convex hull of the centres of the measured pixels that pass `keep(pixel, range)`, from
    /// each row's outermost two.
    fn hull_where(&self, keep: impl Fn(usize, f32) -> bool) -> Vec<(f32, f32)> {
        let mut ends = Vec::new();
        for v in 0..self.height {
            let row = &self.range[v * self.width..(v + 1) * self.width];
            let ok = |u: usize| row[u].is_finite() && keep(v * self.width + u, row[u]);
            let first = (0..self.width).find(|&u| ok(u));
            let last = (0..self.width).rev().find(|&u| ok(u));
            if let (Some(a), Some(b)) = (first, last) {
                ends.push((a as f32 + 0.5, v as f32 + 0.5));
                ends.push((b as f32 + 0.5, v as f32 + 0.5));
            }
        }
        convex_hull(ends)
    }

    /// Names the table (`plane` `[a, b, c, d]`, its pixels within `band` m of it) and returns
    /// the share of the field of view (the area of the measured pixels' hull) that its pixels
    /// span: near 1 when a table fills the view, small when it was seen edge-on or not at all.
    pub fn set_table(&mut self, plane: [f32; 4], band: f32) -> f32 {
        let on = self.hull_where(|k, r| {
            let (u, v) = ((k % self.width) as f32 + 0.5, (k / self.width) as f32 + 0.5);
            let (tu, tv) = (
                self.origin.0 + u * self.pixel,
                self.origin.1 + v * self.pixel,
            );
            let ray = normalize(add(
                add(scale(self.axes[0], tu), scale(self.axes[1], tv)),
                self.axes[2],
            ));
            let p = add(self.viewpoint, scale(ray, r));
            crate::cloud::preprocess::signed_distance(plane, p).abs() <= band
        });
        let whole = polygon_area(&self.frame);
        let share = if whole <= 0.0 {
            0.0
        } else {
            polygon_area(&on) / whole
        };
        self.table = on;
        share
    }

    /// Whether `points` reach the edge of the sensor's frame: some corner of their convex hull
    /// (in the image) lies within `margin` pixels of the edge of what was measured, at a place
    /// where the table's pixels reach that edge too (within twice `margin` of the edge of their
    /// own hull). Where the edge of what was measured is an object's own outline (nothing was
    /// measured beyond it, as above the objects seen from table height), no object is cut.
    /// `false` before [`RangeImage::set_table`].
    pub fn cut_by_frame(&self, points: &[P3], margin: f32) -> bool {
        if self.frame.len() < 3 || self.table.len() < 3 {
            return false;
        }
        let at: Vec<(f32, f32)> = points
            .iter()
            .filter_map(|&p| self.image_position(p).map(|(uv, _)| uv))
            .collect();
        convex_hull(at).into_iter().any(|(u, v)| {
            margin_in(&self.frame, u, v) < margin
                && margin_in(&self.table, u, v).abs() < 2.0 * margin
        })
    }

    /// `p` in pixel units of the image (not rounded, possibly outside it) and its offset from the
    /// viewpoint, when it lies in front of the viewpoint.
    fn image_position(&self, p: P3) -> Option<((f32, f32), P3)> {
        let d = sub(p, self.viewpoint);
        let zc = dot(d, self.axes[2]);
        if zc <= 1e-6 {
            return None;
        }
        let u = (dot(d, self.axes[0]) / zc - self.origin.0) / self.pixel;
        let v = (dot(d, self.axes[1]) / zc - self.origin.1) / self.pixel;
        Some(((u, v), d))
    }

    /// The pixel `p` falls in and its range from the viewpoint.
    fn pixel_of(&self, p: P3) -> Option<(usize, f32)> {
        let ((u, v), d) = self.image_position(p)?;
        let (u, v) = (u.floor(), v.floor());
        if u < 0.0 || v < 0.0 || u >= self.width as f32 || v >= self.height as f32 {
            return None;
        }
        Some((v as usize * self.width + u as usize, norm(d)))
    }

    /// Where `p` lies: within `tol` (m) of the measured range of its pixel is [`Space::Surface`].
    pub fn classify(&self, p: P3, tol: f32) -> Space {
        match self.pixel_of(p) {
            None => Space::Unknown,
            Some((k, r)) => {
                let seen = self.range[k];
                if !seen.is_finite() {
                    Space::Unknown
                } else if r < seen - tol {
                    Space::Empty
                } else if r > seen + tol {
                    Space::Hidden
                } else {
                    Space::Surface
                }
            }
        }
    }

    /// Whether `p` lies on an occluding contour of what was measured, and which way is out.
    ///
    /// `p` is on a contour when, in one of the 8 image directions, the [`CONTOUR_PIXELS`] pixels
    /// beyond its own have no return or a range more than `jump` (m) beyond `p`'s: the sensor
    /// looked past the surface there. A lone empty pixel inside a surface is no contour (the
    /// pixels after it measure the surface again).
    pub fn contour(&self, p: P3, jump: f32) -> Option<Contour> {
        let (k, r) = self.pixel_of(p)?;
        let (u, v) = ((k % self.width) as i64, (k / self.width) as i64);
        let beyond = |du: i64, dv: i64| -> Option<f32> {
            let mut nearest = f32::INFINITY;
            for step in 1..=CONTOUR_PIXELS as i64 {
                let (a, b) = (u + du * step, v + dv * step);
                if a < 0 || b < 0 || a >= self.width as i64 || b >= self.height as i64 {
                    break;
                }
                let seen = self.range[b as usize * self.width + a as usize];
                if seen <= r + jump {
                    return None;
                }
                nearest = nearest.min(seen);
            }
            Some(nearest)
        };
        let (mut out, mut behind) = ([0.0f32; 3], f32::INFINITY);
        for (du, dv) in [
            (1, 0),
            (1, 1),
            (0, 1),
            (-1, 1),
            (-1, 0),
            (-1, -1),
            (0, -1),
            (1, -1),
        ] {
            if let Some(range) = beyond(du, dv) {
                let d = normalize([du as f32, dv as f32, 0.0]);
                for c in 0..3 {
                    out[c] += d[0] * self.axes[0][c] + d[1] * self.axes[1][c];
                }
                behind = behind.min(range);
            }
        }
        (norm(out) > 1e-3).then(|| {
            let ray = normalize(sub(p, self.viewpoint));
            Contour {
                outward: normalize(sub(out, scale(ray, dot(out, ray)))),
                behind,
            }
        })
    }

    /// The angle a pixel spans (rad): its footprint at range `r` is about `r ·` this.
    pub fn pixel_angle(&self) -> f32 {
        self.pixel
    }

    /// Pixels with a measurement.
    pub fn measured_pixels(&self) -> usize {
        self.range.iter().filter(|r| r.is_finite()).count()
    }
}

/// The area of a simple polygon (shoelace), 0 for fewer than 3 vertices.
fn polygon_area(poly: &[(f32, f32)]) -> f32 {
    let n = poly.len();
    if n < 3 {
        return 0.0;
    }
    let twice: f32 = (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum();
    twice.abs() / 2.0
}

/// Median over up to 256 spread-out points of the distance to the nearest other point divided by
/// its range: the angle between neighbouring measurements.
fn angular_spacing(points: &[P3], viewpoint: P3) -> f32 {
    let index = CloudIndex::new(points);
    let step = (points.len() / 256).max(1);
    let mut a: Vec<f32> = points
        .iter()
        .step_by(step)
        .filter_map(|p| {
            let nb = index.nearest_with_distances(p, 2);
            let d = nb.get(1)?.1.sqrt();
            let r = norm(sub(*p, viewpoint));
            (r > 1e-6 && d > 0.0).then_some(d / r)
        })
        .collect();
    if a.is_empty() {
        return 1e-3;
    }
    a.sort_by(f32::total_cmp);
    a[a.len() / 2]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 10 cm square wall at z = 0.5 seen from the origin, 1 mm spacing.
    fn wall() -> Vec<P3> {
        let mut v = Vec::new();
        for i in -50..=50 {
            for j in -50..=50 {
                v.push([i as f32 * 0.001, j as f32 * 0.001, 0.5]);
            }
        }
        v
    }

    #[test]
    fn in_front_is_empty_behind_is_hidden_beside_is_unknown() {
        let img = RangeImage::new(&wall(), [0.0; 3]).unwrap();
        assert!(img.measured_pixels() > 1000);
        assert_eq!(img.classify([0.01, 0.01, 0.45], 0.003), Space::Empty);
        assert_eq!(img.classify([0.01, 0.01, 0.501], 0.003), Space::Surface);
        assert_eq!(img.classify([0.01, 0.01, 0.55], 0.003), Space::Hidden);
        // Outside the wall's cone of rays, and behind the camera.
        assert_eq!(img.classify([0.3, 0.0, 0.5], 0.003), Space::Unknown);
        assert_eq!(img.classify([0.0, 0.0, -0.5], 0.003), Space::Unknown);
    }

    #[test]
    fn points_near_the_edge_of_a_view_the_table_fills_are_cut_by_the_frame() {
        // The wall, seen square on, is the table; a diamond-shaped hole of no return in its
        // middle is no edge.
        let points: Vec<P3> = wall()
            .into_iter()
            .filter(|p| p[0].abs() + p[1].abs() > 0.02)
            .collect();
        let mut img = RangeImage::new(&points, [0.0; 3]).unwrap();
        let px_m = img.pixel_angle() * 0.5; // a pixel's footprint on the wall (m)
        let near_edge = [[0.047, 0.01, 0.5]]; // 3 mm inside the wall's edge
        let inside = [[0.03, 0.0, 0.5], [0.0, 0.03, 0.5], [0.012, 0.0, 0.5]];
        // Before the table is named, nothing is cut.
        assert!(!img.cut_by_frame(&near_edge, 0.006 / px_m));
        assert!(img.set_table([0.0, 0.0, 1.0, -0.5], 0.003) > 0.95);
        // Within a margin of 5 mm the point is at the edge, within 1 mm it is not.
        assert!(img.cut_by_frame(&near_edge, 0.005 / px_m));
        assert!(!img.cut_by_frame(&near_edge, 0.001 / px_m));
        assert!(!img.cut_by_frame(&inside, 0.005 / px_m));
        // A set is cut when any of it is.
        let mixed = [inside[0], near_edge[0]];
        assert!(img.cut_by_frame(&mixed, 0.005 / px_m));
    }

    #[test]
    fn a_wall_has_contours_at_its_border_only() {
        let points = wall();
        let img = RangeImage::new(&points, [0.0; 3]).unwrap();
        let c = img.contour([0.05, 0.0, 0.5], 0.02).unwrap();
        assert!(c.outward[0] > 0.99 && c.behind.is_infinite(), "{c:?}");
        let corner = img.contour([-0.05, -0.05, 0.5], 0.02).unwrap();
        assert!(
            corner.outward[0] < -0.6 && corner.outward[1] < -0.6,
            "{corner:?}"
        );
        assert!(img.contour([0.0, 0.0, 0.5], 0.02).is_none());
        // A hole of two pixels (3 × 3 points) is no contour; a far background beyond the border
        // is one.
        let holed: Vec<P3> = points
            .iter()
            .copied()
            .filter(|p| p[0].abs() > 0.0015 || p[1].abs() > 0.0015)
            .collect();
        let img = RangeImage::new(&holed, [0.0; 3]).unwrap();
        assert_eq!(img.classify([0.0, 0.0, 0.5], 0.003), Space::Unknown);
        assert!(img.contour([0.002, 0.0, 0.5], 0.02).is_none());
        let mut backed = points.clone();
        backed.extend((0..200).flat_map(|i| {
            (0..200).map(move |j| [i as f32 * 0.003 - 0.3, j as f32 * 0.003 - 0.3, 0.9])
        }));
        let img = RangeImage::new(&backed, [0.0; 3]).unwrap();
        let c = img.contour([0.05, 0.0, 0.5], 0.02).unwrap();
        assert!(c.behind > 0.85 && c.behind < 0.95, "{c:?}");
        assert!(img.contour([0.05, 0.0, 0.5], 0.5).is_none());
    }

    #[test]
    fn no_point_in_front_gives_no_image() {
        assert!(RangeImage::new(&[[0.0, 0.0, -1.0]], [0.0; 3])
            .is_some_and(|i| i.classify([0.0, 0.0, -0.5], 0.001) == Space::Empty));
        assert!(RangeImage::new(&[], [0.0; 3]).is_none());
        assert!(RangeImage::new(&[[f32::NAN, 0.0, 1.0]], [0.0; 3]).is_none());
    }
}
