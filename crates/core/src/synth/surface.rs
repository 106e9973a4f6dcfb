//! One synthetic surface patch: a height field over the tangent plane of a contact.
use super::augment::Augmentations;
use crate::geometry::{add, any_perpendicular, cross, normalize, scale, P3};
use crate::patch::{Patch, PatchSpec};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use std::f32::consts::PI;

/// Width of the bending mask's transition, in normalised units.
const BEND_WIDTH: f32 = 0.05;

/// The shape of one patch, in its local frame `(u, v, z)`, `z` along the base outward normal.
#[derive(Clone, Debug, Default)]
pub struct Surface {
    /// Depth-ramp angles `(αx, αy)` in radians.
    pub tilt: (f32, f32),
    /// `(κ1, κ2, axis angle)`: `z −= (κ1 u′² + κ2 v′²)/2`; negative κ is concave.
    pub curvature: Option<(f32, f32, f32)>,
    /// `(A, f)`: `z += A·sin(f·x̂)·cos(f·ŷ)`.
    pub waves: Option<(f32, f32)>,
    /// `(axis angle, τ, Δα in radians)`: fold away beyond `t = τ`.
    pub bend: Option<(f32, f32, f32)>,
    pub noise_sigma: f32,
    /// Rotation of the grid about the normal (radians).
    pub spin: f32,
}

/// Curvature `κ` whose sagitta at `r` is `h` (parabolic approximation, `h = κ r² / 2`).
pub fn curvature_for_sagitta(h: f32, r: f32) -> f32 {
    2.0 * h / (r * r)
}

impl Surface {
    /// A surface with the augmentations drawn from `aug`.
    pub fn augmented(aug: &Augmentations, spec: &PatchSpec, rng: &mut impl Rng) -> Self {
        let mut s = Surface {
            tilt: (
                aug.tilt_deg.sample(rng).to_radians(),
                aug.tilt_deg.sample(rng).to_radians(),
            ),
            spin: rng.gen_range(0.0..2.0 * PI),
            ..Default::default()
        };
        if rng.gen::<f32>() < aug.p_curvature {
            let convex = rng.gen::<f32>() < aug.p_convex;
            let h = if convex {
                aug.convex_sagitta.sample(rng)
            } else {
                -aug.concave_sagitta.sample(rng)
            };
            s.set_curvature(h, spec, rng);
        }
        if rng.gen::<f32>() < aug.p_waves {
            s.waves = Some((
                aug.wave_amplitude.sample(rng),
                aug.wave_frequency.sample(rng),
            ));
        }
        if rng.gen::<f32>() < aug.p_noise {
            s.noise_sigma = aug.noise_sigma.sample(rng);
        }
        if rng.gen::<f32>() < aug.p_bend {
            let tau = aug.bend_tau.sample(rng);
            s.bend = Some((
                rng.gen_range(0.0..2.0 * PI),
                tau,
                aug.bend_delta_deg.sample(rng).to_radians(),
            ));
        }
        s
    }

    /// Curvature with sagitta `h` (m, negative = concave) at `r = side/2`, random anisotropy and axis.
    pub fn set_curvature(&mut self, h: f32, spec: &PatchSpec, rng: &mut impl Rng) {
        let k1 = curvature_for_sagitta(h, spec.side / 2.0);
        self.curvature = Some((k1, k1 * rng.gen::<f32>(), rng.gen_range(0.0..PI)));
    }

    /// The height field with every per-surface trigonometry done once (a patch has 1 024 points).
    /// Waves are separable: `sin(f·x̂)` per column and `cos(f·ŷ)` per row, looked up by grid index.
    fn height_field(&self, spec: &PatchSpec) -> impl Fn(usize, f32, f32, f32, f32) -> f32 {
        let g = spec.grid;
        let wave_x: Vec<f32> = (0..g)
            .map(|c| {
                self.waves
                    .map_or(0.0, |(_, f)| (f * spec.normalised_uv(c).0).sin())
            })
            .collect();
        let wave_y: Vec<f32> = (0..g)
            .map(|r| {
                self.waves
                    .map_or(0.0, |(_, f)| (f * spec.normalised_uv(r * g).1).cos())
            })
            .collect();
        let field = self.field(spec);
        move |k, u, v, xh, yh| field(u, v, xh, yh, wave_x[k % g], wave_y[k / g])
    }

    /// The same height field at any `(u, v)` (m), for surfaces sampled as a cloud.
    pub(super) fn height_at(&self, spec: &PatchSpec) -> impl Fn(f32, f32) -> f32 {
        let half = spec.side / 2.0;
        let f = self.waves.map_or(0.0, |(_, f)| f);
        let field = self.field(spec);
        move |u, v| {
            let (xh, yh) = (u / half, v / half);
            field(u, v, xh, yh, (f * xh).sin(), (f * yh).cos())
        }
    }

    /// The height at `(u, v)`, normalised `(x̂, ŷ)`, given the wave factors `sin(f·x̂)`, `cos(f·ŷ)`.
    fn field(&self, spec: &PatchSpec) -> impl Fn(f32, f32, f32, f32, f32, f32) -> f32 {
        let half = spec.side / 2.0;
        let (tx, ty) = (self.tilt.0.tan(), self.tilt.1.tan());
        let curv = self.curvature.map(|(k1, k2, a)| (k1, k2, a.cos(), a.sin()));
        let waves = self.waves;
        let bend = self
            .bend
            .map(|(a, tau, delta)| (a.cos(), a.sin(), tau, delta.tan() * half * BEND_WIDTH));
        move |u, v, xh, yh, wave_x, wave_y| {
            let mut z = tx * v + ty * u;
            if let Some((k1, k2, c, s)) = curv {
                let (up, vp) = (c * u + s * v, -s * u + c * v);
                z -= 0.5 * (k1 * up * up + k2 * vp * vp);
            }
            if let Some((amp, _)) = waves {
                z += amp * wave_x * wave_y;
            }
            if let Some((c, s, tau, scale)) = bend {
                let x = (xh * c + yh * s - tau) / BEND_WIDTH;
                // Softplus: a smooth hinge; beyond 20 widths it is the identity to f32 precision.
                let softplus = if x > 20.0 {
                    x
                } else if x < -20.0 {
                    0.0
                } else {
                    x.exp().ln_1p()
                };
                z -= scale * softplus;
            }
            z
        }
    }

    /// The grid's tangent axes `(e1, e2)` about the base normal `n` (unit), spun by `spin`.
    pub(super) fn frame(&self, n: P3) -> (P3, P3) {
        let e1 = any_perpendicular(n);
        let e2 = cross(n, e1);
        let (c, s) = (self.spin.cos(), self.spin.sin());
        (
            add(scale(e1, c), scale(e2, s)),
            add(scale(e1, -s), scale(e2, c)),
        )
    }

    /// Grid points around contact `p` with base outward normal `n` (unit), and the true outward
    /// normal at the contact (the tilted plane's normal).
    pub fn build(&self, spec: &PatchSpec, p: P3, n: P3, rng: &mut impl Rng) -> (Patch, P3) {
        let (e1, e2) = self.frame(n);
        let noise = Normal::new(0.0f32, self.noise_sigma.max(0.0)).expect("σ ≥ 0");
        let height = self.height_field(spec);
        let xyz: Vec<P3> = (0..spec.points())
            .map(|k| {
                let (u, v) = spec.uv(k);
                let (xh, yh) = spec.normalised_uv(k);
                let mut z = height(k, u, v, xh, yh);
                if self.noise_sigma > 0.0 {
                    z += noise.sample(rng);
                }
                add(add(p, add(scale(e1, u), scale(e2, v))), scale(n, z))
            })
            .collect();
        let (tx, ty) = (self.tilt.0.tan(), self.tilt.1.tan());
        let true_normal = normalize(add(add(scale(e1, -ty), scale(e2, -tx)), n));
        (Patch::from_grid(&xyz, spec, n), true_normal)
    }

    /// The grid of this surface with an extra height `extra(u, v)` added (the mechanics shapes),
    /// returned twice: noise-free (the true surface the labels are measured on) and with this
    /// surface's depth noise (what the network sees). `build` is left as it was so the thesis
    /// generator's random stream is untouched.
    pub(super) fn build_with(
        &self,
        spec: &PatchSpec,
        p: P3,
        n: P3,
        extra: &dyn Fn(f32, f32) -> f32,
        rng: &mut impl Rng,
    ) -> (Vec<P3>, Vec<P3>) {
        let (e1, e2) = self.frame(n);
        let noise = Normal::new(0.0f32, self.noise_sigma.max(0.0)).expect("σ ≥ 0");
        let height = self.height_field(spec);
        let mut clean = Vec::with_capacity(spec.points());
        let mut noisy = Vec::with_capacity(spec.points());
        for k in 0..spec.points() {
            let (u, v) = spec.uv(k);
            let (xh, yh) = spec.normalised_uv(k);
            let z = height(k, u, v, xh, yh) + extra(u, v);
            let at = |z: f32| add(add(p, add(scale(e1, u), scale(e2, v))), scale(n, z));
            clean.push(at(z));
            noisy.push(if self.noise_sigma > 0.0 {
                at(z + noise.sample(rng))
            } else {
                at(z)
            });
        }
        (clean, noisy)
    }
}
