//! The whole detection pipeline (library call, cloud already loaded, default options, shipped
//! mechanics model, piper gripper) on three inputs, and parsing a 100 k-point binary PLY and PCD:
//! `cargo bench -p rcvgrasp-model --bench detect` (needs `../shared/data` beside the checkout).
//!
//! After each `detect` benchmark the per-stage medians of 10 more runs are printed (the stages of
//! `--timings`); the stage medians add up to about the median total.
use criterion::{criterion_group, criterion_main, Criterion};

// The allocator of the `rcvgrasp` binary: the pipeline's short-lived buffers cost page faults
// with the system allocator (~10 % of the time).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
use rcvgrasp_core::cloud::io::{load_cloud, load_mesh, LoadOptions, Units};
use rcvgrasp_core::cloud::PointCloud;
use rcvgrasp_core::detect::gripper::Gripper;
use rcvgrasp_core::detect::options::DetectOptions;
use rcvgrasp_core::sensing::{rendered_cloud, SensorSetup};
use rcvgrasp_model::{LearnedScorer, ShippedModel};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn shared(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(rel)
}

/// The three benchmark inputs with the options a user would give them.
fn inputs() -> Vec<(&'static str, PointCloud, DetectOptions)> {
    let load = |rel: &str| {
        load_cloud(&shared(rel), &LoadOptions::default())
            .unwrap_or_else(|e| panic!("{e} (the benchmark needs ../shared/data)"))
            .0
    };
    let mug = load("scenes/gpd/table_mug.pcd");
    let cracker = load("meshes/ycb/003_cracker_box.ply");
    let mustard = load_mesh(shared("meshes/ycb/006_mustard_bottle.ply"), Units::Auto).unwrap();
    let rendered = rendered_cloud(&mustard, &SensorSetup::default(), 0).unwrap();
    let table_removed = DetectOptions {
        remove_plane_mm: Some(10.0),
        ..Default::default()
    };
    vec![
        ("table_mug.pcd (104 k, table removed)", mug, table_removed),
        (
            "cracker box (100 k mesh samples)",
            cracker,
            DetectOptions::default(),
        ),
        (
            "mustard, rendered two-view",
            rendered,
            DetectOptions::default(),
        ),
    ]
}

fn stage_medians(
    cloud: &PointCloud,
    opts: &DetectOptions,
    gripper: &Gripper,
    scorer: &LearnedScorer,
) -> BTreeMap<String, f64> {
    let mut runs: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for _ in 0..10 {
        let d = opts.run(cloud.clone(), gripper, scorer).unwrap();
        for (stage, ms) in d.stats.timings_ms {
            runs.entry(stage).or_default().push(ms);
        }
    }
    runs.into_iter()
        .map(|(stage, mut v)| {
            v.sort_by(f64::total_cmp);
            (stage, v[v.len() / 2])
        })
        .collect()
}

fn detect(c: &mut Criterion) {
    let scorer = LearnedScorer::shipped(ShippedModel::Mechanics).expect("built-in weights");
    let gripper = Gripper::preset("piper").expect("preset");
    let mut g = c.benchmark_group("detect");
    g.sample_size(10);
    for (name, cloud, opts) in inputs() {
        g.bench_function(name, |b| {
            b.iter(|| opts.run(cloud.clone(), &gripper, &scorer).unwrap())
        });
        let stages = stage_medians(&cloud, &opts, &gripper, &scorer);
        let line: Vec<String> = stages
            .iter()
            .map(|(s, ms)| format!("{s} {ms:.1}"))
            .collect();
        println!("stage medians (ms), {name}: {}", line.join(", "));
    }
    g.finish();
}

fn binary_ply(points: &[[f32; 3]]) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\nend_header\n",
        points.len()
    )
    .into_bytes();
    out.extend(points.iter().flatten().flat_map(|v| v.to_le_bytes()));
    out
}

fn binary_pcd(points: &[[f32; 3]]) -> Vec<u8> {
    let n = points.len();
    let mut out = format!(
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n\
         WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA binary\n"
    )
    .into_bytes();
    out.extend(points.iter().flatten().flat_map(|v| v.to_le_bytes()));
    out
}

fn parsing(c: &mut Criterion) {
    let mesh = load_mesh(shared("meshes/ycb/003_cracker_box.ply"), Units::Auto).unwrap();
    let cloud = rcvgrasp_core::cloud::io::sample_mesh(&mesh, 100_000, 0).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let ply = dir.path().join("cloud.ply");
    let pcd = dir.path().join("cloud.pcd");
    std::fs::write(&ply, binary_ply(&cloud.points)).unwrap();
    std::fs::write(&pcd, binary_pcd(&cloud.points)).unwrap();
    let opts = LoadOptions::default();
    let mut g = c.benchmark_group("parse 100 k points");
    g.sample_size(20);
    g.bench_function("binary PLY", |b| {
        b.iter(|| load_cloud(&ply, &opts).unwrap())
    });
    g.bench_function("binary PCD", |b| {
        b.iter(|| load_cloud(&pcd, &opts).unwrap())
    });
    g.finish();
}

criterion_group!(benches, detect, parsing);
criterion_main!(benches);
