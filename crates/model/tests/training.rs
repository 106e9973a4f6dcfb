//! The training stack (feature `train`): a short run learns and resumes, the same seed gives the
//! same run, weights survive the round trip through burn, and the plain-Rust network equals
//! burn's to float precision.
#![cfg(feature = "train")]
use burn::tensor::Device;
use rcvgrasp_core::PatchSpec;
use rcvgrasp_model::burn_bridge::{net_from_tensors, tensors_of, BurnReference};
use rcvgrasp_model::network::Net;
use rcvgrasp_model::run::TrainConfig;
use rcvgrasp_model::train::train;
use rcvgrasp_model::weights::WeightsHeader;
use rcvgrasp_model::{LearnedScorer, NetConfig};

mod common;
use common::twenty_patches;

/// burn's random numbers come from one generator per process: the tests that build networks
/// take turns, so a seeded run is not interleaved with another test's draws.
static BURN_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn burn_rng() -> std::sync::MutexGuard<'static, ()> {
    BURN_RNG.lock().unwrap_or_else(|e| e.into_inner())
}

fn scorer_of(net: &Net, cfg: &NetConfig) -> LearnedScorer {
    let header = WeightsHeader::new(
        cfg.clone(),
        PatchSpec::default(),
        Default::default(),
        serde_json::json!({}),
    );
    LearnedScorer::from_parts(header, &tensors_of(net)).unwrap()
}

#[test]
fn a_short_training_run_learns() {
    let _rng = burn_rng();
    let t = tempfile::tempdir().unwrap();
    let cfg = TrainConfig {
        epochs: 3,
        epoch_pairs: 640,
        val_pairs: 400,
        lr_step_epochs: 10,
        ..Default::default()
    };
    let m = train(&cfg, t.path(), false, serde_json::json!({}), &mut |_| {}).unwrap();
    assert_eq!(m.len(), 3);
    assert!(m[2].train_loss < m[0].train_loss, "{m:?}");
    assert!(
        m[2].val_accuracy > 0.75,
        "validation accuracy {}",
        m[2].val_accuracy
    );
    // Resuming continues where the run stopped.
    let more = TrainConfig { epochs: 4, ..cfg };
    let m2 = train(&more, t.path(), true, serde_json::json!({}), &mut |_| {}).unwrap();
    assert_eq!(m2.len(), 1);
    assert_eq!(m2[0].epoch, 4);
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let _rng = burn_rng();
    let run = |seed: u64| {
        let t = tempfile::tempdir().unwrap();
        let cfg = TrainConfig {
            seed,
            epochs: 1,
            epoch_pairs: 128,
            val_pairs: 64,
            ..Default::default()
        };
        let m = train(&cfg, t.path(), false, serde_json::json!({}), &mut |_| {}).unwrap();
        (m[0].train_loss, m[0].val_loss, m[0].val_accuracy)
    };
    let first = run(3);
    assert_eq!(run(3), first);
    assert_ne!(run(4).0, first.0);
}

#[test]
fn weights_survive_the_round_trip_through_burn() {
    let _rng = burn_rng();
    let cfg = NetConfig::default();
    let net = Net::new(&cfg, &Device::flex());
    let tensors = tensors_of(&net);
    let back = net_from_tensors(&cfg, &tensors, &Device::flex()).unwrap();
    assert_eq!(tensors_of(&back), tensors);
    let mut short = tensors.clone();
    short.remove("head.out.bias");
    let e = net_from_tensors(&cfg, &short, &Device::flex())
        .unwrap_err()
        .to_string();
    assert!(e.contains("head.out.bias"), "{e}");
}

#[test]
fn fast_net_equals_the_burn_path() {
    use rcvgrasp_model::batch::{pair_tensor, PatchBatch};
    use rcvgrasp_model::preprocess::Prepared;
    let _rng = burn_rng();
    let cfg = NetConfig::default();
    let device = Device::flex();
    let net = Net::new(&cfg, &device);
    let scorer = scorer_of(&net, &cfg);
    let fast = scorer.fast_net();
    let reference = BurnReference {
        net: &net,
        cfg: &cfg,
        device: device.clone(),
    };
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
    let p_burn = reference.score_prepared(&prepared, &pairs);
    let d = worst(&p_fast, &p_burn);
    assert!(d < 1e-5, "probabilities differ by {d}");
    let sub: Vec<(usize, usize)> = pairs.iter().copied().step_by(7).collect();
    let d = worst(
        &scorer.score_per_pair(&prepared, &sub),
        &reference.score_per_pair(&prepared, &sub),
    );
    assert!(d < 1e-5, "per-pair probabilities differ by {d}");
}
