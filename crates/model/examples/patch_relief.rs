//! How often the extractor's patches leave the tangent plane by more than the patch is wide: a
//! node can only get such a height by extrapolation, never from a point (the extractor uses only
//! points within half the side of the plane). Patches at every 250th point of 100 000 samples of
//! each dev mesh, and the ACRONYM mug's 3 658 contact patches (150 000 samples).
//!
//! `cargo run --release -p rcvgrasp-model --example patch_relief` (needs `../shared/data`).
use rcvgrasp_core::cloud::index::CloudIndex;
use rcvgrasp_core::cloud::io::{load_mesh, sample_mesh, Units};
use rcvgrasp_core::datasets::load_acronym_npy;
use rcvgrasp_core::detect::{ExtractMode, PatchExtractor};
use rcvgrasp_core::geometry::{dot, mean, normalize, sub};
use rcvgrasp_core::object_eval::acronym_patches;
use rcvgrasp_core::patch::{Patch, PatchSpec};
fn relief(p: &Patch) -> f32 {
    let c = mean(p.xyz());
    let n = normalize(
        p.points
            .iter()
            .fold([0.0; 3], |a, q| [a[0] + q[3], a[1] + q[4], a[2] + q[5]]),
    );
    p.xyz().map(|x| dot(sub(x, c), n).abs()).fold(0.0, f32::max)
}
fn report(name: &str, ps: &[Patch]) {
    let r: Vec<f32> = ps.iter().map(relief).collect();
    let big = |t: f32| r.iter().filter(|&&x| x > t).count();
    println!(
        "{name:30} patches {:5}  max|h| > 10 mm: {:4}  > 20 mm: {:4}  > 100 mm: {:4}",
        r.len(),
        big(0.010),
        big(0.020),
        big(0.100)
    );
}
fn main() {
    let dir = std::path::Path::new("../shared/data/grasps/acronym");
    let mesh = load_mesh(dir.join("Mug_scaled_metres.ply"), Units::Metres).unwrap();
    let (t, ok) = load_acronym_npy(
        dir.join("Mug_grasps_transforms.npy"),
        dir.join("Mug_grasps_success.npy"),
    )
    .unwrap();
    let prep = acronym_patches(&mesh, &t, &ok, &PatchSpec::default(), 150_000, 1).unwrap();
    report("acronym mug", &prep.patches);
    for p in [
        "linemod/ape.ply",
        "ycb/048_hammer.ply",
        "ycb/003_cracker_box.ply",
        "ycb/035_power_drill.ply",
        "ycb/006_mustard_bottle.ply",
        "ycb/013_apple.ply",
        "ycb/044_flat_screwdriver.ply",
    ] {
        let p = std::path::Path::new("../shared/data/meshes").join(p);
        let Ok(mesh) = load_mesh(&p, Units::Auto) else {
            continue;
        };
        let cloud = sample_mesh(&mesh, 100_000, 1).unwrap();
        let kd = CloudIndex::new(&cloud.points);
        let ex = PatchExtractor::new(PatchSpec::default(), ExtractMode::Extent);
        let ps: Vec<Patch> = (0..cloud.points.len())
            .step_by(250)
            .filter_map(|i| ex.extract(&cloud, &kd, i))
            .collect();
        report(&p.file_name().unwrap().to_string_lossy(), &ps);
    }
}
