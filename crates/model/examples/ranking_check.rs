//! The synthetic-side check of `detect`'s ranking (issue 9): does ordering by score × P(friction
//! holds) (`detect/ranking.rs`) put the pairs that hold at low friction first, better than the
//! score alone?
//!
//! 2 000 held-out mechanics pairs (seed 777, labelled at μ = 0.35), plain and sensed. A pair
//! "holds at μ" when it is graspable and the worse of its two true contact angles to the closing
//! line needs no more friction than μ. The key's friction factor is measured as detection measures
//! it, on the planes of the patches. Printed: ROC AUC and the precision of the top 100 and 300 of
//! each ordering (detection keeps the top 10 of some hundred candidates).
//!
//! `cargo run --release -p rcvgrasp-model --example ranking_check [WEIGHTS.safetensors]`
use rcvgrasp_core::detect::ranking::friction_suffices;
use rcvgrasp_core::geometry::{dot, mean, normalize, oriented_toward, pca, sub, P3};
use rcvgrasp_core::patch::Patch;
use rcvgrasp_core::scorer::PairScorer;
use rcvgrasp_core::synth::{Generator, Labels, SensorEffects, SynthConfig};
use rcvgrasp_model::{LearnedScorer, ShippedModel};

/// A patch's contact (its central points) and plane normal, oriented outward.
fn plane(p: &Patch, spec: &rcvgrasp_core::patch::PatchSpec) -> (P3, P3) {
    let xyz: Vec<P3> = p.xyz().collect();
    let c = mean(spec.central_indices().iter().map(|&k| xyz[k]));
    let nmean = normalize(
        p.points
            .iter()
            .fold([0.0; 3], |a, q| [a[0] + q[3], a[1] + q[4], a[2] + q[5]]),
    );
    let n = oriented_toward(pca(&xyz).1[2], nmean);
    (c, n)
}

fn auc(keys: &[f32], y: &[bool]) -> f64 {
    let mut idx: Vec<usize> = (0..keys.len()).collect();
    idx.sort_by(|&a, &b| keys[a].total_cmp(&keys[b]));
    let (mut rank_sum, mut np) = (0.0f64, 0usize);
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && keys[idx[j + 1]] == keys[idx[i]] {
            j += 1;
        }
        let r = (i + j) as f64 / 2.0 + 1.0;
        for k in i..=j {
            if y[idx[k]] {
                rank_sum += r;
                np += 1;
            }
        }
        i = j + 1;
    }
    let nn = y.len() - np;
    (rank_sum - (np * (np + 1)) as f64 / 2.0) / (np as f64 * nn as f64)
}

fn prec_at(keys: &[f32], y: &[bool], k: usize) -> f64 {
    let mut idx: Vec<usize> = (0..keys.len()).collect();
    idx.sort_by(|&a, &b| keys[b].total_cmp(&keys[a]));
    idx[..k].iter().filter(|&&i| y[i]).count() as f64 / k as f64
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let model = match args.get(1) {
        Some(p) => LearnedScorer::load(std::path::Path::new(p)).unwrap(),
        None => LearnedScorer::shipped(ShippedModel::Mechanics).unwrap(),
    };
    let spec = *model.spec();
    for sensed in [false, true] {
        let cfg = SynthConfig {
            sensor: sensed.then(SensorEffects::default),
            ..SynthConfig::with_labels(Labels::Mechanics)
        };
        let g = Generator::new(cfg, 777).unwrap();
        let s = g.samples(0, 2000);
        let pairs: Vec<_> = s.iter().map(|x| x.pair.clone()).collect();
        let score = model.score_pairs(&pairs).unwrap();
        let fr: Vec<f32> = pairs
            .iter()
            .map(|p| {
                let (c1, n1) = plane(&p.a, &spec);
                let (c2, n2) = plane(&p.b, &spec);
                friction_suffices(c1, n1, c2, n2)
            })
            .collect();
        let key: Vec<f32> = score.iter().zip(&fr).map(|(a, b)| a * b).collect();
        // The friction each positive truly needs: tan of the worse true contact angle.
        let need: Vec<f32> = s
            .iter()
            .map(|x| {
                let t = &x.truth;
                let u = normalize(sub(t.centres[1], t.centres[0]));
                let cos = (-dot(t.normals[0], u)).min(dot(t.normals[1], u));
                if cos <= 0.0 {
                    f32::INFINITY
                } else {
                    (1.0 - cos * cos).max(0.0).sqrt() / cos
                }
            })
            .collect();
        for mu in [0.15f32, 0.2, 0.25, 0.3, 0.35] {
            let y: Vec<bool> = s
                .iter()
                .zip(&need)
                .map(|(x, n)| x.truth.graspable && *n <= mu)
                .collect();
            let np = y.iter().filter(|b| **b).count();
            println!(
                "sensed {sensed:5} holds at μ={mu:.2} ({np} pos): AUC score {:.4} key {:.4} | P@100 score {:.3} key {:.3} | P@300 score {:.3} key {:.3}",
                auc(&score, &y), auc(&key, &y),
                prec_at(&score, &y, 100), prec_at(&key, &y, 100),
                prec_at(&score, &y, 300), prec_at(&key, &y, 300)
            );
        }
    }
}
