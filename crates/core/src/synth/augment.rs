//! Augmentation ranges and probabilities (METHOD.md §2), each documented where it is declared.
use crate::{CoreError, Result};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// A closed interval `[lo, hi]` to sample uniformly from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Range {
    pub lo: f32,
    pub hi: f32,
}

impl Range {
    pub const fn new(lo: f32, hi: f32) -> Self {
        Self { lo, hi }
    }
    pub fn sample(&self, rng: &mut impl Rng) -> f32 {
        if self.hi > self.lo {
            rng.gen_range(self.lo..=self.hi)
        } else {
            self.lo
        }
    }
    /// The same centre, the half-width times `factor`, never below `floor`.
    pub fn widened(&self, factor: f32, floor: f32) -> Self {
        let (c, h) = (
            (self.lo + self.hi) / 2.0,
            (self.hi - self.lo) / 2.0 * factor,
        );
        Self {
            lo: (c - h).max(floor),
            hi: c + h,
        }
    }
}

/// What is done to each patch of a pair. Lengths in metres, angles in degrees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Augmentations {
    /// Relative tilt: each patch gets a depth ramp `z += tan(αx)·v + tan(αy)·u`, `αx, αy` drawn
    /// from this range (always applied). ±2.5° per axis keeps the pair within θ = 8°; positives
    /// that still leave it are redrawn.
    pub tilt_deg: Range,
    /// Probability of curvature `z −= s(κ1 u′² + κ2 v′²)/2` about a random in-plane axis, with
    /// `κ2 = κ1·U(0, 1)` (cylinder to sphere). Sizes are sagittas at `r = side/2`.
    pub p_curvature: f32,
    /// Probability that a curved patch is convex (bulges outward) rather than concave.
    pub p_convex: f32,
    /// Convex sagitta: 3.5 mm at 10 mm is a radius of curvature ≥ 14 mm.
    pub convex_sagitta: Range,
    /// Concave sagitta: 1 mm at 10 mm is a radius ≥ 50 mm.
    pub concave_sagitta: Range,
    /// Probability of waves `z += A·sin(f·x̂)·cos(f·ŷ)`.
    pub p_waves: f32,
    /// Wave amplitude `A`: surface texture; with `f` ≤ 5 the slope stays ≤ 5.7°.
    pub wave_amplitude: Range,
    /// Wave frequency `f` in radians per normalised unit.
    pub wave_frequency: Range,
    /// Probability of Gaussian noise along the patch normal.
    pub p_noise: f32,
    /// Noise standard deviation σ: up to 1 mm, a depth camera at ~0.7 m after resampling.
    pub noise_sigma: Range,
    /// Probability of local bending: beyond `t = τ` along a random axis the surface folds away
    /// by an extra `Δα` (smooth hinge, mask width 0.05 in normalised units).
    pub p_bend: f32,
    pub bend_tau: Range,
    pub bend_delta_deg: Range,
    /// Rigid rotation of the pair, uniform in SO(3), about the midpoint of the contacts.
    pub rotate: bool,
}

impl Default for Augmentations {
    fn default() -> Self {
        Self {
            tilt_deg: Range::new(-2.5, 2.5),
            p_curvature: 0.5,
            p_convex: 0.7,
            convex_sagitta: Range::new(0.0, 0.0035),
            concave_sagitta: Range::new(0.0, 0.001),
            p_waves: 0.4,
            wave_amplitude: Range::new(0.0, 0.0002),
            wave_frequency: Range::new(2.0, 5.0),
            p_noise: 0.8,
            noise_sigma: Range::new(0.0, 0.001),
            p_bend: 0.5,
            bend_tau: Range::new(0.6, 0.8),
            bend_delta_deg: Range::new(10.0, 50.0),
            rotate: true,
        }
    }
}

impl Augmentations {
    /// Planar, noiseless, untilted patches (rotation kept: it changes no relative geometry).
    pub fn none() -> Self {
        Self {
            tilt_deg: Range::new(0.0, 0.0),
            p_curvature: 0.0,
            p_waves: 0.0,
            p_noise: 0.0,
            p_bend: 0.0,
            ..Self::default()
        }
    }

    /// Every range widened by `factor` about its centre (the robustness set uses 1.25).
    pub fn widened(&self, factor: f32) -> Self {
        let w = |r: Range| r.widened(factor, 0.0);
        Self {
            tilt_deg: self.tilt_deg.widened(factor, f32::NEG_INFINITY),
            convex_sagitta: w(self.convex_sagitta),
            concave_sagitta: w(self.concave_sagitta),
            wave_amplitude: w(self.wave_amplitude),
            wave_frequency: w(self.wave_frequency),
            noise_sigma: w(self.noise_sigma),
            bend_tau: self.bend_tau.widened(factor, f32::NEG_INFINITY),
            bend_delta_deg: w(self.bend_delta_deg),
            ..self.clone()
        }
    }

    pub fn validate(&self) -> Result<()> {
        let probs = [
            self.p_curvature,
            self.p_convex,
            self.p_waves,
            self.p_noise,
            self.p_bend,
        ];
        if probs.iter().any(|p| !(0.0..=1.0).contains(p)) {
            return Err(CoreError::Config(
                "augmentation probabilities must be in [0, 1]".into(),
            ));
        }
        let ranges = [
            self.tilt_deg,
            self.convex_sagitta,
            self.concave_sagitta,
            self.wave_amplitude,
            self.wave_frequency,
            self.noise_sigma,
            self.bend_tau,
            self.bend_delta_deg,
        ];
        if ranges
            .iter()
            .any(|r| !(r.lo.is_finite() && r.hi.is_finite()) || r.lo > r.hi)
        {
            return Err(CoreError::Config(
                "every augmentation range needs finite lo ≤ hi".into(),
            ));
        }
        if self.bend_delta_deg.hi >= 89.0
            || self.tilt_deg.lo.abs().max(self.tilt_deg.hi.abs()) >= 45.0
        {
            return Err(CoreError::Config(
                "tilt must stay below 45° and bending below 89°".into(),
            ));
        }
        Ok(())
    }
}
