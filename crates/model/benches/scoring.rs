//! Scoring 200 patches and all 39 800 ordered pairs with the shipped weights:
//! `cargo bench -p rcvgrasp-model`. The per-pair (thesis-faithful) path is timed on a 1/20 subset.
//! Scoring runs on `FastNet` (plain-Rust sgemm inference); with `--features train` the burn
//! encoder is timed for the record.
use criterion::{criterion_group, criterion_main, Criterion};
use rcvgrasp_core::scorer::PairScorer;
use rcvgrasp_core::synth::{Generator, Preset};
use rcvgrasp_model::{LearnedScorer, ShippedModel};

fn scoring(c: &mut Criterion) {
    let scorer = LearnedScorer::shipped(ShippedModel::Thesis).expect("built-in weights");
    let p = Preset::ReferenceTest;
    let samples = Generator::new(p.config(), p.seed())
        .unwrap()
        .samples(0, 100);
    let patches: Vec<_> = samples
        .iter()
        .flat_map(|s| [s.pair.a.clone(), s.pair.b.clone()])
        .collect();
    let pairs: Vec<(usize, usize)> = (0..200)
        .flat_map(|i| (0..200).filter(move |&j| j != i).map(move |j| (i, j)))
        .collect();
    let prepared = scorer.prepare(&patches).unwrap();
    let mut g = c.benchmark_group("score_200_patches");
    g.sample_size(10);
    g.bench_function("prepare (FPS + kNN grouping)", |b| {
        b.iter(|| scorer.prepare(&patches).unwrap())
    });
    g.bench_function("encode (200 patches, FastNet)", |b| {
        b.iter(|| scorer.encode(&prepared))
    });
    g.bench_function("encode + head (39 800 pairs)", |b| {
        b.iter(|| scorer.score_prepared(&prepared, &pairs))
    });
    g.bench_function("total score_candidates (39 800 pairs)", |b| {
        b.iter(|| scorer.score_candidates(&patches, &pairs).unwrap())
    });
    #[cfg(feature = "train")]
    {
        // burn's encoder on the same weights, for the record (`--features train`).
        let cfg = scorer.config().clone();
        let tensors = rcvgrasp_model::weights::from_bytes(ShippedModel::Thesis.bytes(), "built-in")
            .expect("built-in weights")
            .1;
        let device = burn::tensor::Device::flex();
        let net = rcvgrasp_model::burn_bridge::net_from_tensors(&cfg, &tensors, &device).unwrap();
        let reference = rcvgrasp_model::burn_bridge::BurnReference {
            net: &net,
            cfg: &cfg,
            device,
        };
        g.bench_function("burn encode (200 patches, for the record)", |b| {
            b.iter(|| reference.encode(&prepared).into_data())
        });
    }
    let subset: Vec<(usize, usize)> = pairs.iter().copied().step_by(20).collect();
    g.bench_function("per-pair path (1 990 pairs = 1/20, FastNet)", |b| {
        b.iter(|| scorer.score_per_pair(&prepared, &subset))
    });
    g.finish();
}

criterion_group!(benches, scoring);
criterion_main!(benches);
