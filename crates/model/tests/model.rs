//! The learned scorer's contract without burn: it saves and loads exactly, the fast path equals
//! the slow one, the built-in weights are good, and bad weights files are refused.
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rcvgrasp_core::geometry::{dot, sub, P3};
use rcvgrasp_core::scorer::PairScorer;
use rcvgrasp_core::synth::{Generator, Preset, SynthConfig};
use rcvgrasp_core::{Patch, PatchSpec};
use rcvgrasp_model::preprocess::{local_frame, nearest, Prepared};
use rcvgrasp_model::weights::{self, NamedTensor, Tensors, WeightsHeader};
use rcvgrasp_model::{LearnedScorer, NetConfig, ShippedModel};
use std::path::{Path, PathBuf};

mod common;
use common::twenty_patches;

/// Tensors of architecture `cfg` with seeded random values (He-like scale).
fn random_tensors(cfg: &NetConfig, seed: u64) -> Tensors {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Tensors::new();
    for (name, d_in, d_out) in cfg.layers() {
        let s = (2.0 / d_in as f32).sqrt();
        let w = (0..d_in * d_out).map(|_| rng.gen_range(-s..s)).collect();
        let b = (0..d_out).map(|_| rng.gen_range(-0.1..0.1)).collect();
        out.insert(
            format!("{name}.weight"),
            NamedTensor {
                shape: vec![d_in, d_out],
                values: w,
            },
        );
        out.insert(
            format!("{name}.bias"),
            NamedTensor {
                shape: vec![d_out],
                values: b,
            },
        );
    }
    out
}

fn header(cfg: &NetConfig) -> WeightsHeader {
    WeightsHeader::new(
        cfg.clone(),
        PatchSpec::default(),
        Default::default(),
        serde_json::json!({}),
    )
}

/// A scorer with random weights and the file it was saved to.
fn random_scorer(dir: &Path) -> (LearnedScorer, PathBuf) {
    let cfg = NetConfig::default();
    let tensors = random_tensors(&cfg, 3);
    let path = dir.join("w.safetensors");
    weights::save(&tensors, &header(&cfg), &path).unwrap();
    (
        LearnedScorer::from_parts(header(&cfg), &tensors).unwrap(),
        path,
    )
}

#[test]
fn save_load_and_batching_do_not_change_scores() {
    let t = tempfile::tempdir().unwrap();
    let (scorer, path) = random_scorer(t.path());
    let loaded = LearnedScorer::load(&path).unwrap();
    let samples = Generator::new(SynthConfig::default(), 5)
        .unwrap()
        .samples(0, 12);
    let pairs: Vec<_> = samples.iter().map(|s| s.pair.clone()).collect();
    let a = scorer.score_pairs(&pairs).unwrap();
    let b = loaded.score_pairs(&pairs).unwrap();
    assert_eq!(a, b);
    let alone = scorer.score_pairs(&pairs[3..4]).unwrap()[0];
    assert!(
        (alone - a[3]).abs() < 1e-5,
        "alone {alone} in batch {}",
        a[3]
    );
}

#[test]
fn encode_once_equals_the_per_pair_path() {
    let t = tempfile::tempdir().unwrap();
    let (scorer, _) = random_scorer(t.path());
    let samples = Generator::new(SynthConfig::default(), 6)
        .unwrap()
        .samples(0, 10);
    let patches: Vec<_> = samples
        .iter()
        .flat_map(|s| [s.pair.a.clone(), s.pair.b.clone()])
        .collect();
    let prepared = scorer.prepare(&patches).unwrap();
    let pairs: Vec<(usize, usize)> = (0..20)
        .flat_map(|i| (0..20).filter(move |&j| j != i).map(move |j| (i, j)))
        .collect();
    let (fast, _) = scorer.score_prepared(&prepared, &pairs);
    let slow = scorer.score_per_pair(&prepared, &pairs);
    let worst = fast
        .iter()
        .zip(&slow)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "largest difference {worst}");
}

#[test]
fn built_in_weights_score_the_reference_test_set() {
    let scorer = LearnedScorer::shipped(ShippedModel::Thesis).unwrap();
    assert_eq!(*scorer.spec(), PatchSpec::default());
    let p = Preset::ReferenceTest;
    let samples = Generator::new(p.config(), p.seed())
        .unwrap()
        .samples(0, 400);
    let report = rcvgrasp_core::pair_metrics::evaluate(&scorer, &samples, 0.5).unwrap();
    assert!(report.accuracy >= 0.97, "{}", report.to_text());
}

/// The error message of loading `bytes` as a weights file named `name`.
fn load_error(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    let e = LearnedScorer::load(&p)
        .err()
        .expect("must be refused")
        .to_string();
    assert!(e.contains(name), "the message names the file: {e}");
    e
}

#[test]
fn bad_weights_files_are_refused_with_the_file_name() {
    let t = tempfile::tempdir().unwrap();
    let (_, good) = random_scorer(t.path());
    let e = LearnedScorer::load(&t.path().join("missing.safetensors"))
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("missing.safetensors") && e.contains("cannot read"),
        "{e}"
    );
    let e = load_error(t.path(), "garbage.safetensors", b"hello");
    assert!(e.contains("not a safetensors"), "{e}");
    let bytes = std::fs::read(&good).unwrap();
    let e = load_error(
        t.path(),
        "truncated.safetensors",
        &bytes[..bytes.len() - 100],
    );
    assert!(e.contains("truncated") || e.contains("corrupt"), "{e}");
    let e = load_error(t.path(), "header-only.safetensors", &bytes[..40]);
    assert!(e.contains("truncated"), "{e}");
}

/// Saves `tensors` under a header of `cfg` and returns the load error.
fn forged_error(dir: &Path, name: &str, cfg: &NetConfig, tensors: &Tensors) -> String {
    let bytes = weights::to_bytes(tensors, &header(cfg));
    load_error(dir, name, &bytes)
}

#[test]
fn headers_and_tensors_that_do_not_fit_are_refused() {
    let t = tempfile::tempdir().unwrap();
    let cfg = NetConfig::default();
    let good = random_tensors(&cfg, 1);
    // The header claims another architecture than the tensors hold.
    let other = NetConfig {
        head: vec![32, 16],
        ..cfg.clone()
    };
    let e = forged_error(t.path(), "wrong-arch.safetensors", &other, &good);
    assert!(
        e.contains("head.first.weight") && e.contains("needs"),
        "{e}"
    );
    // A tensor is missing.
    let mut missing = good.clone();
    missing.remove("encoder.sa2.layers.1.bias");
    let e = forged_error(t.path(), "missing-tensor.safetensors", &cfg, &missing);
    assert!(
        e.contains("encoder.sa2.layers.1.bias") && e.contains("missing"),
        "{e}"
    );
    // A non-finite weight.
    let mut nan = good.clone();
    nan.get_mut("head.out.weight").unwrap().values[0] = f32::NAN;
    let e = forged_error(t.path(), "nan.safetensors", &cfg, &nan);
    assert!(e.contains("non-finite"), "{e}");
    // Invalid architectures, each with its reason.
    for (name, bad, needle) in [
        (
            "empty-layers.safetensors",
            NetConfig {
                sa2: vec![],
                ..cfg.clone()
            },
            "`sa2` is empty",
        ),
        (
            "k1.safetensors",
            NetConfig {
                k1: 5000,
                ..cfg.clone()
            },
            "k1 = 5000",
        ),
        (
            "s2.safetensors",
            NetConfig {
                s2: 65,
                ..cfg.clone()
            },
            "s2 = 65",
        ),
        (
            "k2.safetensors",
            NetConfig {
                k2: 0,
                ..cfg.clone()
            },
            "k2 = 0",
        ),
        (
            "width.safetensors",
            NetConfig {
                global: vec![128, 1 << 20],
                ..cfg.clone()
            },
            "width",
        ),
    ] {
        let e = forged_error(t.path(), name, &bad, &good);
        assert!(e.contains(needle), "{name}: {e}");
    }
    // Another schema.
    let mut h = header(&cfg);
    h.schema = "rcvgrasp.weights/9".into();
    let e = load_error(
        t.path(),
        "schema.safetensors",
        &weights::to_bytes(&good, &h),
    );
    assert!(e.contains("schema"), "{e}");
}

#[test]
fn every_built_in_model_loads() {
    for m in ShippedModel::ALL {
        let s = LearnedScorer::shipped(m).unwrap();
        assert_eq!(s.header().schema, weights::WEIGHTS_SCHEMA, "{}", m.name());
    }
}
#[test]
fn non_finite_points_are_an_error_not_a_score() {
    let t = tempfile::tempdir().unwrap();
    let (scorer, _) = random_scorer(t.path());
    let mut s = Generator::new(SynthConfig::default(), 2).unwrap().sample(0);
    s.pair.a.points[17][1] = f32::NAN;
    let e = scorer.score_pairs(&[s.pair]).unwrap_err().to_string();
    assert!(e.contains("non-finite"), "{e}");
}

#[test]
fn fast_prepare_is_bit_identical_to_the_reference() {
    let spec = PatchSpec::default();
    let cfg = NetConfig::default();
    let p = Preset::ReferenceTest;
    let mut patches: Vec<_> = Generator::new(p.config(), p.seed())
        .unwrap()
        .samples(0, 150)
        .iter()
        .flat_map(|s| [s.pair.a.clone(), s.pair.b.clone()])
        .collect();
    patches.extend(twenty_patches(11));
    // A perfectly regular flat grid: many exactly tied distances (exercises the fallback).
    let mut flat = patches[0].clone();
    let g = spec.grid;
    for (k, pt) in flat.points.iter_mut().enumerate() {
        let (r, c) = ((k / g) as f32, (k % g) as f32);
        *pt = [c * 0.001, r * 0.001, 0.0, 0.0, 0.0, 1.0];
    }
    patches.push(flat);
    for (k, patch) in patches.iter().enumerate() {
        let a = rcvgrasp_model::grouping::prepare(patch, &spec, &cfg);
        let b = reference_prepare(patch, &spec, &cfg);
        assert!(a == b, "patch {k}: fast prepare differs from the reference");
    }
}

/// The plain algorithms the fast grouping must reproduce bit for bit: farthest-point sampling from
/// point 0 (first maximum wins) and brute-force kNN ordered by distance, then index.
fn reference_prepare(patch: &Patch, spec: &PatchSpec, cfg: &NetConfig) -> Prepared {
    fn farthest_points(pts: &[P3], m: usize) -> Vec<usize> {
        let mut dist = vec![f32::INFINITY; pts.len()];
        let mut out = Vec::with_capacity(m);
        let mut cur = 0;
        for _ in 0..m {
            out.push(cur);
            let mut best = (0, -1.0f32);
            for (i, p) in pts.iter().enumerate() {
                let d = sub(*p, pts[cur]);
                dist[i] = dist[i].min(dot(d, d));
                if dist[i] > best.1 {
                    best = (i, dist[i]);
                }
            }
            cur = best.0;
        }
        out
    }
    let (centre, normal, xyz, normals) = local_frame(patch, spec);
    let mut scratch = Vec::new();
    let c1xyz: Vec<P3> = farthest_points(&xyz, cfg.s1)
        .iter()
        .map(|&i| xyz[i])
        .collect();
    let mut sa1 = Vec::new();
    for c in &c1xyz {
        for j in nearest(&xyz, c, cfg.k1, &mut scratch) {
            let (p, q) = (xyz[j as usize], normals[j as usize]);
            sa1.extend_from_slice(&[p[0] - c[0], p[1] - c[1], p[2] - c[2], q[0], q[1], q[2]]);
        }
    }
    let (mut sa2_idx, mut sa2_rel, mut glob) = (Vec::new(), Vec::new(), Vec::new());
    for ci in farthest_points(&c1xyz, cfg.s2) {
        let c = c1xyz[ci];
        glob.extend_from_slice(&c);
        for j in nearest(&c1xyz, &c, cfg.k2, &mut scratch) {
            let p = c1xyz[j as usize];
            sa2_idx.push(j);
            sa2_rel.extend_from_slice(&[p[0] - c[0], p[1] - c[1], p[2] - c[2]]);
        }
    }
    Prepared {
        centre,
        normal,
        sa1,
        sa2_idx,
        sa2_rel,
        glob,
    }
}

#[test]
fn grouping_a_non_finite_patch_does_not_panic() {
    let spec = PatchSpec::default();
    let cfg = NetConfig::default();
    let mut patch = twenty_patches(3).remove(0);
    patch.points[5][0] = f32::NAN;
    patch.points[9][2] = f32::INFINITY;
    let p = rcvgrasp_model::grouping::prepare(&patch, &spec, &cfg);
    assert_eq!(p.sa2_idx.len(), cfg.s2 * cfg.k2);
}
