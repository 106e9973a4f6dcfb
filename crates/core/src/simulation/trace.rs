//! A step-by-step record of one trial (finger offsets, pad forces, the object's pose in the hand
//! frame), so a surprising outcome can be explained from what the physics did, not guessed at.
use serde::Serialize;

/// The state after one physics step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TraceStep {
    /// Simulated time (s).
    pub t: f32,
    /// `close`, `settle`, `lift`, `hold` or the shake stage's label.
    pub phase: String,
    /// Each finger's pad face along the closing axis in the hand frame (m; + side, − side).
    pub pad_y_m: [f32; 2],
    /// Each finger's speed along the closing axis relative to the hand (m/s).
    pub finger_speed_m_s: [f32; 2],
    /// How far each finger has left its joint's line (m).
    pub finger_off_axis_m: [f32; 2],
    /// Normal force each pad exerts on the object (N), from the contact impulses of the step.
    pub pad_force_n: [f32; 2],
    /// Normal force the palm exerts on the object (N).
    pub palm_force_n: f32,
    /// Active contact points per pad.
    pub pad_contacts: [usize; 2],
    /// Deepest penetration between each pad and the object (m, ≥ 0).
    pub pad_penetration_m: [f32; 2],
    /// The object's centre of mass in the hand frame (approach, closing, binormal; m).
    pub object_com_hand_m: [f32; 3],
    /// The centre of mass's approach coordinate relative to the fingers' mean (m): slip along
    /// the pads, free of the fingers' own lag behind the hand.
    pub object_along_pads_m: f32,
    /// How far the object has turned relative to the hand since the start (rad).
    pub object_turn_rad: f32,
    /// Friction force each pad exerts on the object (N): the magnitude of the summed tangent
    /// impulses of the step, to set against `μ ·` [`Self::pad_force_n`].
    pub pad_friction_n: [f32; 2],
    /// How far each finger has turned relative to the hand (rad): the joints' angular error.
    pub finger_turn_rad: [f32; 2],
    /// The object's centre-of-mass velocity relative to the fingers' mean, in the hand frame
    /// (approach, closing, binormal; m/s): the slip rate.
    pub object_slip_m_s: [f32; 3],
}
