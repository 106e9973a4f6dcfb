//! The learned scorer's contract: it learns, it saves and loads exactly, the fast path equals the
//! slow one, the shipped weights are good, and bad input is refused.
use burn::tensor::Device;
use rcvgrasp_core::scorer::PairScorer;
use rcvgrasp_core::synth::{Generator, Preset, SynthConfig};
use rcvgrasp_core::PatchSpec;
use rcvgrasp_model::train::{train, TrainConfig};
use rcvgrasp_model::weights::{self, WeightsHeader};
use rcvgrasp_model::{LearnedScorer, Net, NetConfig};
use std::path::Path;

const SHIPPED: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../weights/rcvgrasp-pointnet.rcvg"
);

fn random_scorer(seed_dir: &Path) -> (LearnedScorer, std::path::PathBuf) {
    let cfg = NetConfig::default();
    let net = Net::new(&cfg, &Device::flex());
    let header = WeightsHeader {
        net: cfg.clone(),
        spec: PatchSpec::default(),
        constraints: Default::default(),
        training: serde_json::json!({}),
    };
    let path = seed_dir.join("w.rcvg");
    weights::save(&net, &header, &path).unwrap();
    (
        LearnedScorer::from_net(net, cfg, PatchSpec::default(), Device::flex()),
        path,
    )
}

#[test]
fn a_short_training_run_learns() {
    let t = tempfile::tempdir().unwrap();
    let cfg = TrainConfig {
        epochs: 3,
        epoch_pairs: 640,
        val_pairs: 400,
        lr_step_epochs: 10,
        ..Default::default()
    };
    let m = train(&cfg, t.path(), false, serde_json::json!({})).unwrap();
    assert_eq!(m.len(), 3);
    assert!(m[2].train_loss < m[0].train_loss, "{m:?}");
    assert!(
        m[2].val_accuracy > 0.75,
        "validation accuracy {}",
        m[2].val_accuracy
    );
    // Resuming continues where the run stopped.
    let more = TrainConfig { epochs: 4, ..cfg };
    let m2 = train(&more, t.path(), true, serde_json::json!({})).unwrap();
    assert_eq!(m2.len(), 1);
    assert_eq!(m2[0].epoch, 4);
}

#[test]
fn save_load_and_batching_do_not_change_scores() {
    let t = tempfile::tempdir().unwrap();
    let (scorer, path) = random_scorer(t.path());
    let loaded = LearnedScorer::load(&path, &PatchSpec::default()).unwrap();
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
fn shipped_weights_score_the_reference_test_set() {
    let scorer = LearnedScorer::load(Path::new(SHIPPED), &PatchSpec::default()).unwrap();
    let p = Preset::ReferenceTest;
    let samples = Generator::new(p.config(), p.seed())
        .unwrap()
        .samples(0, 400);
    let report = rcvgrasp_core::eval::evaluate(&scorer, &samples, 0.5).unwrap();
    assert!(report.accuracy >= 0.97, "{}", report.to_text());
}

#[test]
fn bad_weights_files_are_refused_with_the_file_name() {
    let t = tempfile::tempdir().unwrap();
    let (_, good) = random_scorer(t.path());
    let spec = PatchSpec::default();
    let missing = t.path().join("missing.rcvg");
    assert!(LearnedScorer::load(&missing, &spec)
        .err()
        .unwrap()
        .to_string()
        .contains("missing.rcvg"));
    let garbage = t.path().join("garbage.rcvg");
    std::fs::write(&garbage, b"hello").unwrap();
    assert!(LearnedScorer::load(&garbage, &spec)
        .err()
        .unwrap()
        .to_string()
        .contains("magic"));
    let bytes = std::fs::read(&good).unwrap();
    let truncated = t.path().join("truncated.rcvg");
    std::fs::write(&truncated, &bytes[..bytes.len() - 100]).unwrap();
    assert!(LearnedScorer::load(&truncated, &spec)
        .err()
        .unwrap()
        .to_string()
        .contains("truncated.rcvg"));
    let other = PatchSpec { side: 0.03, ..spec };
    assert!(LearnedScorer::load(&good, &other)
        .err()
        .unwrap()
        .to_string()
        .contains("patch spec"));
    // A header that claims another architecture than the tensors hold.
    let (mut header, body) = weights::read_header(&good).unwrap();
    header.net.head = vec![32, 16];
    let json = serde_json::to_vec(&header).unwrap();
    let mut forged = b"RCVGRASP-W1\n".to_vec();
    forged.extend_from_slice(&(json.len() as u64).to_le_bytes());
    forged.extend_from_slice(&json);
    forged.extend_from_slice(&body);
    let wrong = t.path().join("wrong-arch.rcvg");
    std::fs::write(&wrong, forged).unwrap();
    assert!(LearnedScorer::load(&wrong, &spec)
        .err()
        .unwrap()
        .to_string()
        .contains("architecture"));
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

fn twenty_patches(seed: u64) -> Vec<rcvgrasp_core::Patch> {
    Generator::new(SynthConfig::default(), seed)
        .unwrap()
        .samples(0, 10)
        .iter()
        .flat_map(|s| [s.pair.a.clone(), s.pair.b.clone()])
        .collect()
}

#[test]
fn fast_net_equals_the_burn_path() {
    use rcvgrasp_model::batch::{pair_tensor, PatchBatch};
    use rcvgrasp_model::inference::FastNet;
    use rcvgrasp_model::preprocess::Prepared;
    let cfg = NetConfig::default();
    let device = Device::flex();
    let net = Net::new(&cfg, &device);
    let fast = FastNet::from_net(&net, &cfg);
    let scorer = LearnedScorer::from_net(
        net.clone(),
        cfg.clone(),
        PatchSpec::default(),
        device.clone(),
    );
    let prepared = scorer.prepare(&twenty_patches(7)).unwrap();
    let n = prepared.len();
    let pairs: Vec<(usize, usize)> = (0..n)
        .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
        .collect();
    let worst = |a: &[f32], b: &[f32]| {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f32, f32::max)
    };
    // Features.
    let refs: Vec<&Prepared> = prepared.iter().collect();
    let f_burn = net.encode(&PatchBatch::new(&refs, &cfg, &device), &cfg);
    let f_fast = fast.encode(&prepared);
    let fb = f_burn.clone().into_data().try_to_vec::<f32>().unwrap();
    let d = worst(&f_fast, &fb);
    assert!(d < 1e-4, "features differ by {d}");
    // Logits of every ordered pair, split head.
    let terms = net.head_terms(f_burn, &cfg);
    let idx = |sel: fn(&(usize, usize)) -> usize| {
        let v: Vec<i64> = pairs.iter().map(|p| sel(p) as i64).collect();
        burn::tensor::Tensor::<1, burn::tensor::Int>::from_data(
            burn::tensor::TensorData::new(v, [pairs.len()]),
            &device,
        )
    };
    let g: Vec<(&Prepared, &Prepared)> = pairs
        .iter()
        .map(|&(i, j)| (&prepared[i], &prepared[j]))
        .collect();
    let l_burn = net
        .head_from_terms(
            &terms,
            idx(|p| p.0),
            idx(|p| p.1),
            pair_tensor(&g, &device),
            &cfg,
        )
        .into_data()
        .try_to_vec::<f32>()
        .unwrap();
    let l_fast = fast.score_logits(&prepared, &pairs);
    let d = worst(&l_fast, &l_burn);
    eprintln!("FastNet vs burn: logits differ by at most {d:e}");
    assert!(d < 1e-4, "logits differ by {d}");
    // The per-pair (unsplit head) path gives the same logits too.
    let d = worst(&fast.per_pair_logits(&prepared, &pairs), &l_burn);
    assert!(d < 1e-4, "per-pair logits differ by {d}");
    // And the scorer's probabilities on both backends.
    let (p_fast, _) = scorer.score_prepared(&prepared, &pairs);
    let (p_burn, _) = scorer.score_prepared_burn(&prepared, &pairs);
    let d = worst(&p_fast, &p_burn);
    assert!(d < 1e-5, "probabilities differ by {d}");
    let sub: Vec<(usize, usize)> = pairs.iter().copied().step_by(7).collect();
    let d = worst(
        &scorer.score_per_pair(&prepared, &sub),
        &scorer.score_per_pair_burn(&prepared, &sub),
    );
    assert!(d < 1e-5, "per-pair probabilities differ by {d}");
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
        let a = rcvgrasp_model::inference::prepare(patch, &spec, &cfg);
        let b = rcvgrasp_model::preprocess::prepare(patch, &spec, &cfg);
        assert!(a == b, "patch {k}: fast prepare differs from the reference");
    }
}
