//! One view or several: which path `detect` takes, and the preparation of a single view.
//!
//! With several viewpoints (fused opposing views, the thesis' setting) or none (meshes, full
//! scans), both contacts of a grasp are observed and `detect` runs as it always did. With exactly
//! one viewpoint (a depth image, an organised cloud) the far side of every object is unobserved,
//! so no observed pair is antipodal. The single-view path then
//! 1. rebuilds the sensor's range image from the cloud before the table is removed (the table and
//!    background are observed free space too, [`RangeImage`]);
//! 2. removes the table (`--remove-plane-mm`), keeping its plane as an obstacle;
//! 3. splits the rest into objects by Euclidean clustering ([`euclidean_clusters`]), within each
//!    label of the object mask when one is given (`--mask`, [`ObjectMask`]: the background stays
//!    an obstacle but takes no contact and is not completed);
//! 4. estimates outward normals toward the camera, and completes each object's hidden side by the
//!    mirror symmetry the view supports best ([`complete_cluster`]), the hypothesised points
//!    carrying the mirrored outward normals and a flag; where no plane agrees with the view, on
//!    a credible table, by the sides below the object's contour, down to the table (a lying
//!    object seen from above).
//!
//! The rest of the pipeline then runs on the completed cloud, as on a two-sided one; pairs stay
//! within one object, and each grasp says which of its contacts were observed.
use super::pipeline::Preprocess;
use crate::cloud::object_mask::ObjectMask;
use crate::cloud::preprocess::{
    behind_share, carries_scene, estimate_normals, signed_distance, subset, MAX_BEHIND_SUPPORT,
};
use crate::cloud::segmentation::{euclidean_clusters, CLUSTER_TOLERANCE, MIN_CLUSTER_POINTS};
use crate::cloud::PointCloud;
use crate::completion::{complete_cluster, ClusterCompletion, RangeImage, Scene};
use crate::geometry::{norm, sub, P3};
use crate::{CoreError, Result};
use serde::Serialize;
use std::collections::BTreeMap;

/// Which path `detect` takes (`--views`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Views {
    /// Single when the input has exactly one viewpoint, else multi.
    #[default]
    Auto,
    /// The single-view path; a cloud without a viewpoint is taken as seen from its frame's origin
    /// (the camera frame convention of depth clouds).
    Single,
    /// The two-sided path whatever the viewpoints: no completion.
    Multi,
}

/// The path resolved for one input.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    Multi,
    Single {
        viewpoint: P3,
        /// The input had no viewpoint; the origin was assumed.
        assumed: bool,
    },
}

impl Views {
    pub fn resolve(self, cloud: &PointCloud) -> Result<Mode> {
        let v = &cloud.viewpoints;
        Ok(match (self, v.len()) {
            (Views::Multi, _) => Mode::Multi,
            (Views::Auto, 1) | (Views::Single, 1) => Mode::Single {
                viewpoint: v[0],
                assumed: false,
            },
            (Views::Auto, _) => Mode::Multi,
            (Views::Single, 0) => Mode::Single {
                viewpoint: [0.0; 3],
                assumed: true,
            },
            (Views::Single, n) => {
                return Err(CoreError::Config(format!(
                    "--views single needs one viewpoint; the input has {n} (fused views are two-sided: use --views multi or auto)"
                )))
            }
        })
    }
}

/// Range tolerance of the visibility test (m): the 3 mm clearance of the collision model (≈ 2σ of
/// depth noise at 0.5 m plus half a voxel diagonal) plus two pixel footprints at the object's
/// range (a slanted surface's range varies across a pixel).
pub fn visibility_tolerance(image: &RangeImage, range: f32) -> f32 {
    super::pose::CLEARANCE + 2.0 * image.pixel_angle() * range
}

/// One object of the view.
#[derive(Clone, Debug, Serialize)]
pub struct ClusterSummary {
    pub id: usize,
    pub observed_points: usize,
    /// The object is not cut by the sensor's frame ([`RangeImage::cut_by_frame`] at
    /// [`FRAME_MARGIN_PX`]): the whole object is in the image (see [`SingleView::contact_points`]).
    /// True when the frame's edge is unknown.
    pub in_view: bool,
    /// With an object mask: the label of the object's pixels (0: background, an obstacle only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mask_label: Option<u16>,
    pub completion: Option<ClusterCompletion>,
}

impl ClusterSummary {
    /// The object may take contacts: not the mask's background.
    pub fn is_target(&self) -> bool {
        self.mask_label != Some(0)
    }
}

/// How close (range-image pixels, about 1.5 sensor pixels each) an object's observed points may
/// come to the edge of the field of view and the object still count as wholly in view: a
/// surface that reaches the edge may continue beyond it (a bin wall, a robot's arm, an object cut
/// by the frame), and its mirror image or sides would be drawn from a part of it.
pub const FRAME_MARGIN_PX: f32 = 3.0;

/// Share of the measured field of view the table's pixels must span before any object is taken to
/// be cut by the frame: half (a table seen from above fills most of a tabletop frame: 66–100 %
/// on the real depth inputs). Even then only the stretches of edge the table reaches count as
/// the frame ([`RangeImage::cut_by_frame`]): seen from table height, the near strip of table can
/// span half of what was measured while the rest of its edge is the objects' own outline.
pub const FRAME_FROM_TABLE: f32 = 0.5;

/// What the single-view path did (written into the JSON).
#[derive(Clone, Debug, Serialize)]
pub struct SingleViewSummary {
    pub hypothesis: &'static str,
    pub viewpoint: P3,
    pub viewpoint_assumed: bool,
    /// The removed support plane `[a, b, c, d]` (normal toward the camera), an obstacle.
    pub support_plane: Option<[f32; 4]>,
    /// The support was given, or found with at most [`MAX_BEHIND_SUPPORT`] of the view behind it
    /// and the rest over it ([`carries_scene`]);
    /// only then may a completion add as little as
    /// [`MIN_HIDDEN_MOSTLY_SEEN`](crate::completion::symmetry::MIN_HIDDEN_MOSTLY_SEEN) hidden surface.
    pub support_credible: bool,
    pub visibility_tolerance_m: f32,
    pub clusters: Vec<ClusterSummary>,
}

/// The single view, prepared: what the rest of the pipeline needs besides the cloud.
pub struct SingleView {
    pub image: RangeImage,
    pub tol: f32,
    /// Per point of the prepared cloud: hypothesised (not measured).
    pub hypothesised: Vec<bool>,
    /// Per point of the prepared cloud: its cluster.
    pub cluster: Vec<u32>,
    pub summary: SingleViewSummary,
}

impl SingleView {
    /// The points contacts are sampled on (`None`: every point): those of the objects on the
    /// mask, if one was given, and of those the ones wholly in view, when there is one.
    /// Contacts are spread by surface area, so in a cluttered frame the bin's walls and whatever
    /// else the frame cuts took most of them (GQ-CNN's Primesense image: 9 of 200 on the
    /// flashlight, the one object in view); those surfaces stay obstacles.
    pub fn contact_points(&self) -> Option<Vec<usize>> {
        let clusters = &self.summary.clusters;
        let target: Vec<bool> = clusters.iter().map(ClusterSummary::is_target).collect();
        let whole: Vec<bool> = clusters
            .iter()
            .map(|c| c.in_view && c.is_target())
            .collect();
        let pick = if whole.contains(&true) { whole } else { target };
        if !pick.contains(&false) {
            return None;
        }
        Some(
            (0..self.cluster.len())
                .filter(|&i| pick[self.cluster[i] as usize])
                .collect(),
        )
    }
}

pub const HYPOTHESIS: &str = "mirror symmetry: each object's observed surface mirrored across the plane (perpendicular to the table when one is found, else within 60° of the view ray) that puts the most mirrored points behind the observed surface and the fewest in observed free space, outside the object's outline or under the table; hypothesised points carry the mirrored outward normals; the faces seen edge-on are added behind the object's contour, with the contour's outward direction as normal; when no plane agrees with the view and the table is credible, the object's sides are added below its contour down to the table (it rests there), ending where they meet its observed surface";

/// Steps 1–4 of the module doc on `c` (cropped, down-sampled, outliers removed; table not yet
/// removed), with the depth image's object mask if there is one. Returns the prepared cloud
/// (observed points of every cluster, then the hypothesised ones; normals everywhere; the one
/// viewpoint) and what was done.
pub fn prepare(
    c: PointCloud,
    viewpoint: P3,
    assumed: bool,
    pre: &Preprocess,
    complete: bool,
    seed: u64,
    mask: Option<&ObjectMask>,
) -> Result<(PointCloud, SingleView)> {
    let mut image = RangeImage::new(&c.points, viewpoint).ok_or_else(|| {
        CoreError::Input("0 grasps: no point of the view lies in front of its viewpoint".into())
    })?;
    let seen = c.points.clone();
    let (c, support) = pre.remove_table(c, seed, Some(viewpoint));
    let band = pre.table_band().unwrap_or(0.0);
    let credible = support.is_some_and(|s| {
        pre.support_plane.is_some()
            || (behind_share(&c.points, s, band) <= MAX_BEHIND_SUPPORT
                && carries_scene(&seen, s, band))
    });
    // Where the edge of the sensor's frame is: only where the table reaches the edge of what was
    // measured, and only when it spans at least `FRAME_FROM_TABLE` of it; else no object is
    // taken to be cut by the frame.
    let frame_known = support.is_some_and(|s| image.set_table(s, band) >= FRAME_FROM_TABLE);
    // The support is an obstacle no gripper part may cross, so what lies beyond it (the floor or
    // a wall behind a table's edge) cannot be grasped: no contact is spent there.
    let c = match support {
        Some(s) => {
            let keep: Vec<usize> = (0..c.points.len())
                .filter(|&i| signed_distance(s, c.points[i]) >= -band)
                .collect();
            subset(&c, &keep)
        }
        None => c,
    };
    let (clusters, labels) = objects(&c.points, mask);
    if clusters.is_empty() {
        return Err(CoreError::Input(format!(
            "0 grasps: {} points are left{}, and no object of {MIN_CLUSTER_POINTS} points or more (points closer than {:.0} mm joined) is among them",
            c.points.len(),
            if support.is_some() { " after the table was removed" } else { "" },
            CLUSTER_TOLERANCE * 1e3
        )));
    }
    if let Some(m) = mask.filter(|_| !labels.iter().any(|l| l.is_some_and(|l| l != 0))) {
        return Err(CoreError::Input(format!(
            "0 grasps: no object of {MIN_CLUSTER_POINTS} points or more lies on the mask's {} object pixels{}",
            m.object_pixels(),
            if support.is_some() { " once the table was removed" } else { "" },
        )));
    }
    let had_normals = c.normals.is_some();
    let mut obs = PointCloud {
        points: Vec::new(),
        normals: had_normals.then(Vec::new),
        viewpoints: vec![viewpoint],
    };
    let mut cluster = Vec::new();
    for (k, members) in clusters.iter().enumerate() {
        for &i in members {
            obs.points.push(c.points[i]);
            if let (Some(o), Some(n)) = (obs.normals.as_mut(), c.normals.as_ref()) {
                o.push(n[i]);
            }
            cluster.push(k as u32);
        }
    }
    if !had_normals {
        estimate_normals(&mut obs, pre.normal_k);
    }
    let mid_range = {
        let mut r: Vec<f32> = obs
            .points
            .iter()
            .step_by((obs.points.len() / 512).max(1))
            .map(|p| norm(sub(*p, viewpoint)))
            .collect();
        r.sort_by(f32::total_cmp);
        r[r.len() / 2]
    };
    let tol = visibility_tolerance(&image, mid_range);
    let scene = Scene {
        image: &image,
        support,
        credible,
        tol,
    };
    let spacing = pre.voxel.unwrap_or(0.001).max(0.001);
    let observed = obs.points.len();
    let mut hypothesised = vec![false; observed];
    let mut summaries = Vec::new();
    let mut start = 0;
    let normals = obs.normals.clone().unwrap_or_default();
    let (mut extra_p, mut extra_n, mut extra_c): (Vec<P3>, Vec<P3>, Vec<u32>) =
        (Vec::new(), Vec::new(), Vec::new());
    for (k, members) in clusters.iter().enumerate() {
        let range = start..start + members.len();
        start += members.len();
        let completion = (complete && labels[k] != Some(0)).then(|| {
            complete_cluster(
                &obs.points[range.clone()],
                &normals[range.clone()],
                &scene,
                spacing,
            )
        });
        if let Some(cc) = &completion {
            extra_p.extend(&cc.points);
            extra_n.extend(&cc.normals);
            extra_c.extend(std::iter::repeat_n(k as u32, cc.points.len()));
        }
        let in_view =
            !frame_known || !image.cut_by_frame(&obs.points[range.clone()], FRAME_MARGIN_PX);
        summaries.push(ClusterSummary {
            id: k,
            observed_points: members.len(),
            in_view,
            mask_label: labels[k],
            completion,
        });
    }
    hypothesised.extend(std::iter::repeat_n(true, extra_p.len()));
    cluster.extend(extra_c);
    obs.points.extend(extra_p);
    let mut all_normals = normals;
    all_normals.extend(extra_n);
    obs.normals = Some(all_normals);
    let summary = SingleViewSummary {
        hypothesis: if complete {
            HYPOTHESIS
        } else {
            "none: observed surface only"
        },
        viewpoint,
        viewpoint_assumed: assumed,
        support_plane: support,
        support_credible: credible,
        visibility_tolerance_m: tol,
        clusters: summaries,
    };
    Ok((
        obs,
        SingleView {
            image,
            tol,
            hypothesised,
            cluster,
            summary,
        },
    ))
}

/// The objects among `points`: Euclidean clusters, each with its mask label. With a mask the
/// points are clustered per label, so touching objects of different labels stay apart, and the
/// background's clusters (label 0) come after the objects'.
fn objects(points: &[P3], mask: Option<&ObjectMask>) -> (Vec<Vec<usize>>, Vec<Option<u16>>) {
    let Some(mask) = mask else {
        let clusters = euclidean_clusters(points, CLUSTER_TOLERANCE, MIN_CLUSTER_POINTS);
        let labels = vec![None; clusters.len()];
        return (clusters, labels);
    };
    let mut by_label: BTreeMap<u16, Vec<usize>> = BTreeMap::new();
    for (i, p) in points.iter().enumerate() {
        by_label.entry(mask.label_at(*p)).or_default().push(i);
    }
    // Label 0 sorts first; it is moved last.
    let mut found: Vec<(u16, Vec<usize>)> = Vec::new();
    for (label, members) in by_label {
        let own: Vec<P3> = members.iter().map(|&i| points[i]).collect();
        for c in euclidean_clusters(&own, CLUSTER_TOLERANCE, MIN_CLUSTER_POINTS) {
            found.push((label, c.into_iter().map(|k| members[k]).collect()));
        }
    }
    found.sort_by_key(|(label, _)| *label == 0);
    found.into_iter().map(|(label, c)| (c, Some(label))).unzip()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud(viewpoints: Vec<P3>) -> PointCloud {
        PointCloud {
            points: vec![[0.0, 0.0, 1.0]],
            normals: None,
            viewpoints,
        }
    }

    #[test]
    fn a_support_with_the_scene_behind_it_is_no_credible_table() {
        let table = [0.0, 0.0, 1.0, 0.0];
        let above: Vec<P3> = (0..100).map(|i| [0.0, 0.0, 0.001 * i as f32]).collect();
        assert_eq!(behind_share(&above, table, 0.005), 0.0);
        let mut both = above.clone();
        both.extend(above.iter().map(|p| [p[0], p[1], -p[2] - 0.006]));
        assert!((behind_share(&both, table, 0.005) - 0.5).abs() < 1e-6);
        assert!(behind_share(&both, table, 0.005) > MAX_BEHIND_SUPPORT);
        assert_eq!(behind_share(&[], table, 0.005), 0.0);
    }

    /// A camera 0.5 m above a 40 cm table (2 mm grid) seeing a 40 × 40 × 15 mm block in the
    /// middle and a bar that runs off both sides of the view: contacts go to the block only, the
    /// bar stays in the cloud (an obstacle); with the block alone every point may take a contact.
    #[test]
    fn contacts_go_to_the_objects_wholly_in_view() {
        let grid = |n: i32, f: &dyn Fn(f32, f32) -> Option<P3>| -> Vec<P3> {
            (-n..=n)
                .flat_map(|i| (-n..=n).map(move |j| (i as f32 * 0.002, j as f32 * 0.002)))
                .filter_map(|(u, v)| f(u, v))
                .collect()
        };
        let cube = |u: f32, v: f32| (u.abs() <= 0.02 && v.abs() <= 0.02).then_some([u, v, 0.015]);
        let bar = |u: f32, v: f32| ((v - 0.12).abs() <= 0.015).then_some([u, v, 0.02]);
        let table =
            |u: f32, v: f32| (cube(u, v).is_none() && bar(u, v).is_none()).then_some([u, v, 0.0]);
        let scene = |with_bar: bool| {
            let mut points = grid(100, &table);
            points.extend(grid(100, &cube));
            if with_bar {
                points.extend(grid(100, &bar));
            } else {
                points.extend(grid(100, &bar).into_iter().map(|p| [p[0], p[1], 0.0]));
            }
            PointCloud {
                points,
                normals: None,
                viewpoints: vec![[0.0, 0.0, 0.5]],
            }
        };
        let pre = Preprocess {
            remove_plane: Some(0.005),
            ..Preprocess::default()
        };
        let (c, sv) = prepare(scene(true), [0.0, 0.0, 0.5], false, &pre, true, 0, None).unwrap();
        let whole: Vec<bool> = sv.summary.clusters.iter().map(|k| k.in_view).collect();
        assert_eq!(whole.len(), 2, "{whole:?}");
        assert_eq!(whole.iter().filter(|&&w| w).count(), 1, "{whole:?}");
        let keep = sv
            .contact_points()
            .expect("the cube is wholly in view, the bar is not");
        assert!(!keep.is_empty() && keep.len() < c.points.len());
        for &i in &keep {
            let p = c.points[i];
            assert!(
                p[0].abs() <= 0.03 && p[1].abs() <= 0.03,
                "{p:?} is not on the cube"
            );
        }
        let (_, alone) =
            prepare(scene(false), [0.0, 0.0, 0.5], false, &pre, true, 0, None).unwrap();
        assert_eq!(alone.summary.clusters.len(), 1);
        assert!(alone.summary.clusters[0].in_view && alone.contact_points().is_none());
    }

    /// Two 40 × 40 × 15 mm blocks side by side on a table, touching, seen from 0.5 m above: one
    /// Euclidean cluster without a mask. A mask labelling the left block 3 and the right one 0
    /// puts every contact on the left block and completes it only; the right block stays in the
    /// cloud as background. Labelling them 1 and 2 keeps them two objects.
    #[test]
    fn a_mask_splits_touching_objects_and_keeps_contacts_off_its_background() {
        use crate::camera::{extrinsics_from_matrix, Intrinsics};
        let left = |x: f32, y: f32| (-0.04..=0.0).contains(&x) && y.abs() <= 0.02;
        let right = |x: f32, y: f32| (0.0..=0.04).contains(&x) && y.abs() <= 0.02;
        let points: Vec<P3> = (-100..=100)
            .flat_map(|i| (-100..=100).map(move |j| (i as f32 * 0.002, j as f32 * 0.002)))
            .map(|(x, y)| {
                [
                    x,
                    y,
                    if left(x, y) || right(x, y) {
                        0.015
                    } else {
                        0.0
                    },
                ]
            })
            .collect();
        let viewpoint = [0.0, 0.0, 0.5];
        let cloud = || PointCloud {
            points: points.clone(),
            normals: None,
            viewpoints: vec![viewpoint],
        };
        // The camera at the viewpoint looking down: x right, y and z flipped (camera → world).
        let camera_to_world = extrinsics_from_matrix(&[
            [1.0, 0.0, 0.0, 0.0],
            [0.0, -1.0, 0.0, 0.0],
            [0.0, 0.0, -1.0, 0.5],
            [0.0, 0.0, 0.0, 1.0],
        ])
        .unwrap();
        let k = Intrinsics::new(400.0, 400.0, 200.0, 200.0);
        let mask = |label: &dyn Fn(f32, f32) -> u16| {
            let mut labels = vec![0u16; 400 * 400];
            for v in 0..400 {
                for u in 0..400 {
                    let p = crate::camera::transform(
                        &camera_to_world,
                        k.backproject(u as f32, v as f32, 0.485),
                    );
                    labels[v * 400 + u] = label(p[0], p[1]);
                }
            }
            ObjectMask {
                width: 400,
                height: 400,
                labels,
                intrinsics: k,
                to_camera: camera_to_world.inverse(),
            }
        };
        let pre = Preprocess {
            remove_plane: Some(0.005),
            ..Preprocess::default()
        };
        let (_, plain) = prepare(cloud(), viewpoint, false, &pre, true, 0, None).unwrap();
        assert_eq!(
            plain.summary.clusters.len(),
            1,
            "touching blocks are one cluster"
        );

        let only_left = mask(&|x, y| if left(x, y) { 3 } else { 0 });
        let (c, sv) = prepare(cloud(), viewpoint, false, &pre, true, 0, Some(&only_left)).unwrap();
        let labels: Vec<Option<u16>> = sv.summary.clusters.iter().map(|k| k.mask_label).collect();
        assert_eq!(labels, vec![Some(3), Some(0)]);
        assert!(sv.summary.clusters[0].completion.is_some());
        assert!(
            sv.summary.clusters[1].completion.is_none(),
            "background is not completed"
        );
        let keep = sv
            .contact_points()
            .expect("contacts on the labelled block only");
        assert!(!keep.is_empty());
        for &i in &keep {
            let p = c.points[i];
            assert!(p[0] <= 0.002, "{p:?} is not on the left block");
        }
        let on_right = (0..c.points.len())
            .filter(|&i| !sv.hypothesised[i] && right(c.points[i][0], c.points[i][1]))
            .count();
        assert!(
            on_right > 300,
            "the right block stays an obstacle ({on_right} points)"
        );

        let both = mask(&|x, y| {
            if left(x, y) {
                1
            } else if right(x, y) {
                2
            } else {
                0
            }
        });
        let (_, sv) = prepare(cloud(), viewpoint, false, &pre, true, 0, Some(&both)).unwrap();
        let labels: Vec<Option<u16>> = sv.summary.clusters.iter().map(|k| k.mask_label).collect();
        assert_eq!(labels, vec![Some(1), Some(2)]);
        assert!(
            sv.contact_points().is_none(),
            "every object may take contacts"
        );

        let nothing_left = mask(&|x, _| if x > 0.3 { 9 } else { 0 });
        let e = prepare(
            cloud(),
            viewpoint,
            false,
            &pre,
            true,
            0,
            Some(&nothing_left),
        )
        .err()
        .expect("no object on the mask")
        .to_string();
        assert!(
            e.contains("0 grasps: no object") && e.contains("mask"),
            "{e}"
        );
    }

    #[test]
    fn views_resolve() {
        let one = cloud(vec![[0.0; 3]]);
        let two = cloud(vec![[0.0; 3], [1.0; 3]]);
        let none = cloud(vec![]);
        assert!(matches!(
            Views::Auto.resolve(&one).unwrap(),
            Mode::Single { assumed: false, .. }
        ));
        assert_eq!(Views::Auto.resolve(&two).unwrap(), Mode::Multi);
        assert_eq!(Views::Auto.resolve(&none).unwrap(), Mode::Multi);
        assert_eq!(Views::Multi.resolve(&one).unwrap(), Mode::Multi);
        assert!(matches!(
            Views::Single.resolve(&none).unwrap(),
            Mode::Single { assumed: true, .. }
        ));
        let e = Views::Single.resolve(&two).unwrap_err().to_string();
        assert!(e.contains("needs one viewpoint; the input has 2"), "{e}");
    }
}
