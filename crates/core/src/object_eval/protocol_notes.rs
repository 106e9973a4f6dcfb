//! The protocol's definitions as the reports state them (`report.md` and `report.json`),
//! written from the configuration the run used, so the text cannot drift from what ran.
use super::protocol::ProtocolConfig;
use crate::detect::gripper::Gripper;
use crate::detect::pairing::Pairing;
use crate::detect::ranking::Ranking;
use crate::sensing::SensorSetup;

fn pairing_note(p: Pairing) -> &'static str {
    match p {
        Pairing::ClosingLine => "pairs `closing-line`: each contact with the surfaces its closing line (inward patch normal; 2.5 mm cylinder widening into a 19.3° cone, the training labels' friction cone) crosses within the gripper's opening whose normal opposes it within 45°, a patch cut at each",
        Pairing::AllSamples => "pairs `all-samples`: all ordered pairs of the sampled contacts within the gripper's opening scored (the thesis)",
        Pairing::Both => "pairs `both`: the ordered pairs of the sampled contacts within the gripper's opening (the thesis) and each contact with its closing-line partners (inward patch normal; 2.5 mm cylinder widening into a 19.3° cone; partner normal opposing within 45°)",
    }
}

fn ranking_note(r: Ranking) -> &'static str {
    match r {
        Ranking::Score => "by score (the thesis)",
        Ranking::FrictionMargin => "by score × the probability that friction holds them (μ uniform over 0.2–1.0, from the angle between the closing line and the patch normals; `detect/ranking.rs`)",
    }
}

/// The protocol's definitions, written into both reports.
pub fn protocol_notes(
    cfg: &ProtocolConfig,
    mesh_points: usize,
    sensor: &SensorSetup,
    gripper: &Gripper,
) -> Vec<String> {
    let n = &sensor.noise;
    vec![
        format!(
            "Protocol per cloud: {} contact centres (farthest-point sampling), a 20 mm Extent patch at each, {}, threshold {}, candidates ordered {}, NMS (METHOD §5, β = 0.5, radius side/√π), top {} collision-free grasps for gripper `{}` ({:.0}–{:.0} mm), the jaws opened to clear every cloud point under the pads (+ 3 mm).",
            cfg.detect.samples, pairing_note(cfg.detect.pairing), cfg.detect.threshold, ranking_note(cfg.detect.ranking), cfg.detect.top_k, gripper.name, gripper.min_opening_m * 1e3, gripper.max_opening_m * 1e3
        ),
        format!("Clouds: `mesh` = {mesh_points} area-uniform mesh samples with the mesh's outward normals; `rendered` = two opposing ray-cast depth views ({}×{}, f = {} px, {:.2} m away, 15° up), noise σ(z) = {:.1} mm + {:.1} mm/m²·z², dropout beyond {}° incidence, {} mm quantisation, fused in the mesh frame; its normals are estimated by `detect` (PCA, k = 30) and oriented toward the view that measured each point (`cloud/view_depth.rs`).",
            sensor.width, sensor.height, sensor.fx, sensor.distance, n.sigma * 1e3, n.sigma_quadratic * 1e3, n.grazing_dropout_deg, n.quantisation.map_or(0.0, |q| q * 1e3)),
        "Collision at detection: the gripper's three boxes (fingers, palm) may hold at most 3 cloud points and, on the rendered clouds (two viewpoints), at most 3 of their face samples may lie where every view saw only the back of observed surface (unseen space is treated as occupied, `detect/occlusion.rs`); the antipodal baseline uses the same rule.".into(),
        "Both clouds go through `detect`'s preprocessing (1 mm voxels, statistical outlier removal).".into(),
        "fraction graspable = pairs scored > 0.5 / pairs scored (thesis ≈ 1.2 %). after NMS = graspable candidates kept by NMS (the thesis' 'kept').".into(),
        "Analytic validity = share of the NMS survivors (antipodal: of its pairs) meeting METHOD §1 (20–80 mm, ≤ 8°, lateral ≤ 10 mm) plus outwardness, measured at the patch centres with the mesh-true outward normals (mean normal of the mesh samples within 3 mm of the nearest of 100 000 samples: scanned facets scatter by degrees); the column `cloud n` uses the patch-plane normals estimated from the cloud instead.".into(),
        "Physical validity of each returned grasp on the true mesh: the closing line through the grasp centre along the closing axis is cast from jaws opened to the maximum; the real contacts' opening must be within the gripper's range, the gripper boxes at the detected pose and opening must not touch the mesh, and the real contacts must be force-closed (two point contacts with Coulomb friction: the contact line inside both friction cones of half-angle atan μ; no torsional friction).".into(),
        "P@k = valid grasps among the first k returned, divided by k: a method returning fewer than k grasps is charged for the missing ones.".into(),
        format!("Coverage = fraction of the object's graspable surface within {:.0} mm of a contact of the returned grasps. Graspable surface = those of {} mesh samples that are a contact of a force-closed (μ = {}) antipodal pair within the gripper's range whose jaws really touch there (`antipodal_candidates` with the mesh check, every sample a seed). `coverage_valid` (JSON) counts only the real contacts of grasps valid at μ = 0.5.",
            cfg.coverage_radius * 1e3, cfg.graspable_samples, cfg.antipodal_mu),
        format!("Baselines: `analytic` = the thesis' rule-based scorer in the same pipeline; `antipodal` = the classic sampler ({} seeds on the preprocessed cloud, cone atan {}, best partner per seed, no mesh) → poses collision-free against the cloud → best {} by antipodal score.", cfg.detect.samples, cfg.antipodal_mu, cfg.detect.top_k),
    ]
}
