//! A box standing on a table, seen by one camera: the completion must put the hidden faces where
//! they are, with outward normals, and turn a view with no grasp into one with grasps that stay
//! above the table.
use crate::cloud::PointCloud;
use crate::constraints::GraspConstraints;
use crate::detect::gripper::Gripper;
use crate::detect::pipeline::{detect, DetectConfig, Grasp, Preprocess};
use crate::detect::pose::gripper_boxes;
use crate::detect::views::prepare;
use crate::geometry::{dot, sub, P3};
use crate::mechanics::primitives::box_mesh;
use crate::patch::PatchSpec;
use crate::scorer::AnalyticScorer;
use crate::sensing::single_view::single_view_cloud;
use crate::sensing::SensorSetup;

const CENTRE: P3 = [0.0, 0.0, 0.05];
const HALF: P3 = [0.03, 0.02, 0.05];

/// Distance from `p` to the surface of the box.
fn to_box_surface(p: P3) -> f32 {
    distance_to_box(p, CENTRE, HALF)
}

/// Distance from `p` to the surface of the box at `centre` with `half` extents.
fn distance_to_box(p: P3, centre: P3, half: P3) -> f32 {
    let d = sub(p, centre);
    let q: Vec<f32> = (0..3).map(|k| d[k].abs() - half[k]).collect();
    let outside = q.iter().map(|v| v.max(0.0).powi(2)).sum::<f32>().sqrt();
    let inside = q.iter().copied().fold(f32::MIN, f32::max).min(0.0);
    outside + inside.abs()
}

/// The default sensor without depth noise or quantisation.
fn noise_free() -> SensorSetup {
    SensorSetup {
        noise: crate::sensing::NoiseModel {
            sigma: 0.0,
            sigma_quadratic: 0.0,
            quantisation: None,
            ..SensorSetup::default().noise
        },
        ..Default::default()
    }
}

/// The box seen from 30° up and 40° around, table included, noise-free.
fn view() -> PointCloud {
    let b = box_mesh(CENTRE, HALF);
    single_view_cloud(&b, &noise_free(), 30.0, 40.0, 0)
        .unwrap()
        .0
}

fn preprocess() -> Preprocess {
    Preprocess {
        remove_plane: Some(0.005),
        ..Default::default()
    }
}

#[test]
fn the_hidden_faces_of_a_box_are_hypothesised_on_the_box_with_outward_normals() {
    let pre = preprocess();
    let c = pre.geometry_keeping_plane(view());
    let v = c.viewpoints[0];
    let (done, sv) = prepare(c, v, false, &pre, true, 0, None).unwrap();
    assert_eq!(sv.summary.clusters.len(), 1);
    let cc = sv.summary.clusters[0].completion.as_ref().unwrap();
    assert!(cc.completed, "{:?}", cc.why_not);
    let observed = sv.hypothesised.iter().filter(|&&h| !h).count();
    let hyp: Vec<usize> = (0..done.points.len())
        .filter(|&i| sv.hypothesised[i])
        .collect();
    assert!(hyp.len() * 4 > observed, "{} of {observed}", hyp.len());
    let normals = done.normals.as_ref().unwrap();
    let on_box = hyp
        .iter()
        .filter(|&&i| to_box_surface(done.points[i]) < 0.004)
        .count();
    assert!(on_box * 10 >= hyp.len() * 9, "{on_box} of {}", hyp.len());
    let outward = hyp
        .iter()
        .filter(|&&i| dot(normals[i], sub(done.points[i], CENTRE)) > 0.0)
        .count();
    assert!(outward * 20 >= hyp.len() * 19, "{outward} of {}", hyp.len());
    // Hidden means hidden: the camera faces (+x, +y side at 40°) are not where they were put.
    let v_dir = sub(v, CENTRE);
    let facing_camera = hyp
        .iter()
        .filter(|&&i| dot(normals[i], v_dir) > 0.0)
        .count();
    assert!(facing_camera * 10 < hyp.len(), "{facing_camera}");
}

/// Every corner of every grasp's gripper boxes lies on or above the table `z = 0`.
fn assert_above_the_table(grasps: &[Grasp], g: &Gripper) {
    for gr in grasps {
        let axes = [0, 1, 2].map(|c| [gr.rotation[0][c], gr.rotation[1][c], gr.rotation[2][c]]);
        for (lo, hi) in gripper_boxes(g, gr.width) {
            for k in 0..8 {
                let l = [
                    if k & 1 == 0 { lo[0] } else { hi[0] },
                    if k & 2 == 0 { lo[1] } else { hi[1] },
                    if k & 4 == 0 { lo[2] } else { hi[2] },
                ];
                let z = gr.position[2] + (0..3).map(|a| axes[a][2] * l[a]).sum::<f32>();
                assert!(z >= -1e-4, "a gripper corner {z} below the table");
            }
        }
    }
}

#[test]
fn one_view_of_a_box_gives_grasps_on_the_completed_side_that_clear_the_table() {
    let g = Gripper::load("piper").unwrap();
    let spec = PatchSpec::default();
    let scorer = AnalyticScorer::new(spec, GraspConstraints::default());
    let mut cfg = DetectConfig {
        preprocess: preprocess(),
        ..Default::default()
    };
    let d = detect(view(), &spec, &g, &scorer, &cfg).unwrap();
    assert_eq!(d.stats.views, "single");
    assert!(!d.grasps.is_empty());
    assert!(d.single_view.as_ref().unwrap().support_plane.is_some());
    assert!(d
        .grasps
        .iter()
        .any(|gr| gr.contacts_observed.contains(&false)));
    for gr in &d.grasps {
        assert_eq!(gr.cluster, Some(0));
        assert!(gr.gripper_unobserved_fraction.is_some());
    }
    assert_above_the_table(&d.grasps, &g);
    // The observed surface alone holds no antipodal pair: no grasp, or only ones whose contacts
    // are both observed (never a hypothesised one).
    cfg.completion = false;
    let d = detect(view(), &spec, &g, &scorer, &cfg).unwrap();
    assert!(d.grasps.iter().all(|gr| gr.contacts_observed == [true; 2]));
    assert_eq!(d.stats.hypothesised_points, 0);
}

#[test]
fn a_view_from_table_height_keeps_the_given_table() {
    // At 0° elevation the far table is beyond the sensor's grazing dropout and only a strip in
    // front of the box returns: told the table, detection keeps exactly it and stays above it.
    let b = box_mesh(CENTRE, HALF);
    let (cloud, table) = single_view_cloud(&b, &SensorSetup::default(), 0.0, 40.0, 0).unwrap();
    let g = Gripper::load("piper").unwrap();
    let spec = PatchSpec::default();
    let scorer = AnalyticScorer::new(spec, GraspConstraints::default());
    let given = detect(
        cloud,
        &spec,
        &g,
        &scorer,
        &DetectConfig {
            preprocess: Preprocess {
                support_plane: Some(table.map(|v| v * 3.0)),
                ..preprocess()
            },
            ..Default::default()
        },
    )
    .unwrap();
    let kept = given.single_view.as_ref().unwrap().support_plane.unwrap();
    assert!(
        (0..4).all(|k| (kept[k] - table[k]).abs() < 1e-5),
        "{kept:?} vs {table:?}"
    );
    assert!(!given.grasps.is_empty());
    assert_above_the_table(&given.grasps, &g);
}

#[test]
fn told_which_way_is_up_a_view_from_table_height_finds_the_table_or_puts_it_under_the_box() {
    // Up is the table's normal; given 2° off it, the table search keeps to level planes with the
    // scene on them: the strip of table the camera sees in front of the box, and without that
    // strip (a sensor's minimum range of 0.16 m) a plane under the box's lowest points.
    let b = box_mesh(CENTRE, HALF);
    let (cloud, table) = single_view_cloud(&b, &SensorSetup::default(), 0.0, 40.0, 0).unwrap();
    let n = [table[0], table[1], table[2]];
    let up = crate::object_eval::single_view::tilted_up(table);
    let g = Gripper::load("piper").unwrap();
    let spec = PatchSpec::default();
    let scorer = AnalyticScorer::new(spec, GraspConstraints::default());
    let eye = cloud.viewpoints[0];
    for min_range in [0.0f32, 0.16] {
        let cfg = DetectConfig {
            preprocess: Preprocess {
                up: Some(up),
                ..preprocess()
            },
            ..Default::default()
        };
        let seen = PointCloud {
            points: (cloud.points.iter().copied())
                .filter(|&p| crate::geometry::norm(sub(p, eye)) >= min_range)
                .collect(),
            ..cloud.clone()
        };
        let d = detect(seen, &spec, &g, &scorer, &cfg).unwrap();
        let sv = d.single_view.as_ref().unwrap();
        let kept = sv.support_plane.unwrap();
        let tilt = dot([kept[0], kept[1], kept[2]], n).acos().to_degrees();
        assert!(tilt < 3.0, "min range {min_range}: table tilted {tilt}°");
        // The kept plane under the box: the box's centroid dropped onto the true table.
        let above = |p: &P3| dot(n, *p) + table[3];
        let c = crate::geometry::mean(cloud.points.iter().filter(|p| above(p) > 0.01).copied());
        let foot = sub(c, crate::geometry::scale(n, above(&c)));
        // Never below the true table (a finger would reach into it), at most one and a half
        // removal bands above (a level slice of the box's bottom passes for the table).
        let height = -(dot([kept[0], kept[1], kept[2]], foot) + kept[3]);
        assert!(
            (-0.002..0.0075).contains(&height),
            "min range {min_range}: table {height} m above the true one"
        );
        assert!(sv.support_credible);
        assert_above_the_table(&d.grasps, &g);
    }
}

#[test]
fn told_which_way_is_up_a_view_from_table_height_keeps_a_low_bar_whole() {
    // A bar 180 × 26 × 26 mm (a tool's handle) lying on the table, seen from its own height, up
    // given 2° off: the camera sees the table only near itself, and a level plane pivoting on
    // that strip took the bar's lower half as inliers too (its inliers are not flat), while a
    // plane fitted to the strip alone missed the table under the bar by millimetres (its tilt
    // is the bar's contour's to tell).
    use crate::cloud::preprocess::remove_support_under;
    let bar = box_mesh([0.0, 0.0, 0.013], [0.09, 0.013, 0.013]);
    for azimuth in [30.0f32, 60.0, 100.0] {
        let (cloud, table) =
            single_view_cloud(&bar, &SensorSetup::default(), 0.0, azimuth, 1).unwrap();
        let n = [table[0], table[1], table[2]];
        let above = |p: &P3| dot(n, *p) + table[3];
        let on_bar = |c: &PointCloud| c.points.iter().filter(|p| above(p) > 0.006).count();
        let c = preprocess().geometry_keeping_plane(cloud);
        let up = crate::object_eval::single_view::tilted_up(table);
        let (rest, found) = remove_support_under(&c, 0.005, 500, 0, up);
        let s = found.unwrap();
        for x in [-0.09f32, 0.09] {
            let foot = [x, 0.0, -table[3]];
            let height = -(dot([s[0], s[1], s[2]], foot) + s[3]) / s[2];
            assert!(
                height.abs() < 0.003,
                "azimuth {azimuth}: table {height} m above the true one at x = {x}"
            );
        }
        assert!(
            on_bar(&rest) * 10 >= on_bar(&c) * 9,
            "azimuth {azimuth}: {} of {} bar points kept",
            on_bar(&rest),
            on_bar(&c)
        );
    }
}

#[test]
fn a_view_from_table_height_finds_the_table_with_the_object_in_front_of_it() {
    // At 0° elevation the table returns only a strip in front of the object: the dominant plane
    // is then a slice through the object and that strip, tilted up to meet it, with the object's
    // lower part behind it. The table search keeps to planes with the scene in front of them.
    use crate::mechanics::primitives::icosphere;
    let g = Gripper::load("piper").unwrap();
    let spec = PatchSpec::default();
    let scorer = AnalyticScorer::new(spec, GraspConstraints::default());
    for mesh in [box_mesh(CENTRE, HALF), icosphere([0.0, 0.0, 0.04], 0.04, 3)] {
        for a in [0.0, 40.0, 90.0] {
            let (cloud, table) =
                single_view_cloud(&mesh, &SensorSetup::default(), 0.0, a, 0).unwrap();
            let n = [table[0], table[1], table[2]];
            let d = detect(
                cloud.clone(),
                &spec,
                &g,
                &scorer,
                &DetectConfig {
                    preprocess: preprocess(),
                    ..Default::default()
                },
            )
            .unwrap();
            let sv = d.single_view.as_ref().unwrap();
            let kept = sv.support_plane.unwrap();
            let tilt = dot([kept[0], kept[1], kept[2]], n).acos().to_degrees();
            let above = |p: &P3| dot(n, *p) + table[3];
            let c = crate::geometry::mean(cloud.points.iter().filter(|p| above(p) > 0.01).copied());
            let foot = sub(c, crate::geometry::scale(n, above(&c)));
            let height = -(dot([kept[0], kept[1], kept[2]], foot) + kept[3]);
            assert!(tilt < 3.0, "azimuth {a}: table tilted {tilt}°");
            // Never below the true table; at most three removal bands above it (the plane pivots
            // on the near strip, and a slight tilt over the 0.4 m to the object raises it there).
            assert!(
                (-0.002..0.015).contains(&height),
                "azimuth {a}: table {height} m above the true one"
            );
            assert!(sv.support_credible);
            assert_above_the_table(&d.grasps, &g);
        }
    }
}

/// How many of `points` lie on the box face at `side × HALF[axis]` from the centre, facing out.
fn on_hidden_face(points: &[P3], normals: &[P3], axis: usize, side: f32) -> usize {
    points
        .iter()
        .zip(normals)
        .filter(|(p, n)| {
            (p[axis] - CENTRE[axis] - side * HALF[axis]).abs() < 0.003
                && n[axis] * side > 0.9
                && to_box_surface(**p) < 0.003
        })
        .count()
}

#[test]
fn a_box_seen_at_an_edge_gets_both_hidden_side_faces_with_or_without_the_table() {
    use super::symmetry::Scene;
    use super::visibility::RangeImage;
    use crate::cloud::preprocess::{estimate_normals, remove_plane_ransac};
    // Seen from 30° up and 40° around, the box shows its +x and +y faces and hides −x and −y.
    let c = view();
    let v = c.viewpoints[0];
    let image = RangeImage::new(&c.points, v).unwrap();
    let (mut rest, plane) = remove_plane_ransac(&c, 0.005, 500, 0);
    assert!(plane.is_some());
    estimate_normals(&mut rest, 30);
    let normals = rest.normals.clone().unwrap();
    for support in [plane, None] {
        let scene = Scene {
            image: &image,
            support,
            credible: support.is_some(),
            tol: 0.005,
        };
        let cc = super::complete_cluster(&rest.points, &normals, &scene, 0.002);
        assert!(cc.second_plane.is_some(), "table {support:?}: {cc:?}");
        for (axis, side) in [(0, -1.0), (1, -1.0)] {
            let n = on_hidden_face(&cc.points, &cc.normals, axis, side);
            assert!(
                n > 200,
                "table {support:?}: {n} points on face {axis} {side}"
            );
        }
    }
}

#[test]
fn the_coarse_plane_search_chooses_what_scoring_every_plane_chooses() {
    use super::symmetry::{select_plane, select_plane_exhaustive, Scene};
    use super::visibility::RangeImage;
    use crate::cloud::preprocess::remove_plane_ransac;
    use crate::mechanics::primitives::icosphere;
    let setup = SensorSetup::default();
    let shapes = [
        box_mesh(CENTRE, HALF),
        box_mesh([0.0, 0.0, 0.015], [0.09, 0.02, 0.015]),
        icosphere([0.0, 0.0, 0.04], 0.04, 3),
    ];
    let mut compared = 0;
    for mesh in &shapes {
        for (e, a) in [(0.0, 10.0), (30.0, 40.0), (60.0, 75.0), (30.0, 160.0)] {
            let (c, _) = single_view_cloud(mesh, &setup, e, a, 1).unwrap();
            let v = c.viewpoints[0];
            let image = RangeImage::new(&c.points, v).unwrap();
            for support in [true, false] {
                let (mut rest, plane) = remove_plane_ransac(&c, 0.005, 500, 0);
                // As `detect` has them: toward the camera, so that the faces' normals are tried.
                crate::cloud::preprocess::estimate_normals(&mut rest, 30);
                let scene = Scene {
                    image: &image,
                    support: if support { plane } else { None },
                    credible: support,
                    tol: 0.005,
                };
                let normals = rest.normals.as_deref().unwrap();
                let fast = select_plane(&rest.points, normals, &scene);
                let full = select_plane_exhaustive(&rest.points, normals, &scene);
                let completes = |p: &Option<super::PlaneScore>| {
                    p.is_some_and(|p| p.completes(scene.min_hidden()))
                };
                if completes(&fast) || completes(&full) {
                    assert_eq!(fast, full, "elevation {e}, azimuth {a}, table {support}");
                    compared += 1;
                }
            }
        }
    }
    assert!(compared >= 16, "{compared} of 24 completed");
}

#[test]
fn the_faces_a_box_shows_edge_on_are_hypothesised_from_its_silhouette() {
    // Seen square to its 40 mm face (camera on +x), the box's y faces, which a jaw closing along
    // y needs, are parallel to the view rays: no return, and no mirror image of anything seen.
    let b = box_mesh(CENTRE, HALF);
    let (cloud, _) = single_view_cloud(&b, &noise_free(), 30.0, 0.0, 0).unwrap();
    let pre = preprocess();
    let c = pre.geometry_keeping_plane(cloud);
    let v = c.viewpoints[0];
    let (done, sv) = prepare(c, v, false, &pre, true, 0, None).unwrap();
    let cc = sv.summary.clusters[0].completion.as_ref().unwrap();
    assert!(cc.completed && cc.wall_points > 0, "{cc:?}");
    let normals = done.normals.as_ref().unwrap();
    let hyp: Vec<usize> = (0..done.points.len())
        .filter(|&i| sv.hypothesised[i])
        .collect();
    let on_box = hyp
        .iter()
        .filter(|&&i| to_box_surface(done.points[i]) < 0.004)
        .count();
    assert!(on_box * 10 >= hyp.len() * 9, "{on_box} of {}", hyp.len());
    for side in [1.0f32, -1.0] {
        let on_face = hyp
            .iter()
            .filter(|&&i| {
                let (p, n) = (done.points[i], normals[i]);
                (p[1] - side * HALF[1]).abs() < 0.003 && n[1] * side > 0.9
            })
            .count();
        assert!(on_face > 500, "face y = {side} × {}: {on_face}", HALF[1]);
    }
}

#[test]
fn a_bar_lying_under_a_camera_above_is_completed_only_on_a_credible_table() {
    use super::symmetry::{select_plane, Scene, MIN_HIDDEN, MIN_HIDDEN_MOSTLY_SEEN};
    use super::visibility::RangeImage;
    use crate::cloud::preprocess::remove_plane_ransac;
    // A bar 180 × 40 × 20 mm (a flat handle) lying on the table, seen from 60° above its side:
    // the top mirrors onto itself, and only the far side is hidden.
    let bar = box_mesh([0.0, 0.0, 0.01], [0.09, 0.02, 0.01]);
    let (c, _) = single_view_cloud(&bar, &SensorSetup::default(), 60.0, 90.0, 1).unwrap();
    let image = RangeImage::new(&c.points, c.viewpoints[0]).unwrap();
    let (rest, support) = remove_plane_ransac(&c, 0.005, 500, 0);
    assert!(support.is_some());
    let scene = |credible| Scene {
        image: &image,
        support,
        credible,
        tol: 0.005,
    };
    let seen_from_above = select_plane(&rest.points, &[], &scene(true)).unwrap();
    assert!(
        seen_from_above.completes(MIN_HIDDEN_MOSTLY_SEEN) && !seen_from_above.completes(MIN_HIDDEN),
        "{seen_from_above:?}"
    );
    // The plane along the bar's axis, across the view.
    assert!(
        seen_from_above.plane.normal[1].abs() > 0.95,
        "{seen_from_above:?}"
    );
    let strict = select_plane(&rest.points, &[], &scene(false));
    assert!(
        !strict.is_some_and(|p| p.completes(MIN_HIDDEN)),
        "{strict:?}"
    );
}

#[test]
fn a_handle_lying_on_the_table_gets_grasps_that_nms_keeps_apart_after_the_second_round() {
    // A 160 × 26 × 26 mm handle lying on the table, seen from 30°: contacts low on its sides
    // cannot be reached without a finger under the table, so many NMS survivors have no pose, and
    // the candidates they suppressed get a second round.
    let g = Gripper::load("piper").unwrap();
    let spec = PatchSpec::default();
    let scorer = AnalyticScorer::new(spec, GraspConstraints::default());
    let handle = box_mesh([0.0, 0.0, 0.013], [0.08, 0.013, 0.013]);
    let (cloud, _) = single_view_cloud(&handle, &SensorSetup::default(), 30.0, 60.0, 2).unwrap();
    let cfg = DetectConfig {
        preprocess: preprocess(),
        ..Default::default()
    };
    let d = detect(cloud, &spec, &g, &scorer, &cfg).unwrap();
    assert!(
        d.stats.poses_tried > d.stats.after_nms,
        "no second round: {:?}",
        d.stats
    );
    assert!(!d.grasps.is_empty());
    assert_above_the_table(&d.grasps, &g);
    assert!(d.grasps.windows(2).all(|w| w[0].score >= w[1].score));
    // NMS holds among the returned grasps: no two overlap at both contacts (Extent patches:
    // radius side/√π).
    let r = spec.side / std::f32::consts::PI.sqrt();
    let near = |a: P3, b: P3| crate::geometry::norm(sub(a, b)) < cfg.beta * 2.0 * r;
    for (k, a) in d.grasps.iter().enumerate() {
        for b in &d.grasps[k + 1..] {
            let [a1, a2] = a.contacts;
            let [b1, b2] = b.contacts;
            assert!(
                !((near(a1, b1) && near(a2, b2)) || (near(a1, b2) && near(a2, b1))),
                "{a:?} and {b:?} overlap"
            );
        }
    }
}

#[test]
fn a_bar_lying_under_a_camera_looking_down_gets_its_sides_down_to_the_table() {
    // A bar 120 × 30 × 24 mm lying on the table, seen from 85° above: every upright mirror plane
    // maps its top onto itself, and its sides are seen edge-on. Under the contour, down to the
    // table, the sides are hypothesised; the jaws close across the 30 mm.
    let (centre, half) = ([0.0, 0.0, 0.012], [0.06, 0.015, 0.012]);
    let bar = box_mesh(centre, half);
    let (cloud, _) = single_view_cloud(&bar, &noise_free(), 85.0, 30.0, 1).unwrap();
    let pre = preprocess();
    let c = pre.geometry_keeping_plane(cloud.clone());
    let v = c.viewpoints[0];
    let (_, sv) = prepare(c, v, false, &pre, true, 0, None).unwrap();
    assert!(sv.summary.support_credible);
    let cc = sv.summary.clusters[0].completion.as_ref().unwrap();
    assert!(cc.support_wall_points > 300, "{cc:?}");
    let walls = cc.points.len() - cc.support_wall_points..cc.points.len();
    let (pts, normals) = (&cc.points[walls.clone()], &cc.normals[walls]);
    let on_a_side = pts
        .iter()
        .zip(normals)
        .filter(|(p, n)| {
            distance_to_box(**p, centre, half) < 0.004
                && (0.0..=2.0 * half[2] + 0.002).contains(&p[2])
                && n[2].abs() < 0.05
                && dot(**n, sub(**p, centre)) > 0.0
        })
        .count();
    assert!(
        on_a_side * 10 >= pts.len() * 9,
        "{on_a_side} of {}",
        pts.len()
    );
    let g = Gripper::load("piper").unwrap();
    let spec = PatchSpec::default();
    let scorer = AnalyticScorer::new(spec, GraspConstraints::default());
    let cfg = DetectConfig {
        preprocess: preprocess(),
        ..Default::default()
    };
    let d = detect(cloud, &spec, &g, &scorer, &cfg).unwrap();
    assert!(!d.grasps.is_empty(), "{:?}", d.stats);
    assert_above_the_table(&d.grasps, &g);
    let across = d
        .grasps
        .iter()
        .filter(|gr| {
            let span = crate::geometry::norm(sub(gr.contacts[1], gr.contacts[0]));
            (span - 2.0 * half[1]).abs() < 0.006 && gr.rotation[1][1].abs() > 0.9
        })
        .count();
    assert!(
        across * 2 >= d.grasps.len(),
        "{across} of {}: {:?}",
        d.grasps.len(),
        d.grasps
    );
}
