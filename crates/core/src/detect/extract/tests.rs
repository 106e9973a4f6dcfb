//! Zero-shot hinges on this: a patch cut from a sampled real-looking surface must match a synthetic
//! patch of the same surface in extent, spacing, ordering, channels and shape.
use super::*;
use crate::cloud::index::CloudIndex;
use crate::geometry::{angle_deg, norm, normalize};
use crate::synth::Surface;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Random points (≈ 0.6 mm apart, like a depth camera at 0.5 m) on a surface given by a sampler
/// of (point, outward normal).
fn cloud(n: usize, mut f: impl FnMut(&mut ChaCha8Rng) -> (P3, P3)) -> PointCloud {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (points, normals): (Vec<P3>, Vec<P3>) = (0..n).map(|_| f(&mut rng)).unzip();
    PointCloud {
        points,
        normals: Some(normals),
        viewpoints: vec![],
    }
}

fn plane() -> PointCloud {
    cloud(40_000, |r| {
        (
            [r.gen_range(-0.06..0.06), r.gen_range(-0.06..0.06), 0.0],
            [0.0, 0.0, 1.0],
        )
    })
}
fn sphere(radius: f32) -> PointCloud {
    let n = (4.0 * std::f32::consts::PI * radius * radius / 0.6e-6) as usize;
    cloud(n, |r| {
        let v = normalize([
            r.gen_range(-1.0..1.0),
            r.gen_range(-1.0..1.0),
            r.gen_range(-1.0..1.0),
        ]);
        (scale(v, radius), v)
    })
}
fn cylinder(radius: f32) -> PointCloud {
    let n = (2.0 * std::f32::consts::PI * radius * 0.1 / 0.6e-6) as usize;
    cloud(n, |r| {
        let a: f32 = r.gen_range(0.0..std::f32::consts::TAU);
        let v = [a.cos(), a.sin(), 0.0];
        ([radius * v[0], radius * v[1], r.gen_range(-0.05..0.05)], v)
    })
}

/// The point nearest to `q`.
fn nearest_index(c: &PointCloud, q: P3) -> usize {
    CloudIndex::new(&c.points).nearest(&q, 1)[0]
}

/// Heights above the patch's own PCA plane through its centre, sorted (rotation-free shape signature).
fn height_profile(p: &Patch, spec: &PatchSpec) -> Vec<f32> {
    let (c, n) = (p.centre(spec), p.plane_normal());
    let mut h: Vec<f32> = p.xyz().map(|q| dot(sub(q, c), n)).collect();
    h.sort_by(f32::total_cmp);
    h
}

/// Checks the layout of one patch against the spec: size, spacing along rows and columns,
/// square extent, row-major order, unit outward normals.
fn assert_layout(p: &Patch, spec: &PatchSpec, outward: P3) {
    let g = spec.grid;
    assert_eq!(p.points.len(), spec.points());
    let pt = |k: usize| [p.points[k][0], p.points[k][1], p.points[k][2]];
    let mut row_steps: Vec<f32> = (0..g * g)
        .filter(|k| k % g != g - 1)
        .map(|k| norm(sub(pt(k + 1), pt(k))))
        .collect();
    let mut col_steps: Vec<f32> = (0..g * (g - 1))
        .map(|k| norm(sub(pt(k + g), pt(k))))
        .collect();
    row_steps.sort_by(f32::total_cmp);
    col_steps.sort_by(f32::total_cmp);
    let s = spec.spacing();
    for steps in [&row_steps, &col_steps] {
        let med = steps[steps.len() / 2];
        assert!(
            (med - s).abs() < 0.1 * s,
            "median step {med} vs spacing {s}"
        );
    }
    // Row and column directions are orthogonal and span the full side.
    let (row, col) = (sub(pt(g - 1), pt(0)), sub(pt(g * (g - 1)), pt(0)));
    assert!(
        (norm(row) - spec.side).abs() < 0.05 * spec.side
            && (norm(col) - spec.side).abs() < 0.05 * spec.side
    );
    assert!(angle_deg(row, col) > 85.0 && angle_deg(row, col) < 95.0);
    // Right-handed: row × column is the outward normal, as in the generator.
    assert!(dot(cross(row, col), outward) > 0.0);
    for q in &p.points {
        let n = [q[3], q[4], q[5]];
        assert!((norm(n) - 1.0).abs() < 1e-3 && dot(n, outward) > 0.5);
    }
}

fn compare(real: &Patch, synthetic: &Patch, spec: &PatchSpec, outward: P3, tol_m: f32) {
    assert_layout(real, spec, outward);
    let (hr, hs) = (height_profile(real, spec), height_profile(synthetic, spec));
    let worst = hr
        .iter()
        .zip(&hs)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(
        worst < tol_m,
        "height profiles differ by {:.3} mm",
        worst * 1e3
    );
    // The normal channel: the same spread of deviations from the patch normal.
    let spread = |p: &Patch| {
        let n = p.plane_normal();
        let mut a: Vec<f32> = p
            .points
            .iter()
            .map(|q| angle_deg([q[3], q[4], q[5]], n))
            .collect();
        a.sort_by(f32::total_cmp);
        a[a.len() * 9 / 10]
    };
    let (sr, ss) = (spread(real), spread(synthetic));
    assert!(
        (sr - ss).abs() < 2.0,
        "normal-channel spread {sr:.2}° real vs {ss:.2}° synthetic"
    );
}

fn synthetic(surface: Surface, spec: &PatchSpec) -> Patch {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    surface.build(spec, [0.0; 3], [0.0, 0.0, 1.0], &mut rng).0
}

#[test]
fn plane_patch_matches_a_synthetic_plane() {
    let spec = PatchSpec::default();
    let c = plane();
    let ex = PatchExtractor::new(spec, ExtractMode::Extent);
    let p = ex
        .extract(&c, &CloudIndex::new(&c.points), nearest_index(&c, [0.0; 3]))
        .unwrap();
    compare(
        &p,
        &synthetic(Surface::default(), &spec),
        &spec,
        [0.0, 0.0, 1.0],
        0.05e-3,
    );
}

/// A 3 mm wall (a mug's rim): the patch on one face must be that face alone, the points of the
/// other face 3 mm behind it (opposite normals) left out, or the heights average the two faces.
#[test]
fn thin_wall_patch_is_its_own_face_only() {
    let spec = PatchSpec::default();
    let wall = 0.003;
    let c = cloud(80_000, |r| {
        let (x, y) = (r.gen_range(-0.06..0.06), r.gen_range(-0.06..0.06));
        if r.gen::<bool>() {
            ([x, y, 0.0], [0.0, 0.0, 1.0])
        } else {
            ([x, y, -wall], [0.0, 0.0, -1.0])
        }
    });
    let index = CloudIndex::new(&c.points);
    let ex = PatchExtractor::new(spec, ExtractMode::Extent);
    let top = ex.extract(&c, &index, nearest_index(&c, [0.0; 3])).unwrap();
    compare(
        &top,
        &synthetic(Surface::default(), &spec),
        &spec,
        [0.0, 0.0, 1.0],
        0.05e-3,
    );
    let bottom = ex
        .extract(&c, &index, nearest_index(&c, [0.0, 0.0, -wall]))
        .unwrap();
    assert!(bottom.xyz().all(|q| (q[2] + wall).abs() < 0.05e-3));
}

#[test]
fn sphere_patch_matches_a_synthetic_sphere() {
    let spec = PatchSpec::default();
    let r = 0.03;
    let c = sphere(r);
    let ex = PatchExtractor::new(spec, ExtractMode::Extent);
    let centre = nearest_index(&c, [0.0, 0.0, r]);
    let p = ex.extract(&c, &CloudIndex::new(&c.points), centre).unwrap();
    let k = 1.0 / r;
    let s = Surface {
        curvature: Some((k, k, 0.0)),
        ..Default::default()
    };
    // The generator's curvature is a paraboloid; a 30 mm sphere departs from it by 0.21 mm at
    // the patch corners (14 mm out), plus resampling error.
    compare(
        &p,
        &synthetic(s, &spec),
        &spec,
        c.normals.as_ref().unwrap()[centre],
        0.3e-3,
    );
}

#[test]
fn cylinder_patch_matches_a_synthetic_cylinder() {
    let spec = PatchSpec::default();
    let r = 0.025;
    let c = cylinder(r);
    let ex = PatchExtractor::new(spec, ExtractMode::Extent);
    let centre = nearest_index(&c, [r, 0.0, 0.0]);
    let p = ex.extract(&c, &CloudIndex::new(&c.points), centre).unwrap();
    let s = Surface {
        curvature: Some((1.0 / r, 0.0, 0.0)),
        ..Default::default()
    };
    // Circle vs parabola at 10 mm from the axis of a 25 mm cylinder: 0.09 mm.
    compare(
        &p,
        &synthetic(s, &spec),
        &spec,
        c.normals.as_ref().unwrap()[centre],
        0.15e-3,
    );
}

#[test]
fn synthetic_patches_have_the_same_layout() {
    let spec = PatchSpec::default();
    assert_layout(
        &synthetic(Surface::default(), &spec),
        &spec,
        [0.0, 0.0, 1.0],
    );
}

#[test]
fn nearest_mode_takes_the_thesis_1024_points_in_row_order() {
    let spec = PatchSpec::default();
    let c = plane();
    let ex = PatchExtractor::new(spec, ExtractMode::Nearest);
    let p = ex
        .extract(&c, &CloudIndex::new(&c.points), nearest_index(&c, [0.0; 3]))
        .unwrap();
    assert_eq!(p.points.len(), 1024);
    // Rows are sorted by v: the first row lies below the last one.
    let v = |k: usize| p.points[k][1];
    assert!(v(0) < v(1023));
}

#[test]
fn border_contacts_are_refused() {
    let spec = PatchSpec::default();
    let c = plane();
    let ex = PatchExtractor::new(spec, ExtractMode::Extent);
    let corner = nearest_index(&c, [0.06, 0.06, 0.0]);
    assert!(ex
        .extract(&c, &CloudIndex::new(&c.points), corner)
        .is_none());
}

/// Single-view completion mirrors observed points (a reflection reverses the handedness of the
/// point set). The patch cut on the mirrored surface must still be laid out like a synthetic
/// patch: right-handed about the mirrored outward normal, same shape.
#[test]
fn a_patch_cut_on_a_mirrored_surface_keeps_the_training_layout() {
    use crate::completion::MirrorPlane;
    let spec = PatchSpec::default();
    let r = 0.025;
    let c = cylinder(r);
    let plane = MirrorPlane {
        normal: [1.0, 0.0, 0.0],
        offset: 0.01,
    };
    let normals = c.normals.as_ref().unwrap();
    let m = PointCloud {
        points: c.points.iter().map(|&p| plane.reflect(p)).collect(),
        normals: Some(normals.iter().map(|&n| plane.reflect_dir(n)).collect()),
        viewpoints: vec![],
    };
    let ex = PatchExtractor::new(spec, ExtractMode::Extent);
    let centre = nearest_index(&c, [r, 0.0, 0.0]);
    let outward = m.normals.as_ref().unwrap()[centre];
    let p = ex
        .extract_oriented(&m, &CloudIndex::new(&m.points), centre, outward)
        .unwrap();
    let s = Surface {
        curvature: Some((1.0 / r, 0.0, 0.0)),
        ..Default::default()
    };
    compare(&p, &synthetic(s, &spec), &spec, outward, 0.15e-3);
}

/// The flat face of a rim 1.5 mm wide seen edge-on: the grid nodes 10 mm off it have only
/// neighbours along a line. Their slope across the line is undetermined and must not be fitted to
/// the noise (unregularised, a third of the ape's patches reached heights of metres): the surface
/// continues flat.
#[test]
fn nodes_beyond_a_narrow_strip_continue_it_flat() {
    let spec = PatchSpec::default();
    let c = cloud(3_000, |r| {
        (
            [
                r.gen_range(-0.015..0.015),
                r.gen_range(-0.00075..0.00075),
                r.gen_range(-0.00005..0.00005),
            ],
            [0.0, 0.0, 1.0],
        )
    });
    let ex = PatchExtractor {
        min_coverage: 0.0,
        ..PatchExtractor::new(spec, ExtractMode::Extent)
    };
    let p = ex
        .extract_oriented(
            &c,
            &CloudIndex::new(&c.points),
            nearest_index(&c, [0.0; 3]),
            [0.0, 0.0, 1.0],
        )
        .unwrap();
    let worst = p.points.iter().map(|q| q[2].abs()).fold(0.0, f32::max);
    assert!(worst < 0.0005, "a node left the strip's plane by {worst} m");
}
