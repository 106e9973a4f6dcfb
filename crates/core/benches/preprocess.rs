//! The preprocessing steps of `detect`, one by one, on a real 104 k-point scene (GPD's
//! `table_mug.pcd`), on the cracker-box mesh sampled to 100 k points and on a real 307 k-pixel
//! depth image (GQ-CNN's Primesense view, the single-view path's input):
//! `cargo bench -p rcvgrasp-core --bench preprocess` (needs `../shared/data` beside the checkout).
//! Also cutting the 200 patches of a detection.
use criterion::{criterion_group, criterion_main, Criterion};
use rayon::prelude::*;
use rcvgrasp_core::cloud::index::CloudIndex;
use rcvgrasp_core::cloud::io::{load_cloud, load_depth, load_intrinsics, LoadOptions};
use rcvgrasp_core::cloud::preprocess::{
    estimate_normals, remove_plane_ransac, remove_statistical_outliers, voxel_downsample,
};
use rcvgrasp_core::cloud::segmentation::{
    euclidean_clusters, CLUSTER_TOLERANCE, MIN_CLUSTER_POINTS,
};
use rcvgrasp_core::detect::sampling::{sample_centres, Sampling};
use rcvgrasp_core::detect::{ExtractMode, PatchExtractor};
use rcvgrasp_core::patch::PatchSpec;
use std::path::Path;

fn needs<T>(e: rcvgrasp_core::CoreError) -> T {
    panic!("{e} (the benchmark needs ../shared/data)")
}

fn preprocess(c: &mut Criterion) {
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    let primesense = shared.join("scenes/gqcnn_primesense_single_object");
    let depth = load_depth(
        primesense.join("depth_0.npy"),
        load_intrinsics(primesense.join("primesense.intr")).unwrap_or_else(needs),
    )
    .unwrap_or_else(needs);
    let mut inputs = vec![("primesense_depth", depth)];
    for (name, rel) in [
        ("table_mug", "scenes/gpd/table_mug.pcd"),
        ("cracker_100k", "meshes/ycb/003_cracker_box.ply"),
    ] {
        let cloud = load_cloud(&shared.join(rel), &LoadOptions::default())
            .unwrap_or_else(needs)
            .0;
        inputs.push((name, cloud));
    }
    for (name, cloud) in inputs {
        let voxelised = voxel_downsample(&cloud, 0.001);
        let mut bare = voxelised.clone();
        bare.normals = None;
        let objects = remove_plane_ransac(&voxelised, 0.005, 500, 0).0;
        let mut g = c.benchmark_group(format!("preprocess {name}"));
        g.sample_size(10);
        g.bench_function("voxel 1 mm", |b| b.iter(|| voxel_downsample(&cloud, 0.001)));
        g.bench_function("outliers (16, 2.5) after voxel", |b| {
            b.iter(|| remove_statistical_outliers(&voxelised, 16, 2.5))
        });
        g.bench_function("plane RANSAC 10 mm", |b| {
            b.iter(|| remove_plane_ransac(&voxelised, 0.01, 500, 0))
        });
        g.bench_function("kd-tree build", |b| {
            b.iter(|| CloudIndex::new(&voxelised.points))
        });
        g.bench_function("normals (k = 30) after voxel", |b| {
            b.iter(|| estimate_normals(&mut bare.clone(), 30))
        });
        g.bench_function("clusters after RANSAC 5 mm", |b| {
            b.iter(|| euclidean_clusters(&objects.points, CLUSTER_TOLERANCE, MIN_CLUSTER_POINTS))
        });
        g.finish();
    }
}

/// Cutting the 200 patches of `detect` (farthest-point contacts, 1 mm voxels, normals given) on
/// the cracker box sampled to 100 k points.
fn patches(c: &mut Criterion) {
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    let cloud = load_cloud(
        &shared.join("meshes/ycb/003_cracker_box.ply"),
        &LoadOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e} (the benchmark needs ../shared/data)"))
    .0;
    let cloud = voxel_downsample(&cloud, 0.001);
    let index = CloudIndex::new(&cloud.points);
    let picks = sample_centres(&cloud.points, 200, Sampling::Farthest, 0);
    let extractor = PatchExtractor::new(PatchSpec::default(), ExtractMode::Extent);
    let mut g = c.benchmark_group("patches cracker_100k");
    g.sample_size(10);
    g.bench_function("cut 200 (extent mode)", |b| {
        b.iter(|| {
            picks
                .par_iter()
                .filter_map(|&i| extractor.extract(&cloud, &index, i))
                .count()
        })
    });
    g.finish();
}

criterion_group!(benches, preprocess, patches);
criterion_main!(benches);
