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
    // 154 g, 70 N per finger at μ = 0.5: 70 N of friction against at most 3 N of load (2 g).
    let r = trial(&long_box(), box_grasp(0.0), &SimConfig::default());
    assert_eq!(r.outcome, Outcome::Held, "{r:?}");
    assert!((r.closed_width_m - 0.04).abs() < 1e-3, "{r:?}");
    assert!(r.slip_m < 0.002, "{r:?}");
}

#[test]
fn heavy_box_held_by_its_top_with_a_weaker_gripper_holds() {
    // 100 × 60 × 100 mm at 1000 kg/m³ (600 g, a full carton), grasped from the top across its
    // 60 mm faces by the piper preset (40 N per finger, μ = 0.5), the pads on the top 40 mm:
    // 40 N of friction against 5.9 N of weight, 11.8 N in the 1 g vertical shake. The 1 g
    // lateral shakes load the pads with 0.6 kg · g · 30 mm = 0.18 N·m about the closing axis,
    // against at least 2 · μ · 40 N · 11.5 mm = 0.46 N·m of torsional friction (two 20 × 40 mm
    // patches under uniform pressure; more with the load at their corners): it holds.
    let mesh = box_mesh([0.0, 0.0, 0.05], [0.05, 0.03, 0.05]);
    let g = Gripper::load("piper").unwrap();
    let act = Actuation::from_gripper(&g, Path::new("piper")).unwrap();
    let cfg = SimConfig {
        density_kg_m3: 1000.0,
        ..SimConfig::default()
    };
    let object = SimObject::new(&mesh, cfg.density_kg_m3).unwrap();
    assert!((object.mass_kg() - 0.6).abs() < 1e-3);
    let index = MeshIndex::new(&mesh).unwrap();
    let grasp = SimGrasp {
        position: [0.0, 0.0, 0.09],
        rotation: TOP_DOWN,
        width: 0.06,
    };
    let r = run_trial(&object, &index, &g, act, &grasp, &cfg).unwrap();
    assert_eq!(r.outcome, Outcome::Held, "{r:?}");
    assert!((r.closed_width_m - 0.06).abs() < 1e-3, "{r:?}");
    assert!(r.slip_m < 0.005, "{r:?}");
}

#[ignore = "needs ../shared/data beside the checkout; CI runs it (cargo test -- --include-ignored)"]
#[test]
fn mustard_bottle_grasped_across_its_body_holds() {
    // See `mustard_grasp`: the pads span a 12° taper, inside μ = 0.5's friction cone.
    let mesh = mustard_mesh();
    let r = trial(&mesh, mustard_grasp(), &SimConfig::default());
    assert_eq!(r.outcome, Outcome::Held, "{r:?}");
    assert!(r.slip_m < 0.015, "{r:?}");
}

#[test]
fn box_grasped_far_off_its_centre_of_mass_with_low_friction_slips() {
    // 70 mm off the centre of mass the weight's torque about the closing axis is
    // 0.154 kg · g · 0.07 m = 0.106 N·m. Rapier puts a flat pad's contact points at the corners
    // of the 20 × 18 mm overlap (13.5 mm from its centre), so two pads at 70 N resist at most
    // 2 · μ · 70 N · 0.0135 m: 0.19 N·m at μ = 0.1 (holds), 0.094 N·m at μ = 0.05 (turns until
    // the torque's lever drops below 0.89 of its start, 27°, swinging the centre of mass by
    // 33 mm, more in the shake).
    let cfg = SimConfig {
        friction: 0.05,
        ..SimConfig::default()
    };
    let r = trial(&long_box(), box_grasp(0.07), &cfg);
    assert!(r.outcome == Outcome::Dropped || r.slip_m > 0.02, "{r:?}");
    // At the centre of mass, with more friction, it holds and barely moves.
    let cfg = SimConfig {
        friction: 0.3,
        ..SimConfig::default()
    };
    let centre = trial(&long_box(), box_grasp(0.0), &cfg);
    assert!(centre.success() && centre.slip_m < 0.002, "{centre:?}");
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
fn grasps_as_wide_as_the_opening_open_the_jaws_fully() {
    // detect returns widths up to the maximum opening; the jaws then open fully, with less
    // than the usual 3 mm clearance.
    let mut g = box_grasp(0.0);
    g.width = 0.08;
    let r = trial(&long_box(), g, &SimConfig::default());
    assert_eq!(r.outcome, Outcome::Held, "{r:?}");
    g.width = 0.081;
    let gr = Gripper::load("franka").unwrap();
    let act = Actuation::from_gripper(&gr, Path::new("franka")).unwrap();
    let mesh = long_box();
    let object = SimObject::new(&mesh, 400.0).unwrap();
    let index = MeshIndex::new(&mesh).unwrap();
    let cfg = SimConfig::default();
    assert!(run_trial(&object, &index, &gr, act, &g, &cfg).is_err());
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
fn half_turn_rotations_convert_exactly() {
    // 180° about y (the mustard grasp's frame) and about a tilted axis.
    let m = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
    let q = rigid_rotation(&m).unwrap();
    let x = q * rapier3d::na::Vector3::x();
    assert!(
        (x - rapier3d::na::Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-6,
        "{x}"
    );
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let m = [[0.0, s, s], [s, -0.5, 0.5], [s, 0.5, -0.5]];
    let q = rigid_rotation(&m).unwrap();
    let r = q.to_rotation_matrix();
    for i in 0..3 {
        for j in 0..3 {
            assert!((r[(i, j)] - m[i][j]).abs() < 1e-5, "{r}");
        }
    }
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

/// A probe's knob `k` from the environment, `d` when unset.
fn probe_env(k: &str, d: f32) -> f32 {
    std::env::var(k).map_or(d, |v| v.parse().unwrap())
}

/// The probes' solver settings, each overridable from the environment: `RES` (decomposition
/// resolution, 0 = the mesh itself), `HZ` (step rate), `ITER` (substeps), `PGS` (passes).
fn probe_config() -> SimConfig {
    SimConfig {
        object_shape: match probe_env("RES", 64.0) as u32 {
            0 => ObjectShape::Mesh,
            resolution => ObjectShape::ConvexParts { resolution },
        },
        dt_s: 1.0 / probe_env("HZ", 240.0),
        solver_iterations: probe_env("ITER", 1.0) as usize,
        pgs_iterations: probe_env("PGS", 16.0) as usize,
        ..SimConfig::default()
    }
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
    let cfg = SimConfig {
        friction: 1.0,
        density_kg_m3: 150.0,
        length_unit_m: probe_env("LU", 0.1),
        ..probe_config()
    };
    let g = Gripper::load("franka").unwrap();
    let act = Actuation::from_gripper(&g, Path::new("franka")).unwrap();
    let object = SimObject::with_shape(&mesh, cfg.density_kg_m3, cfg.object_shape).unwrap();
    let index = MeshIndex::new(&mesh).unwrap();
    let n = probe_env("N", 100.0) as usize;
    let grasps: Vec<_> = a.transforms[..n]
        .iter()
        .map(super::acronym::acronym_sim_grasp)
        .collect();
    let b = run_trials(&object, &index, &g, act, &grasps, &cfg).unwrap();
    let mut counts = std::collections::BTreeMap::new();
    for (r, l) in b.results.iter().zip(&a.object_in_gripper) {
        *counts.entry((format!("{:?}", r.outcome), *l)).or_insert(0) += 1;
    }
    let missed_successes: Vec<usize> = (0..n)
        .filter(|&i| a.object_in_gripper[i] && b.results[i].outcome == Outcome::Missed)
        .take(12)
        .collect();
    eprintln!(
        "{cfg:?}\n{counts:?} {:.1}/s; FleX successes missed here: {missed_successes:?}",
        b.trials_per_s()
    );
    assert!(
        b.results.iter().all(|r| r.outcome != Outcome::Collision),
        "{counts:?}"
    );
    assert_eq!(b.results.len(), n);
}

/// Diagnosis, not a check: prints one trial's trace every `EVERY` steps. `OBJ` = `box` (the long
/// box at `X`), `mug` (ACRONYM grasp `I`) or `mustard` (the mustard bottle across its body).
#[ignore = "a probe: run with --nocapture"]
#[test]
fn trace_probe() {
    let env = probe_env;
    let obj = std::env::var("OBJ").unwrap_or_else(|_| "box".into());
    let mut cfg = probe_config();
    let gripper_name = if obj == "cracker" { "piper" } else { "franka" };
    let (mesh, grasp) = match obj.as_str() {
        "cracker" => (cracker_mesh(), cracker_grasp()),
        "mug" => {
            let dir = crate::cloud::io::tests::data("grasps/acronym");
            let h5 = dir.join("Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903.h5");
            let a = crate::datasets::load_acronym_h5(&h5).unwrap();
            let mesh = a.load_mesh(&a.mesh_path(&h5, None).unwrap()).unwrap();
            let i = env("I", 0.0) as usize;
            eprintln!("FleX label {}", a.object_in_gripper[i]);
            cfg.friction = 1.0;
            cfg.density_kg_m3 = 150.0;
            (mesh, super::acronym::acronym_sim_grasp(&a.transforms[i]))
        }
        "mustard" => (mustard_mesh(), mustard_grasp()),
        "sphere" => (
            icosphere([0.0; 3], 0.03, 3),
            SimGrasp {
                position: [0.0, 0.0, env("Z", 0.0)],
                rotation: TOP_DOWN,
                width: env("W", 0.06),
            },
        ),
        _ => {
            let mut g = box_grasp(env("X", 0.0));
            g.width = env("W", g.width);
            (long_box(), g)
        }
    };
    cfg.friction = env("MU", cfg.friction);
    cfg.gravity = env("G", cfg.gravity);
    cfg.contact_frequency_hz = env("CF", cfg.contact_frequency_hz);

    let g = Gripper::load(gripper_name).unwrap();
    let act = Actuation::from_gripper(&g, Path::new(gripper_name)).unwrap();
    let object = SimObject::with_shape(&mesh, cfg.density_kg_m3, cfg.object_shape).unwrap();
    let index = MeshIndex::new(&mesh).unwrap();
    let mut trace = Vec::new();
    let r = run_trial_traced(&object, &index, &g, act, &grasp, &cfg, Some(&mut trace)).unwrap();
    let every = env("EVERY", 10.0) as usize;
    let (t0, t1) = (env("T0", 0.0), env("T1", 1e9));
    eprintln!(
        "mass {:.1} g, {} parts",
        1e3 * object.mass_kg(),
        object.parts
    );
    for (k, s) in trace.iter().enumerate() {
        if (k % every == 0 && s.t >= t0 && s.t <= t1) || k + 1 == trace.len() {
            eprintln!(
                "{:.3} {:<28} pads {:+.4} {:+.4} v {:+.3} {:+.3} F {:6.1} {:6.1} n {} {} pen {:.4} {:.4} palm {:.1} off {:.4} {:.4} com {:+.4} {:+.4} {:+.4} along {:+.4} turn {:.3} fr {:.1} {:.1} fturn {:.4} {:.4} slipv {:+.4} {:+.4} {:+.4}",
                s.t, s.phase, s.pad_y_m[0], s.pad_y_m[1], s.finger_speed_m_s[0], s.finger_speed_m_s[1],
                s.pad_force_n[0], s.pad_force_n[1], s.pad_contacts[0], s.pad_contacts[1],
                s.pad_penetration_m[0], s.pad_penetration_m[1], s.palm_force_n, s.finger_off_axis_m[0], s.finger_off_axis_m[1], s.object_com_hand_m[0],
                s.object_com_hand_m[1], s.object_com_hand_m[2], s.object_along_pads_m, s.object_turn_rad,
                s.pad_friction_n[0], s.pad_friction_n[1], s.finger_turn_rad[0], s.finger_turn_rad[1],
                s.object_slip_m_s[0], s.object_slip_m_s[1], s.object_slip_m_s[2]
            );
        }
    }
    eprintln!("{r:?}");
}

/// YCB's mustard bottle (scan frame: z up, base at z ≈ 0; 86 × 64 mm across at mid-height).
fn mustard_mesh() -> TriMesh {
    let path = crate::cloud::io::tests::data("meshes/ycb/006_mustard_bottle.ply");
    crate::cloud::io::load_mesh(path, crate::cloud::io::Units::Metres).unwrap()
}

/// A side grasp at mid-height across the bottle's body: its section there is an oval 96 × 52 mm
/// whose long axis runs at −16° to the scan's x axis (principal axes of the mesh vertices within
/// 1 cm of z = 0.09). The jaws close across the short axis and approach along the long one from
/// its +x end, the palm 3 mm clear of it; the pads span the section's widest 50 mm down to 37 mm,
/// a taper of 12° per side, inside μ = 0.5's friction cone (26.6°): it should hold.
fn mustard_grasp() -> SimGrasp {
    let th = (-16.0f32).to_radians();
    let (major, minor) = ([th.cos(), th.sin()], [-th.sin(), th.cos()]);
    // Section centre, then 16 mm along the long axis and 5 mm along the short one.
    let (m, n) = (0.016, -0.005);
    let position = [
        -0.0129 + m * major[0] + n * minor[0],
        -0.0179 + m * major[1] + n * minor[1],
        0.09,
    ];
    // Columns: approach = −major, closing = minor, binormal = approach × closing = −z.
    let rotation = [
        [-major[0], minor[0], 0.0],
        [-major[1], minor[1], 0.0],
        [0.0, 0.0, -1.0],
    ];
    SimGrasp {
        position,
        rotation,
        width: 0.056,
    }
}

/// YCB's cracker box (scan frame: z up, base at z ≈ 0; 72 × 164 × 213 mm bounding box).
fn cracker_mesh() -> TriMesh {
    let path = crate::cloud::io::tests::data("meshes/ycb/003_cracker_box.ply");
    crate::cloud::io::load_mesh(path, crate::cloud::io::Units::Metres).unwrap()
}

/// A top-down grasp across the cracker box's 72 mm faces, above its centre of mass (the centre
/// of its bounding box in x and y), the grasp centre 10 mm below the top: gravity pulls along
/// the pads, with no lever about them.
fn cracker_grasp() -> SimGrasp {
    SimGrasp {
        position: [-0.0129, -0.0141, 0.200],
        // Columns: approach −z, closing x, binormal approach × closing = −y.
        rotation: [[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]],
        width: 0.072,
    }
}
