//! The gripper in the physics world: the palm on a kinematic hand body that follows the
//! protocol's trajectory, and two finger bodies on prismatic joints along the closing axis. The
//! boxes are the ones the detector's collision check uses ([`gripper_boxes`]): pads are flat faces,
//! the finger width across the closing axis.
//!
//! The fingers move as one mechanism, as a Panda's or a Piper's do (one drive, mirrored jaws):
//! each finger slides on its own prismatic joint to the hand (which alone holds its orientation),
//! a force-capped linear actuator between the two fingers squeezes them together, and finger 0's
//! joint limits are moved every step to keep the pads symmetric about the hand's centre plane
//! ([`GripperBodies::centre`]). Before, each finger had its own force-capped motor to the hand:
//! once both stalled the squeezed pair was free to slide along the closing axis (nothing in two
//! saturated motors fixes their midpoint), and under the shake along the closing axis it drifted
//! 20 mm to one finger's travel limit and was thrown out (traced: both pads at −0.045 m/s; the
//! box grasped with the jaws fully open dropped at the last stage). A mimic coupling through a
//! stiff velocity servo on finger 1, tried earlier, chattered (±0.1–0.3 m/s): here the coupling
//! is a position limit and the squeeze an internal force, so neither fights the other. A chain
//! (finger 1 jointed to finger 0) was tried and let finger 1 turn by 0.6 rad under a sphere's
//! off-centre contact, so each finger's orientation is held by the hand directly.
//!
//! The hand is a velocity-based kinematic body given, each step, the velocity that takes it to
//! the next pose: with a position-based one the joints saw the hand jump at the end of the step
//! and the fingers trailed it by one step of motion (2.9 mm at the 1 g shake's peak speed, traced).
//!
//! Each finger's moving mass is the object's mass (at least 20 g, a Panda finger). An earlier
//! round measured a squeezed object creeping when finger and object masses differed tenfold; with
//! the solver settings of [`super::SimConfig`] and the coupled fingers that is gone (the centred
//! 154 g box slips 0.95 mm over the protocol with 20 g fingers, 0.9 mm with 154 g ones, traced),
//! but the rule is kept, a numerical choice, stated, not a physical one.
use crate::detect::gripper::Gripper;
use crate::detect::pose::gripper_boxes;
use crate::geometry::P3;
use crate::{CoreError, Result};
use rapier3d::prelude::*;
use std::path::Path;

/// What the simulation needs beyond the geometry: from the gripper file, never guessed.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Actuation {
    pub force_limit_n: f32,
    pub closing_speed_m_s: f32,
}

impl Actuation {
    /// The gripper's force limit and closing speed; a gripper file without them is refused
    /// (a made-up default would decide which grasps hold), naming `source`.
    pub fn from_gripper(g: &Gripper, source: &Path) -> Result<Self> {
        let missing = |key: &str| {
            CoreError::file(
                source,
                format!(
                    "gripper `{}` has no {key}: simulating needs the finger force limit (N) and \
                     closing speed (m/s) in the gripper file (the presets have both)",
                    g.name
                ),
            )
        };
        Ok(Self {
            force_limit_n: g
                .finger_force_limit_n
                .ok_or_else(|| missing("finger_force_limit_n"))?,
            closing_speed_m_s: g
                .closing_speed_m_s
                .ok_or_else(|| missing("closing_speed_m_s"))?,
        })
    }
}

/// The gripper's bodies and the fingers' state along the closing axis.
pub struct GripperBodies {
    pub hand: RigidBodyHandle,
    pub fingers: [RigidBodyHandle; 2],
    /// Finger 0's joint to the hand, whose limits hold the pads symmetric (see [`Self::centre`]).
    pub centring: ImpulseJointHandle,
    /// Finger centres along the closing axis at the open pose (m).
    centre_y_m: [f32; 2],
    pub finger_colliders: [ColliderHandle; 2],
    pub palm_collider: ColliderHandle,
    /// How far each finger may travel inward before its pad reaches the centre plane (m).
    pub travel_m: f32,
    pub half_thickness_m: f32,
    /// Finger centres along the closing axis in the hand frame (m), updated by `measure`.
    pub finger_y: [f32; 2],
    /// Each finger's speed relative to the hand (m/s), updated by `measure`.
    pub speed_m_s: [f32; 2],
    /// How far each finger has left its joint's line (approach and binormal offsets, m): the
    /// joints' own error, which should stay far below a millimetre.
    pub off_axis_m: [f32; 2],
    /// Each finger's centre along the approach axis in the hand frame (m).
    pub finger_x: [f32; 2],
    open_xz: [[f32; 2]; 2],
}

/// Gripper colliders touch only the object (group 2), never each other.
pub const GRIPPER_GROUPS: InteractionGroups =
    InteractionGroups::new(Group::GROUP_1, Group::GROUP_2);
pub const OBJECT_GROUPS: InteractionGroups = InteractionGroups::new(Group::GROUP_2, Group::GROUP_1);

/// Box centre and half extents from `(min, max)` corners.
fn centre_half(b: &(P3, P3)) -> (Vector<Real>, Vector<Real>) {
    let (lo, hi) = b;
    let c = Vector::new(lo[0] + hi[0], lo[1] + hi[1], lo[2] + hi[2]) / 2.0;
    let h = Vector::new(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2.0;
    (c, h)
}

/// Inserts the gripper at `hand_pose` (grasp frame: x approach, y closing, z binormal; origin
/// midway between the jaws), opened to `width` (pads at ±(width/2 + clearance)).
#[allow(clippy::too_many_arguments)]
pub fn insert_gripper(
    bodies: &mut RigidBodySet,
    colliders: &mut ColliderSet,
    joints: &mut ImpulseJointSet,
    g: &Gripper,
    act: Actuation,
    hand_pose: Isometry<Real>,
    width: f32,
    friction: f32,
    finger_mass_kg: f32,
) -> GripperBodies {
    let [f_plus, f_minus, palm] = gripper_boxes(g, width);
    let hand = bodies.insert(
        RigidBodyBuilder::kinematic_velocity_based()
            .position(hand_pose)
            .can_sleep(false),
    );
    let (pc, ph) = centre_half(&palm);
    let palm_collider = colliders.insert_with_parent(
        ColliderBuilder::cuboid(ph.x, ph.y, ph.z)
            .translation(pc)
            .friction(friction)
            .collision_groups(GRIPPER_GROUPS),
        hand,
        bodies,
    );
    let mut fingers = [hand; 2];
    let mut finger_colliders = [ColliderHandle::invalid(); 2];
    let mut finger_y = [0.0; 2];
    let (c0, h0) = centre_half(&f_plus);
    let travel_m = c0.y - h0.y;
    let centres = [f_plus, f_minus].map(|b| centre_half(&b).0);
    for (k, b) in [f_plus, f_minus].iter().enumerate() {
        let (c, h) = centre_half(b);
        let body = bodies.insert(
            RigidBodyBuilder::dynamic()
                .position(hand_pose * Translation::from(c))
                .can_sleep(false),
        );
        let volume = 8.0 * h.x * h.y * h.z;
        finger_colliders[k] = colliders.insert_with_parent(
            ColliderBuilder::cuboid(h.x, h.y, h.z)
                .density(finger_mass_kg / volume)
                .friction(friction)
                .restitution(0.0)
                .collision_groups(GRIPPER_GROUPS),
            body,
            bodies,
        );
        fingers[k] = body;
        finger_y[k] = c.y;
    }
    // Finger 0 (+y) slides on the hand, held by its joint's limits at the position that keeps
    // the pads symmetric about the hand's centre plane (moved each step by `centre`): the
    // mechanism's coupling. Its joint coordinate is 0 at the open pose, −travel at the centre.
    let centring = joints.insert(
        hand,
        fingers[0],
        PrismaticJointBuilder::new(Vector::y_axis())
            .local_anchor1(Point::from(centres[0]))
            .local_anchor2(Point::origin())
            .limits([0.0, 0.0])
            .contacts_enabled(false),
        true,
    );
    // Finger 1 (−y) slides on the hand, free along the closing axis (joint coordinate 0 at the
    // open pose, +travel at the centre plane).
    joints.insert(
        hand,
        fingers[1],
        PrismaticJointBuilder::new(Vector::y_axis())
            .local_anchor1(Point::from(centres[1]))
            .local_anchor2(Point::origin())
            .limits([0.0, travel_m])
            .contacts_enabled(false),
        true,
    );
    // The drive: a linear actuator between the fingers along the closing axis (a joint that
    // locks nothing, only motorised), a velocity motor at the two fingers' combined closing speed
    // whose force is capped at the limit. Acting between the fingers, it presses each pad with
    // exactly the cap once they stall. Force-based damper F = D·(v_target − v), D chosen so F
    // reaches the cap once the pair is slowed by 1 %. The fingers' orientation is held by their
    // own joints to the hand, not through one another (a chain finger → finger let the outer
    // finger turn by 0.6 rad under a sphere's off-centre contact, traced).
    let closing = 2.0 * act.closing_speed_m_s;
    let damping = 100.0 * act.force_limit_n / closing;
    joints.insert(
        fingers[0],
        fingers[1],
        GenericJointBuilder::new(JointAxesMask::empty())
            .local_axis1(Vector::y_axis())
            .local_axis2(Vector::y_axis())
            .local_anchor1(Point::from(centres[1] - centres[0]))
            .local_anchor2(Point::origin())
            .motor_model(JointAxis::LinX, MotorModel::ForceBased)
            .motor_velocity(JointAxis::LinX, closing, damping)
            .motor_max_force(JointAxis::LinX, act.force_limit_n)
            .contacts_enabled(false),
        true,
    );
    GripperBodies {
        hand,
        fingers,
        centring,
        centre_y_m: [centres[0].y, centres[1].y],
        finger_colliders,
        palm_collider,
        travel_m,
        half_thickness_m: h0.y,
        finger_y,
        speed_m_s: [0.0; 2],
        off_axis_m: [0.0; 2],
        finger_x: std::array::from_fn(|k| centre_half(&[f_plus, f_minus][k]).0.x),
        open_xz: std::array::from_fn(|k| {
            let (c, _) = centre_half(&[f_plus, f_minus][k]);
            [c.x, c.z]
        }),
    }
}

impl GripperBodies {
    /// Reads each finger's offset and speed along the closing axis, relative to the hand.
    pub fn measure(&mut self, bodies: &RigidBodySet) {
        let hand = &bodies[self.hand];
        let inv = hand.position().inverse();
        let axis = hand.position().rotation * Vector::y();
        for k in 0..2 {
            let f = &bodies[self.fingers[k]];
            let local = (inv * f.position()).translation;
            self.finger_y[k] = local.y;
            self.finger_x[k] = local.x;
            self.off_axis_m[k] = (local.x - self.open_xz[k][0]).hypot(local.z - self.open_xz[k][1]);
            self.speed_m_s[k] = (f.linvel() - hand.linvel()).dot(&axis);
        }
    }

    /// Sends the hand (and with it, through the joints, the fingers) to `hand_pose`.
    pub fn drive(&mut self, bodies: &mut RigidBodySet, hand_pose: Isometry<Real>, dt: f32) {
        let hand = &mut bodies[self.hand];
        let now = *hand.position();
        // Rapier turns a body about its centre of mass (the palm's, here): the linear velocity
        // is that point's.
        let com = hand.mass_properties().local_mprops.local_com;
        let linvel = (hand_pose * com - now * com) / dt;
        let angvel = (hand_pose.rotation * now.rotation.inverse()).scaled_axis() / dt;
        hand.set_linvel(linvel, true);
        hand.set_angvel(angvel, true);
    }

    /// Moves finger 0's joint limits to the coordinate that puts the pads symmetric about the
    /// hand's centre plane at the current opening: the pair can no longer drift along the
    /// closing axis, as the fingers of a Panda or Piper hand (one drive, mirrored) cannot. The
    /// target lags by one step, a fraction of a millimetre while closing, none once stalled; the
    /// limit is not rigid under load: on the unit-test box the pads' midpoint left the centre
    /// plane by at most 3.3 mm, in the 1 g shake along the closing axis (traced).
    pub fn centre(&self, joints: &mut ImpulseJointSet) {
        let half = (self.finger_y[0] - self.finger_y[1]) / 2.0;
        let open_half = (self.centre_y_m[0] - self.centre_y_m[1]) / 2.0;
        let q = (half - open_half).clamp(-self.travel_m, 0.0);
        if let Some(j) = joints.get_mut(self.centring) {
            j.data.set_limits(JointAxis::LinX, [q, q]);
        }
    }

    /// Opening between the pads (m).
    pub fn opening(&self) -> f32 {
        (self.finger_y[0] - self.half_thickness_m) - (self.finger_y[1] + self.half_thickness_m)
    }

    /// Midpoint of the pads along the closing axis in the hand frame (the other coordinates
    /// are the hand's: the joints hold them).
    pub fn pad_midpoint(&self) -> Vector<Real> {
        Vector::new(0.0, (self.finger_y[0] + self.finger_y[1]) / 2.0, 0.0)
    }
}
