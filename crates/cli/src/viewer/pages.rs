//! The two pages rcvgrasp writes: `detect --html` (the returned grasps coloured by score) and the
//! `eval-objects` page of one object (each method's top grasps on one cloud, green when valid on
//! the true mesh, red with the reason).
use super::points::{PointSet, PAGE_POINT_CAP};
use super::scene::{default_view, Legend, PageData, PageGrasp, SCHEMA};
use rcvgrasp_core::cloud::PointCloud;
use rcvgrasp_core::detect::gripper::Gripper;
use rcvgrasp_core::detect::pipeline::Detection;
use rcvgrasp_core::geometry::{mean, P3};
use rcvgrasp_core::io_util::write_atomic;
use rcvgrasp_core::object_eval::{ObjectReport, HEADLINE_MU};
use rcvgrasp_core::sensing::CloudKind;
use std::path::Path;

/// Seed of the page's point down-sampling (fixed: the same input gives the same page).
const PAGE_SEED: u64 = 0x5ee;

/// The `detect` page: the preprocessed cloud the grasps were found on and every returned grasp.
pub fn detect_page(d: &Detection, gripper: &Gripper, inputs: &str) -> PageData {
    let centre = mean(d.cloud.points.iter().copied());
    let (up, view) = default_view(&d.cloud.viewpoints, centre);
    // Single views: the measured points and the hypothesised hidden side as separate sets, the
    // latter behind its own toggle.
    let (observed, hypothesised): (Vec<P3>, Vec<P3>) = {
        let (o, h): (Vec<_>, Vec<_>) = d
            .cloud
            .points
            .iter()
            .enumerate()
            .partition(|(k, _)| !d.hypothesised.get(*k).copied().unwrap_or(false));
        (
            o.into_iter().map(|(_, p)| *p).collect(),
            h.into_iter().map(|(_, p)| *p).collect(),
        )
    };
    let cloud = PointSet::new(&observed, None, PAGE_POINT_CAP, PAGE_SEED);
    let hypothesised = (!hypothesised.is_empty())
        .then(|| PointSet::new(&hypothesised, None, PAGE_POINT_CAP, PAGE_SEED));
    PageData {
        schema: SCHEMA,
        title: format!("{} grasps on {inputs}", d.grasps.len()),
        summary: format!(
            "gripper {} ({:.0}–{:.0} mm); {} of {} cloud points shown (at most {PAGE_POINT_CAP}); boxes are the collision model's fingers and palm at each grasp's opening",
            gripper.name,
            gripper.min_opening_m * 1e3,
            gripper.max_opening_m * 1e3,
            cloud.count,
            cloud.total
        ),
        legend: Legend {
            kind: "score",
            text: "cloud coloured by height".into(),
        },
        up,
        view,
        cloud,
        hypothesised,
        grasps: d
            .grasps
            .iter()
            .enumerate()
            .map(|(k, g)| PageGrasp::new(k + 1, g, gripper))
            .collect(),
    }
}

/// The `eval-objects` page of `object` on its `kind` cloud (`cloud`, in the mesh frame), seen
/// along `view` with `up` up: each method's returned grasps (top 10), checked at μ = 0.5.
pub fn object_page(
    object: &ObjectReport,
    kind: CloudKind,
    cloud: &PointCloud,
    gripper: &Gripper,
    (view, up): (P3, P3),
) -> PageData {
    let points = PointSet::new(&cloud.points, None, PAGE_POINT_CAP, PAGE_SEED);
    let mut grasps = Vec::new();
    for r in object.results.iter().filter(|r| r.cloud == kind) {
        for (k, (g, outcome)) in r.detected.iter().zip(&r.grasps).enumerate() {
            let failure = outcome.check.failure(HEADLINE_MU).map(String::from);
            grasps.push(PageGrasp::new(k + 1, g, gripper).checked(&r.method, failure));
        }
    }
    let valid = grasps.iter().filter(|g| g.valid == Some(true)).count();
    PageData {
        schema: SCHEMA,
        title: format!("{}: top grasps on the {} cloud", object.object, kind.name()),
        summary: format!(
            "{valid} of {} grasps valid on the true mesh at μ = {HEADLINE_MU} (real contacts found, opening in the gripper's range, no collision, contact line inside both friction cones); gripper {}; {} of {} cloud points shown",
            grasps.len(),
            gripper.name,
            points.count,
            points.total
        ),
        legend: Legend {
            kind: "validity",
            text: format!("valid at μ = {HEADLINE_MU} on the true mesh; cloud coloured by height"),
        },
        up,
        view,
        cloud: points,
        hypothesised: None,
        grasps,
    }
}

/// [`object_page`] written to `path` (atomically: no partial page).
pub fn write_object_page(
    path: &Path,
    object: &ObjectReport,
    kind: CloudKind,
    cloud: &PointCloud,
    gripper: &Gripper,
    view_up: (P3, P3),
) -> anyhow::Result<()> {
    let page = super::page_html(&object_page(object, kind, cloud, gripper, view_up))?;
    write_atomic(path, page.as_bytes())?;
    Ok(())
}
