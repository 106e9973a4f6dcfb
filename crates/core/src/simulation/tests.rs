//! Trials on primitives whose outcome mechanics predicts (franka preset: 70 N per finger).
use super::*;
use crate::detect::gripper::Gripper;
use crate::mechanics::primitives::{box_mesh, icosphere};
use crate::mechanics::MeshIndex;
use crate::mesh::TriMesh;
use std::path::Path;

/// Top-down grasp (approach −z), closing along world y; columns approach, closing, binormal.
const TOP_DOWN: [[f32; 3]; 3] = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]];

fn trial(mesh: &TriMesh, grasp: SimGrasp, cfg: &SimConfig) -> TrialResult {
    let g = Gripper::load("franka").unwrap();
    let act = Actuation::from_gripper(&g, Path::new("franka")).unwrap();
    let object = SimObject::new(mesh, cfg.density_kg_m3).unwrap();
    let index = MeshIndex::new(mesh).unwrap();
    run_trial(&object, &index, &g, act, &grasp, cfg).unwrap()
}

/// A 160 × 40 × 60 mm box (x, y, z) centred at the origin: the jaws close across its 40 mm.
fn long_box() -> TriMesh {
    box_mesh([0.0; 3], [0.08, 0.02, 0.03])
}

/// Grasp centre `x` along the box, 20 mm above its centre: the pads (46 mm) cover the upper
/// 40 mm of the faces and the palm stays 6 mm above the top.
fn box_grasp(x: f32) -> SimGrasp {
    SimGrasp {
        position: [x, 0.0, 0.02],
        rotation: TOP_DOWN,
        width: 0.04,
    }
}

#[test]
fn box_grasped_across_its_faces_at_the_centre_holds() {
    let r = trial(&long_box(), box_grasp(0.0), &SimConfig::default());
    assert_eq!(r.outcome, Outcome::Held, "{r:?}");
    assert!((r.closed_width_m - 0.04).abs() < 2e-3, "{r:?}");
    assert!(r.slip_m < 0.02, "{r:?}");
}

#[test]
fn box_grasped_far_off_its_centre_of_mass_with_low_friction_slips() {
    let cfg = SimConfig {
        friction: 0.1,
        ..SimConfig::default()
    };
    // 70 mm off the centre of mass the box turns about the closing axis (its weight's torque
    // beats the pads' torsional friction): the centre of mass swings by centimetres.
    let r = trial(&long_box(), box_grasp(0.07), &cfg);
    assert!(r.outcome == Outcome::Dropped || r.slip_m > 0.05, "{r:?}");
    // At the centre of mass, with more friction, it barely moves.
    let cfg = SimConfig {
        friction: 0.3,
        ..SimConfig::default()
    };
    let centre = trial(&long_box(), box_grasp(0.0), &cfg);
    assert!(centre.success() && centre.slip_m < 0.01, "{centre:?}");
}

#[test]
fn sphere_grasped_off_its_equator_pops_out() {
    // Radius 30 mm; the pads' tips 18 mm above the centre (37° off the equator, beyond the
    // friction cone atan 0.5 = 26.6°), opened to the sphere's width there.
    let sphere = icosphere([0.0; 3], 0.03, 3);
    let h = 0.018f32;
    let half = (0.03f32 * 0.03 - h * h).sqrt();
    let grasp = SimGrasp {
        position: [0.0, 0.0, h + 0.010],
        rotation: TOP_DOWN,
        width: 2.0 * half,
    };
    let r = trial(&sphere, grasp, &SimConfig::default());
    assert_ne!(r.outcome, Outcome::Held, "{r:?}");
    assert_ne!(r.outcome, Outcome::Collision, "{r:?}");
    // Across the equator the same sphere holds.
    let across = SimGrasp {
        position: [0.0, 0.0, 0.0],
        rotation: TOP_DOWN,
        width: 0.06,
    };
    let r = trial(&sphere, across, &SimConfig::default());
    assert_eq!(r.outcome, Outcome::Held, "{r:?}");
}

#[test]
fn fingers_starting_inside_the_object_are_a_collision() {
    let mut g = box_grasp(0.0);
    g.width = 0.02;
    let r = trial(&long_box(), g, &SimConfig::default());
    assert_eq!(r.outcome, Outcome::Collision);
    assert!(!r.success() && r.stages_held == 0);
}

#[test]
fn identical_outcomes_across_two_runs() {
    let g = Gripper::load("franka").unwrap();
    let act = Actuation::from_gripper(&g, Path::new("franka")).unwrap();
    let mesh = long_box();
    let object = SimObject::new(&mesh, 400.0).unwrap();
    let index = MeshIndex::new(&mesh).unwrap();
    let grasps = [box_grasp(0.0), box_grasp(0.05), box_grasp(-0.03)];
    let cfg = SimConfig::default();
    let a = run_trials(&object, &index, &g, act, &grasps, &cfg).unwrap();
    let b = run_trials(&object, &index, &g, act, &grasps, &cfg).unwrap();
    assert_eq!(a.results, b.results);
}

#[test]
fn gripper_without_force_limit_is_refused() {
    let mut g = Gripper::load("franka").unwrap();
    g.finger_force_limit_n = None;
    let e = Actuation::from_gripper(&g, Path::new("my.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("my.toml") && e.contains("finger_force_limit_n"),
        "{e}"
    );
}

/// ACRONYM's grasps are collision-free with the real Panda hand, and our boxes lie inside its
/// collision mesh: none may start in collision. Also a probe: prints the outcomes of the first
/// grasps under the settings in the environment (`HZ`, `LU`, `RES`, `N`; `--nocapture`).
#[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
#[test]
fn acronym_probe() {
    let dir = crate::cloud::io::tests::data("grasps/acronym");
    let h5 = dir.join("Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903.h5");
    let a = crate::datasets::load_acronym_h5(&h5).unwrap();
    let mesh = a.load_mesh(&a.mesh_path(&h5, None).unwrap()).unwrap();
    let env = |k: &str, d: f32| std::env::var(k).map_or(d, |v| v.parse().unwrap());
    let cfg = SimConfig {
        friction: 1.0,
        density_kg_m3: 150.0,
        length_unit_m: env("LU", 0.1),
        vhacd_resolution: env("RES", 64.0) as u32,
        dt_s: 1.0 / env("HZ", 240.0),
        ..SimConfig::default()
    };
    let g = Gripper::load("franka").unwrap();
    let act = Actuation::from_gripper(&g, Path::new("franka")).unwrap();
    let object =
        SimObject::with_resolution(&mesh, cfg.density_kg_m3, cfg.vhacd_resolution).unwrap();
    let index = MeshIndex::new(&mesh).unwrap();
    let n = env("N", 100.0) as usize;
    let grasps: Vec<_> = a.transforms[..n]
        .iter()
        .map(super::acronym::acronym_sim_grasp)
        .collect();
    let b = run_trials(&object, &index, &g, act, &grasps, &cfg).unwrap();
    let mut counts = std::collections::BTreeMap::new();
    for (r, l) in b.results.iter().zip(&a.object_in_gripper) {
        *counts.entry((format!("{:?}", r.outcome), *l)).or_insert(0) += 1;
    }
    eprintln!("{cfg:?}\n{counts:?} {:.1}/s", b.trials_per_s());
    assert!(
        b.results.iter().all(|r| r.outcome != Outcome::Collision),
        "{counts:?}"
    );
    assert_eq!(b.results.len(), n);
}
