//! The trial protocol's physical constants, stated once: friction, density, time step, lift and
//! the shake sequence. Defaults follow ACRONYM's protocol (close, lift, shake; success = the object
//! is still between the fingers) with household magnitudes; none was tuned on results.
use super::object_body::ObjectShape;
use crate::{CoreError, Result};
use serde::Serialize;

/// One shake stage: a (1 − cos) excursion of the hand (start and end at rest, zero velocity), one
/// period long, along or about an axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ShakeStage {
    /// `translate` (along a world axis) or `rotate` (about a hand axis, through the grasp centre).
    pub kind: ShakeKind,
    /// World axis (x, y, z) for translations; hand axis (approach, closing, binormal) for rotations.
    pub axis: usize,
    /// Peak linear (m/s²) or angular (rad/s²) acceleration of the excursion.
    pub peak_acceleration: f32,
    pub frequency_hz: f32,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ShakeKind {
    Translate,
    Rotate,
}

impl ShakeStage {
    /// Peak excursion: displacement `(A/2)(1 − cos ωt)` has peak acceleration `(A/2)ω²`.
    pub fn amplitude(&self) -> f32 {
        let w = 2.0 * std::f32::consts::PI * self.frequency_hz;
        2.0 * self.peak_acceleration / (w * w)
    }

    pub fn duration_s(&self) -> f32 {
        1.0 / self.frequency_hz
    }

    pub fn label(&self) -> String {
        let (unit, names) = match self.kind {
            ShakeKind::Translate => ("m/s²", ["world x", "world y", "world z"]),
            ShakeKind::Rotate => ("rad/s²", ["approach", "closing axis", "binormal"]),
        };
        let verb = match self.kind {
            ShakeKind::Translate => "along",
            ShakeKind::Rotate => "about",
        };
        format!(
            "{verb} {} {:.1} {unit}",
            names[self.axis], self.peak_acceleration
        )
    }
}

/// Standard gravity (m/s²); the shake's linear levels are stated in g.
pub const G: f32 = 9.81;

/// Two levels, each shaking along the three world axes and about the three hand axes at 2 Hz:
/// 0.5 g / 16 rad/s² then 1 g / 32 rad/s² (a brisk arm motion: at 1 g and 2 Hz the hand travels
/// ±6 cm; the rotation peaks at ±0.2 rad, 2.5 rad/s). The levels grade the margin.
pub fn default_shake() -> Vec<ShakeStage> {
    let mut v = Vec::new();
    for (lin, ang) in [(0.5 * G, 15.8), (G, 31.6)] {
        for axis in 0..3 {
            v.push(ShakeStage {
                kind: ShakeKind::Translate,
                axis,
                peak_acceleration: lin,
                frequency_hz: 2.0,
            });
        }
        for axis in 0..3 {
            v.push(ShakeStage {
                kind: ShakeKind::Rotate,
                axis,
                peak_acceleration: ang,
                frequency_hz: 2.0,
            });
        }
    }
    v
}

/// Everything a trial needs besides the object, the gripper and the grasp.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimConfig {
    /// Coulomb friction μ of object and pads (both colliders; rapier averages them).
    pub friction: f32,
    /// Object density (kg/m³) over the mesh's enclosed volume. 400 kg/m³: household objects are
    /// mostly hollow or packaged; YCB's cracker box, mustard bottle and apple weigh 411 g, 603 g
    /// and 68 g for solid volumes near 2.5 L, 0.75 L and 0.2 L (160–800 kg/m³).
    pub density_kg_m3: f32,
    /// Physics step (s): 240 Hz.
    pub dt_s: f32,
    /// Rapier's solver substeps per step (its `num_solver_iterations`). 1, not rapier's 4: with
    /// substeps (one Gauss–Seidel pass each, positions integrated after every pass) the light
    /// fingers, held by their joints and pressed off-centre by 70 N contacts, never settled: a
    /// squeezed, unloaded box and both fingers kept an angular velocity of ~0.25 rad/s about the
    /// closing axis that the position correction cancelled every step, and the pads' friction
    /// spent 37 % of its capacity (μ·N) fighting it (76 % at peaks), so the 0.5 g shake turned
    /// the box by 0.2 rad (traced on the primitive box, 16 substeps). One step with
    /// [`Self::pgs_iterations`] passes solves joints and contacts together before integrating:
    /// friction then carries 3–5 % of its capacity (the box's weight needs 2 %).
    pub solver_iterations: usize,
    /// Gauss–Seidel passes per substep (rapier's `num_internal_pgs_iterations`). 16: at 16 and 32
    /// the centred box's slip over the whole protocol was 0.9 and 0.3 mm (traced); with the
    /// earlier independent fingers, 2 substeps of 8 passes let it slip 1.9 mm.
    pub pgs_iterations: usize,
    /// Contact stiffness as rapier's natural frequency (Hz). Rapier's default (30 Hz) is soft:
    /// its stiffness scales with the bodies' masses, so a finger pressing with 70 N sinks
    /// millimetres into a light object; 1 kHz keeps that under rapier's allowed error.
    pub contact_frequency_hz: f32,
    /// Rapier's length unit (m): its allowed penetration (0.001 units) and contact prediction
    /// distance (0.002 units) scale with it. 0.1 m for household objects ~10 cm across.
    pub length_unit_m: f32,
    /// The object's contact geometry: VHACD convex parts (default, 64³ voxels) or its triangles.
    pub object_shape: ObjectShape,
    /// Longest closing phase (s) before the trial gives up on the fingers stopping.
    pub max_close_s: f32,
    /// Settling after the fingers stop, still without gravity (s).
    pub settle_s: f32,
    /// Lift height (m) along world +z, over `lift_s` with a (1 − cos) profile.
    pub lift_m: f32,
    pub lift_s: f32,
    /// Hold after the lift (s).
    pub hold_s: f32,
    pub shake: Vec<ShakeStage>,
    /// Gravity along world −z (m/s²), on from the lift on; off while closing (the object floats,
    /// as it rests on nothing in ACRONYM's trials either).
    pub gravity: f32,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            friction: 0.5,
            density_kg_m3: 400.0,
            dt_s: 1.0 / 240.0,
            solver_iterations: 1,
            pgs_iterations: 16,
            contact_frequency_hz: 1000.0,
            length_unit_m: 0.1,
            object_shape: ObjectShape::default(),
            max_close_s: 1.5,
            settle_s: 0.1,
            lift_m: 0.10,
            lift_s: 1.0,
            hold_s: 0.25,
            shake: default_shake(),
            gravity: G,
        }
    }
}

impl SimConfig {
    pub fn validate(&self) -> Result<()> {
        let checks = [
            ("friction", self.friction, 0.0, 10.0),
            ("density", self.density_kg_m3, 1.0, 50_000.0),
            ("dt", self.dt_s, 1e-5, 0.05),
            (
                "solver iterations",
                self.solver_iterations as f32,
                1.0,
                256.0,
            ),
            ("PGS iterations", self.pgs_iterations as f32, 1.0, 256.0),
            ("contact frequency", self.contact_frequency_hz, 1.0, 1e5),
            ("length unit", self.length_unit_m, 1e-3, 10.0),
            ("closing time", self.max_close_s, 0.01, 60.0),
            ("settle time", self.settle_s, 0.0, 60.0),
            ("lift", self.lift_m, 0.0, 2.0),
            ("lift time", self.lift_s, 0.01, 60.0),
            ("hold time", self.hold_s, 0.0, 60.0),
            ("gravity", self.gravity, 0.0, 100.0),
        ];
        for (name, v, lo, hi) in checks {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(CoreError::Input(format!(
                    "simulation {name} must be in [{lo}, {hi}], got {v}"
                )));
            }
        }
        if let ObjectShape::ConvexParts { resolution } = self.object_shape {
            if !(8..=512).contains(&resolution) {
                return Err(CoreError::Input(format!(
                    "VHACD resolution must be in [8, 512], got {resolution}"
                )));
            }
        }
        for s in &self.shake {
            if !(s.axis < 3
                && s.peak_acceleration.is_finite()
                && s.peak_acceleration >= 0.0
                && s.frequency_hz.is_finite()
                && s.frequency_hz > 0.05)
            {
                return Err(CoreError::Input(format!("bad shake stage {s:?}")));
            }
        }
        Ok(())
    }

    /// The stages a trial checks, in order: closed, lifted, then each shake stage.
    pub fn stage_labels(&self) -> Vec<String> {
        let mut v = vec!["closed".to_string(), "lifted".to_string()];
        v.extend(self.shake.iter().map(|s| s.label()));
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shake_amplitude_matches_peak_acceleration() {
        let s = default_shake();
        assert_eq!(s.len(), 12);
        // 1 g at 2 Hz: A/2 = g / (4π)² ≈ 6.2 cm.
        let a = s[6].amplitude() / 2.0;
        assert!((a - 0.0621).abs() < 1e-3, "{a}");
        assert!(SimConfig::default().validate().is_ok());
        let bad = SimConfig {
            friction: -1.0,
            ..SimConfig::default()
        };
        assert!(bad.validate().is_err());
        assert_eq!(SimConfig::default().stage_labels().len(), 14);
    }
}
