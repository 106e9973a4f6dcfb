//! The generator's contract: every sample is what its label says, measured two ways.
use super::*;
use crate::geometry::{angle_deg, norm, sub, P3};
use crate::patch::Patch;
use crate::scorer::AnalyticScorer;

/// Contact and normal re-measured from the points alone: centre from the four central points,
/// normal from a PCA of the central 12 × 12 points (±3.5 mm, inside every positive's bending
/// threshold τ ≥ 0.6), signed by the normal channel.
fn remeasure(p: &Patch, spec: &PatchSpec) -> (P3, P3) {
    (p.centre(spec), p.central_normal(spec, 12))
}

const NORMAL_TOL_DEG: f32 = 8.5;
const CENTRE_TOL: f32 = 0.0015;

/// Samples `0..200` of `gen`: half graspable, each labelled graspable exactly when it violates
/// nothing, both patches full grids of finite points, and sample 13 the same drawn alone.
pub(super) fn assert_labelled_balanced_and_finite(gen: &Generator) -> Vec<Sample> {
    let s = gen.samples(0, 200);
    assert_eq!(s.iter().filter(|s| s.truth.graspable).count(), 100);
    for x in &s {
        assert_eq!(
            x.truth.graspable,
            x.truth.violations.is_empty(),
            "{:?}",
            x.truth
        );
        for p in [&x.pair.a, &x.pair.b] {
            assert_eq!(p.points.len(), gen.config().spec.points());
            assert!(p.points.iter().all(|q| q.iter().all(|v| v.is_finite())));
        }
    }
    assert_eq!(gen.sample(13), s[13]);
    s
}

fn generator(augment: Augmentations, seed: u64) -> Generator {
    Generator::new(
        SynthConfig {
            augment,
            ..Default::default()
        },
        seed,
    )
    .unwrap()
}

#[test]
fn positives_satisfy_the_constraints_by_metadata_and_by_their_points() {
    let gen = generator(Augmentations::default(), 11);
    let cfg = gen.config().clone();
    let c = cfg.constraints;
    let mut worst = (0.0f32, 0.0f32);
    for s in gen
        .samples(0, 800)
        .into_iter()
        .filter(|s| s.truth.graspable)
    {
        assert!(s.truth.violations.is_empty(), "{:?}", s.truth);
        let g = s.truth.geometry;
        assert!(g.separation >= c.d_min && g.separation <= c.d_max);
        assert!(
            g.angle_deg <= c.max_angle_deg && g.lateral <= c.max_lateral && g.outwardness > 0.0
        );
        let (c1, n1) = remeasure(&s.pair.a, &cfg.spec);
        let (c2, n2) = remeasure(&s.pair.b, &cfg.spec);
        // Tolerances: waves tilt the surface at the contact by up to 5.7° (A ≤ 0.2 mm, f ≤ 5) and
        // noise (σ ≤ 1 mm) moves a 12 × 12 PCA normal by ~2.5°, so each measured normal is within
        // 8.5° of the macro-plane normal; noise moves the 4-point centre by < 1.5 mm.
        let ne = angle_deg(n1, s.truth.normals[0]).max(angle_deg(n2, s.truth.normals[1]));
        let ce = norm(sub(c1, s.truth.centres[0])).max(norm(sub(c2, s.truth.centres[1])));
        assert!(
            ne <= NORMAL_TOL_DEG && ce <= CENTRE_TOL,
            "normal error {ne}°, centre error {ce} m"
        );
        // The constraints, re-measured, then hold up to what those errors can do.
        let m = PairGeometry::measure(c1, n1, c2, n2);
        let tilt = NORMAL_TOL_DEG.to_radians().sin();
        assert!(
            m.separation >= c.d_min - 2.0 * CENTRE_TOL
                && m.separation <= c.d_max + 2.0 * CENTRE_TOL,
            "{m:?}"
        );
        assert!(
            m.angle_deg <= c.max_angle_deg + 2.0 * NORMAL_TOL_DEG,
            "{m:?}"
        );
        assert!(
            m.lateral <= c.max_lateral + m.separation * tilt + 2.0 * CENTRE_TOL,
            "{m:?}"
        );
        // Outwardness is cos(d, n1): ≥ √(1 − (A/Dmin)²) ≈ 0.87 by construction, less the errors.
        assert!(m.outwardness > 0.7, "{m:?}");
        worst = (worst.0.max(ne), worst.1.max(ce));
    }
    eprintln!(
        "largest re-measurement error: normal {:.2}°, centre {:.2} mm",
        worst.0,
        worst.1 * 1e3
    );
}

#[test]
fn every_negative_violates_what_its_kind_names() {
    let gen = generator(Augmentations::default(), 12);
    let mut seen = std::collections::HashSet::new();
    for s in gen
        .samples(0, 1200)
        .into_iter()
        .filter(|s| !s.truth.graspable)
    {
        let v = s.truth.violations;
        seen.insert(s.truth.kind);
        let ok = match s.truth.kind {
            SampleKind::SamePlane | SampleKind::LargeAngle => v.contains(Violations::ANGLE),
            SampleKind::Misaligned => v.contains(Violations::LATERAL),
            SampleKind::TooClose => v.contains(Violations::TOO_CLOSE),
            SampleKind::TooWide => v.contains(Violations::TOO_WIDE),
            SampleKind::Facing => v.contains(Violations::FACING),
            SampleKind::Curvature => v.contains(Violations::CURVATURE),
            SampleKind::Multi => v.count() >= 2,
            SampleKind::Positive => false,
        };
        assert!(ok, "{:?} has violations {:?}", s.truth.kind, v.names());
    }
    assert_eq!(seen.len(), 8, "all negative kinds appear");
}

#[test]
fn classes_are_balanced_and_pairs_are_centred() {
    let samples = generator(Augmentations::default(), 3).samples(0, 100);
    assert_eq!(samples.iter().filter(|s| s.truth.graspable).count(), 50);
    for s in &samples {
        let c = crate::geometry::mean(s.pair.a.xyz().chain(s.pair.b.xyz()));
        assert!(c.iter().all(|v| v.abs() < 1e-5), "centroid {c:?}");
        assert_eq!(s.pair.a.points.len(), 1024);
    }
}

#[test]
fn sample_does_not_depend_on_batching() {
    let gen = generator(Augmentations::default(), 5);
    let batch = gen.samples(10, 5);
    assert_eq!(batch[3], gen.sample(13));
}

#[test]
fn analytic_is_near_perfect_unaugmented_and_brittle_augmented() {
    let plain = generator(Augmentations::none(), 21).samples(0, 600);
    let rich = generator(Augmentations::default(), 21).samples(0, 600);
    let scorer = AnalyticScorer::default();
    let acc = |s: &[Sample]| crate::pair_metrics::evaluate(&scorer, s, 0.5).unwrap();
    let (p, r) = (acc(&plain), acc(&rich));
    eprintln!(
        "analytic: un-augmented {:.3}, augmented {:.3}",
        p.accuracy, r.accuracy
    );
    // Un-augmented, only the curvature kind (which the three constraints cannot see) is missed.
    let non_shape = plain
        .iter()
        .filter(|s| s.truth.kind != SampleKind::Curvature)
        .cloned()
        .collect::<Vec<_>>();
    assert!(
        acc(&non_shape).accuracy >= 0.99,
        "{}",
        acc(&non_shape).to_text()
    );
    assert!(
        r.accuracy < p.accuracy - 0.03,
        "plain {} augmented {}",
        p.to_text(),
        r.to_text()
    );
}

/// FNV-1a over every bit the generator produces for a sample (points, normals, truth).
fn sample_hash(samples: &[Sample]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= *b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for s in samples {
        for p in s.pair.a.points.iter().chain(&s.pair.b.points) {
            for v in p {
                eat(&v.to_bits().to_le_bytes());
            }
        }
        let t = &s.truth;
        eat(&[t.graspable as u8, t.kind.code()]);
        eat(&t.violations.0.to_le_bytes());
        for v in t.centres.iter().chain(&t.normals).flatten() {
            eat(&v.to_bits().to_le_bytes());
        }
        let g = t.geometry;
        for v in [g.separation, g.angle_deg, g.lateral, g.outwardness] {
            eat(&v.to_bits().to_le_bytes());
        }
    }
    h
}

/// The thesis labels must stay bit-identical to the generator before the mechanics mode existed
/// (the reference reproduction's figures and the fixed test sets depend on it). The constants were
/// measured with the code at commit f6ce8c0.
#[test]
fn thesis_output_is_unchanged() {
    let hashes: Vec<u64> = [
        (Preset::ReferenceTest.config(), Preset::ReferenceTest.seed()),
        (Preset::Robustness.config(), Preset::Robustness.seed()),
        (Preset::Validation.config(), Preset::Validation.seed()),
        (SynthConfig::default(), 1),
    ]
    .into_iter()
    .map(|(cfg, seed)| sample_hash(&Generator::new(cfg, seed).unwrap().samples(0, 96)))
    .collect();
    eprintln!("thesis hashes: {hashes:#x?}");
    assert_eq!(hashes, THESIS_HASHES);
}

const THESIS_HASHES: [u64; 4] = [
    0x3589_7fbb_0cd7_0cf4,
    0x7924_1001_14c1_b20d,
    0x362b_640b_eedc_1575,
    0x7f48_e3d8_a620_febc,
];

/// The committed run (`weights/run`, trained before label modes) has no `labels` field: it reads
/// as thesis, so `train --resume --out weights/run` keeps training on thesis labels, and a thesis
/// config is written back byte for byte as before.
#[test]
fn old_run_configs_read_as_thesis_and_round_trip() {
    let text = include_str!("../../../../weights/run/config.json");
    let run: serde_json::Value = serde_json::from_str(text).unwrap();
    let cfg: SynthConfig = serde_json::from_value(run["synth"].clone()).unwrap();
    assert_eq!(cfg.labels, Labels::Thesis);
    assert_eq!(cfg, SynthConfig::default());
    let keys = |v: &serde_json::Value| v.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
    assert_eq!(
        keys(&serde_json::to_value(&cfg).unwrap()),
        keys(&run["synth"])
    );
    let m = SynthConfig::with_labels(Labels::Mechanics);
    let text = serde_json::to_string(&m).unwrap();
    assert!(text.contains(r#""labels":"mechanics""#) && text.contains(r#""mu":0.35"#));
    assert_eq!(serde_json::from_str::<SynthConfig>(&text).unwrap(), m);
}

#[test]
fn mechanics_presets_live_at_reserved_seeds() {
    let v = Preset::validation(&SynthConfig::with_labels(Labels::Mechanics));
    assert_eq!(v, Preset::MechanicsValidation);
    assert_eq!(
        Preset::validation(&SynthConfig::default()),
        Preset::Validation
    );
    assert_eq!(
        Preset::validation(&SynthConfig::sensed()),
        Preset::SensedValidation
    );
    assert_eq!(v.config().labels, Labels::Mechanics);
    let seeds: std::collections::HashSet<u64> = Preset::ALL.iter().map(|p| p.seed()).collect();
    assert_eq!(seeds.len(), Preset::ALL.len());
    assert!(Preset::ALL.iter().all(|p| p.seed() >= RESERVED_SEED_START));
    assert_eq!(Preset::from_name("mechanics-validation"), Some(v));
}
