//! One grasp trial in rapier: jaws open at the grasp pose (a start inside the object is a
//! collision, never simulated), close without gravity until both fingers stall at the force
//! limit, lift 10 cm with gravity, then shake (see [`SimConfig`]). After each stage the object must
//! touch both pads; the trial stops at the first stage it does not.
use super::config::SimConfig;
use super::gripper_bodies::{insert_gripper, Actuation, GripperBodies, OBJECT_GROUPS};
use super::object_body::SimObject;
use super::protocol::{lifted, shaken};
use super::trace::TraceStep;
use crate::detect::gripper::Gripper;
use crate::detect::pose::CLEARANCE;
use crate::geometry::P3;
use crate::mechanics::{collides_with_mesh, MeshIndex};
use crate::{CoreError, Result};
use rapier3d::na::{Matrix3, Rotation3, UnitQuaternion};
use rapier3d::prelude::*;
use serde::Serialize;

/// A grasp to try, in the mesh frame: `rotation` row-major with columns approach, closing axis,
/// binormal (detect's convention); the pads start at ±(`width`/2 + 3 mm) on the closing axis, at
/// most at the gripper's full opening.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SimGrasp {
    pub position: P3,
    pub rotation: [[f32; 3]; 3],
    pub width: f32,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Still between both pads after the last shake stage.
    Held,
    /// Lost contact with a pad during lift or shake (`failed_stage` says when).
    Dropped,
    /// The jaws closed without holding it between both pads.
    Missed,
    /// The open gripper already overlaps the object: not simulated.
    Collision,
}

/// What one trial measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrialResult {
    pub outcome: Outcome,
    /// Stages passed, in [`SimConfig::stage_labels`] order (0 = not even held after closing).
    pub stages_held: usize,
    /// Label of the first stage failed, if any.
    pub failed_stage: Option<String>,
    /// `stages_held` plus 0.5/(1 + slip in mm): a continuous margin, ties broken by less slip.
    pub margin: f32,
    /// How far the object's centre of mass moved in the hand frame from the end of closing to the
    /// end of the trial (m).
    pub slip_m: f32,
    /// Jaw opening when the fingers stopped (m).
    pub closed_width_m: f32,
    /// Simulated time (s).
    pub sim_time_s: f32,
}

impl TrialResult {
    pub fn success(&self) -> bool {
        self.outcome == Outcome::Held
    }

    fn not_simulated(outcome: Outcome, failed: &str) -> Self {
        Self {
            outcome,
            stages_held: 0,
            failed_stage: Some(failed.into()),
            margin: 0.0,
            slip_m: 0.0,
            closed_width_m: f32::NAN,
            sim_time_s: 0.0,
        }
    }
}

/// Rotation matrix (row-major, orthonormal within 1e-3, determinant +1) → unit quaternion.
pub fn rigid_rotation(r: &[[f32; 3]; 3]) -> Result<UnitQuaternion<Real>> {
    let m = Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    );
    let finite = m.iter().all(|v| v.is_finite());
    let orthonormal = (m.transpose() * m - Matrix3::identity()).abs().max() < 1e-3;
    if !(finite && orthonormal && m.determinant() > 0.0) {
        return Err(CoreError::Input(format!(
            "rotation {r:?} is not a rigid rotation (orthonormal, determinant +1)"
        )));
    }
    // Exact conversion (nalgebra's `from_matrix` iterates from the identity and stalls at
    // half-turns: a grasp rotated 180° was simulated unrotated, its palm inside the object).
    Ok(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(m),
    ))
}

/// Starts each step's friction from zero instead of warm-starting it. Rapier 0.22 stores a
/// contact's friction impulse as two components in a tangent basis that it picks afresh every
/// step along the bodies' relative velocity, and warm-starts the next step with those
/// components in the new basis: between a squeezed object and a pad, where that velocity is
/// noise, the carried impulse lands in a random direction each step, and the solver spends
/// friction undoing it. Traced on the centred, unloaded box at 70 N: the pads' friction summed
/// to 42 % of μ·N without this reset and 5 % with it (the box's weight needs 2 %). Bullet
/// disabled friction warm starting for the same reason (bulletphysics/bullet3#2402). The normal
/// impulses are still warm-started.
struct FreshFriction;

impl PhysicsHooks for FreshFriction {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        for c in context.solver_contacts.iter_mut() {
            c.warmstart_tangent_impulse = Default::default();
        }
    }
}

/// A rapier world with the object at rest in the mesh frame and the open gripper.
struct World {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    joints: ImpulseJointSet,
    multibody: MultibodyJointSet,
    islands: IslandManager,
    broad: DefaultBroadPhase,
    narrow: NarrowPhase,
    ccd: CCDSolver,
    pipeline: PhysicsPipeline,
    params: IntegrationParameters,
    object: RigidBodyHandle,
    object_collider: ColliderHandle,
    time: f32,
    /// Steps recorded when tracing, under the current `phase`.
    trace: Option<Vec<TraceStep>>,
    phase: String,
    start_rotation: UnitQuaternion<Real>,
}

impl World {
    fn step(&mut self, gravity: f32) {
        self.pipeline.step(
            &Vector::new(0.0, 0.0, -gravity),
            &self.params,
            &mut self.islands,
            &mut self.broad,
            &mut self.narrow,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.joints,
            &mut self.multibody,
            &mut self.ccd,
            None,
            &FreshFriction,
            &(),
        );
        self.time += self.params.dt;
    }

    fn touches(&self, c: ColliderHandle) -> bool {
        self.narrow
            .contact_pair(c, self.object_collider)
            .is_some_and(|p| p.has_any_active_contact)
    }

    /// Normal force (N), active contact points, deepest penetration (m) and friction force (N)
    /// between `c` and the object over the last step.
    ///
    /// The forces come from the impulses of the step's last solver substep (scaled by the
    /// substeps), not from rapier's per-step totals: those count the warm-start impulse carried
    /// over from the previous step once more, so they read (substeps + 1)/substeps too high
    /// (a 70 N cap read 74.4 N at 16 substeps, 87 N at 4 and 140 N at 1, traced; an earlier
    /// round took this for the motor overshooting its cap). The friction force is the sum of the
    /// points' tangent impulse magnitudes, to set against μ times the normal force: where it is
    /// near it, the contact is sliding or about to.
    fn pad_contact(&self, c: ColliderHandle) -> (f32, usize, f32, f32) {
        let Some(pair) = self.narrow.contact_pair(c, self.object_collider) else {
            return (0.0, 0, 0.0, 0.0);
        };
        let per_s = self.params.num_solver_iterations.get() as f32 / self.params.dt;
        // The solver wrote the step's last-substep impulses into the manifolds' points as their
        // warm start (the solver contacts rebuilt after the step carry them too, but the friction
        // reset has already cleared theirs). Points the step did not solve keep zeros.
        let data = || {
            pair.manifolds
                .iter()
                .flat_map(|m| m.points.iter().map(|p| &p.data))
        };
        let force = data().map(|d| d.warmstart_impulse).sum::<f32>() * per_s;
        let friction = data()
            .map(|d| d.warmstart_tangent_impulse.norm())
            .sum::<f32>()
            * per_s;
        let points = pair
            .manifolds
            .iter()
            .map(|m| m.data.solver_contacts.len())
            .sum();
        let depth = pair
            .find_deepest_contact()
            .map_or(0.0, |(_, c)| (-c.dist).max(0.0));
        (force, points, depth, friction)
    }

    fn record(&mut self, g: &GripperBodies) {
        if self.trace.is_none() {
            return;
        }
        let hand = *self.bodies[g.hand].position();
        let com = hand.inverse() * self.object_com();
        let turn = (hand.rotation.inverse() * self.bodies[self.object].position().rotation)
            .angle_to(&self.start_rotation);
        let c = g.finger_colliders.map(|c| self.pad_contact(c));
        let finger_turn_rad = g
            .fingers
            .map(|f| self.bodies[f].position().rotation.angle_to(&hand.rotation));
        let fingers_vel =
            (self.bodies[g.fingers[0]].linvel() + self.bodies[g.fingers[1]].linvel()) / 2.0;
        let slip = hand.rotation.inverse() * (self.bodies[self.object].linvel() - fingers_vel);
        let step = TraceStep {
            t: self.time,
            phase: self.phase.clone(),
            pad_y_m: [
                g.finger_y[0] - g.half_thickness_m,
                g.finger_y[1] + g.half_thickness_m,
            ],
            finger_speed_m_s: g.speed_m_s,
            finger_off_axis_m: g.off_axis_m,
            pad_force_n: c.map(|c| c.0),
            palm_force_n: self.pad_contact(g.palm_collider).0,
            pad_contacts: c.map(|c| c.1),
            pad_penetration_m: c.map(|c| c.2),
            object_com_hand_m: [com.x, com.y, com.z],
            object_along_pads_m: com.x - (g.finger_x[0] + g.finger_x[1]) / 2.0,
            object_turn_rad: turn,
            pad_friction_n: c.map(|c| c.3),
            finger_turn_rad,
            object_slip_m_s: [slip.x, slip.y, slip.z],
        };
        if let Some(t) = &mut self.trace {
            t.push(step);
        }
    }

    fn object_com(&self) -> Point<Real> {
        // Rapier keeps the centre of mass in world coordinates.
        *self.bodies[self.object].center_of_mass()
    }
}

/// Runs one trial. `index` is the object's mesh (for the start-pose collision test, exact
/// against the triangles); `object` its decomposition.
pub fn run_trial(
    object: &SimObject,
    index: &MeshIndex,
    gripper: &Gripper,
    act: Actuation,
    grasp: &SimGrasp,
    cfg: &SimConfig,
) -> Result<TrialResult> {
    run_trial_traced(object, index, gripper, act, grasp, cfg, None)
}

/// [`run_trial`], recording every physics step into `trace` when given.
pub fn run_trial_traced(
    object: &SimObject,
    index: &MeshIndex,
    gripper: &Gripper,
    act: Actuation,
    grasp: &SimGrasp,
    cfg: &SimConfig,
    trace: Option<&mut Vec<TraceStep>>,
) -> Result<TrialResult> {
    let q = rigid_rotation(&grasp.rotation)?;
    if !(grasp.position.iter().all(|v| v.is_finite())
        && grasp.width.is_finite()
        && grasp.width >= 0.0
        && grasp.width <= gripper.max_opening_m + 1e-4)
    {
        return Err(CoreError::Input(format!(
            "grasp width {} m (or position) is outside the gripper's opening",
            grasp.width
        )));
    }
    // The jaws open 3 mm beyond the grasp's width on each side, but no wider than the gripper
    // opens: `detect` returns widths up to the maximum opening itself.
    let open_width = grasp
        .width
        .min(gripper.max_opening_m - 2.0 * CLEARANCE)
        .max(0.0);
    if collides_with_mesh(index, grasp.position, grasp.rotation, open_width, gripper)? {
        return Ok(TrialResult::not_simulated(
            Outcome::Collision,
            "open gripper overlaps the object",
        ));
    }
    let p = grasp.position;
    let start = Isometry::from_parts(Translation::new(p[0], p[1], p[2]), q);

    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    let object_body = bodies.insert(
        RigidBodyBuilder::dynamic()
            .additional_mass_properties(object.mass_properties)
            .can_sleep(false),
    );
    let object_collider = colliders.insert_with_parent(
        ColliderBuilder::new(object.shape.clone())
            .density(0.0)
            .friction(cfg.friction)
            .restitution(0.0)
            .collision_groups(OBJECT_GROUPS)
            .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS),
        object_body,
        &mut bodies,
    );
    let mut joints = ImpulseJointSet::new();
    // Finger moving mass: the object's, at least a Panda finger's 20 g (see gripper_bodies).
    let finger_mass = object.mass_kg().max(0.02);
    let mut g = insert_gripper(
        &mut bodies,
        &mut colliders,
        &mut joints,
        gripper,
        act,
        start,
        open_width,
        cfg.friction,
        finger_mass,
    );
    let params = IntegrationParameters {
        dt: cfg.dt_s,
        contact_natural_frequency: cfg.contact_frequency_hz,
        num_solver_iterations: std::num::NonZeroUsize::new(cfg.solver_iterations.max(1))
            .expect("at least one"),
        length_unit: cfg.length_unit_m,
        num_internal_pgs_iterations: cfg.pgs_iterations.max(1),
        ..IntegrationParameters::default()
    };
    let mut w = World {
        bodies,
        colliders,
        joints,
        multibody: MultibodyJointSet::new(),
        islands: IslandManager::new(),
        broad: DefaultBroadPhase::new(),
        narrow: NarrowPhase::new(),
        ccd: CCDSolver::new(),
        pipeline: PhysicsPipeline::new(),
        params,
        object: object_body,
        object_collider,
        time: 0.0,
        trace: trace.is_some().then(Vec::new),
        phase: "close".into(),
        start_rotation: q.inverse(),
    };
    let steps = |s: f32| (s / cfg.dt_s).round().max(1.0) as usize;
    // One step: the hand sent to its next pose, physics, then the fingers' state read back.
    let advance = |w: &mut World, g: &mut GripperBodies, pose: Isometry<Real>, gravity: f32| {
        g.drive(&mut w.bodies, pose, w.params.dt);
        g.centre(&mut w.joints);
        w.step(gravity);
        g.measure(&w.bodies);
        w.record(g);
    };
    let labels = cfg.stage_labels();
    let mut protocol = || -> TrialResult {
        let held = |w: &World, g: &GripperBodies| g.finger_colliders.iter().all(|&c| w.touches(c));

        // Close: until both fingers have stopped (speed below 2 % of the closing speed for 5 steps).
        let mut still = 0;
        for _ in 0..steps(cfg.max_close_s) {
            advance(&mut w, &mut g, start, 0.0);
            let moving = g
                .speed_m_s
                .iter()
                .any(|v| v.abs() > 0.02 * act.closing_speed_m_s);
            still = if moving { 0 } else { still + 1 };
            if still >= 5 && w.time > 0.02 {
                break;
            }
        }
        w.phase = "settle".into();
        for _ in 0..steps(cfg.settle_s) {
            advance(&mut w, &mut g, start, 0.0);
        }
        let closed_width_m = g.opening();
        let fail = |w: &World, outcome, stages_held: usize, slip_m: f32| TrialResult {
            outcome,
            stages_held,
            failed_stage: labels.get(stages_held).cloned(),
            margin: stages_held as f32 + 0.5 / (1.0 + 1000.0 * slip_m),
            slip_m,
            closed_width_m,
            sim_time_s: w.time,
        };
        if !held(&w, &g) || closed_width_m < 1e-3 {
            let mut r = fail(&w, Outcome::Missed, 0, 0.0);
            r.margin = 0.0;
            return r;
        }
        // The object's centre of mass relative to the pads (hand frame, from the pads' midpoint,
        // which moves along the closing axis when the object sits off-centre).
        let hand_frame_com = |w: &World, g: &GripperBodies| {
            (w.bodies[g.hand].position().inverse() * w.object_com()).coords - g.pad_midpoint()
        };
        let com0 = hand_frame_com(&w, &g);
        let slip = |w: &World, g: &GripperBodies| (hand_frame_com(w, g) - com0).norm();

        // Lift, then hold.
        w.phase = "lift".into();
        let n = steps(cfg.lift_s);
        for i in 1..=n {
            let next = lifted(&start, cfg.lift_m, i as f32 / n as f32);
            advance(&mut w, &mut g, next, cfg.gravity);
        }
        let top = lifted(&start, cfg.lift_m, 1.0);
        w.phase = "hold".into();
        for _ in 0..steps(cfg.hold_s) {
            advance(&mut w, &mut g, top, cfg.gravity);
        }
        if !held(&w, &g) {
            return fail(&w, Outcome::Dropped, 1, slip(&w, &g));
        }
        for (k, stage) in cfg.shake.iter().enumerate() {
            w.phase = stage.label();
            let n = steps(stage.duration_s());
            for i in 1..=n {
                let t = i as f32 * stage.duration_s() / n as f32;
                advance(&mut w, &mut g, shaken(&top, stage, t), cfg.gravity);
            }
            if !held(&w, &g) {
                return fail(&w, Outcome::Dropped, 2 + k, slip(&w, &g));
            }
        }
        let slip_m = slip(&w, &g);
        TrialResult {
            outcome: Outcome::Held,
            stages_held: labels.len(),
            failed_stage: None,
            margin: labels.len() as f32 + 0.5 / (1.0 + 1000.0 * slip_m),
            slip_m,
            closed_width_m,
            sim_time_s: w.time,
        }
    };
    let result = protocol();
    if let (Some(out), Some(steps)) = (trace, w.trace.take()) {
        *out = steps;
    }
    Ok(result)
}
