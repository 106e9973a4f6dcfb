//! Sizes of the network, stored in every weights file and validated before any weight is read.
use crate::preprocess::{PAIR_FEATURES, SA1_IN};
use crate::{ModelError, Result};
use rcvgrasp_core::PatchSpec;
use serde::{Deserialize, Serialize};

/// Widest layer a weights file may declare: far above any useful size, low enough that a corrupt
/// header cannot make inference allocate gigabytes.
pub const MAX_LAYER_WIDTH: usize = 4096;

/// Sizes of the siamese PointNet++ (set abstraction ×2, global MLP, pair head).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct NetConfig {
    /// SA1 centres (farthest-point sampled among the patch points) and neighbours per centre.
    pub s1: usize,
    pub k1: usize,
    /// SA2 centres and neighbours (among the SA1 centres).
    pub s2: usize,
    pub k2: usize,
    pub sa1: Vec<usize>,
    pub sa2: Vec<usize>,
    pub global: Vec<usize>,
    pub head: Vec<usize>,
}

impl Default for NetConfig {
    fn default() -> Self {
        Self {
            s1: 64,
            k1: 24,
            s2: 16,
            k2: 8,
            sa1: vec![32, 64],
            sa2: vec![64, 128],
            global: vec![128, 128],
            head: vec![128, 64],
        }
    }
}

fn config_error(m: String) -> ModelError {
    ModelError::Config(m)
}

impl NetConfig {
    /// Width of a patch feature φ.
    pub fn feature_dim(&self) -> usize {
        self.global.last().copied().unwrap_or(0)
    }

    /// Width of SA1's output (the per-centre feature SA2 gathers).
    pub fn sa1_out(&self) -> usize {
        self.sa1.last().copied().unwrap_or(0)
    }

    /// Width of SA2's output.
    pub fn sa2_out(&self) -> usize {
        self.sa2.last().copied().unwrap_or(0)
    }

    /// Every `(name, d_in, d_out)` dense layer of the network, in file order.
    pub fn layers(&self) -> Vec<(String, usize, usize)> {
        let mut out = Vec::new();
        let mut mlp = |prefix: &str, input: usize, widths: &[usize]| {
            let mut d = input;
            for (i, &w) in widths.iter().enumerate() {
                out.push((format!("{prefix}.layers.{i}"), d, w));
                d = w;
            }
        };
        mlp("encoder.sa1", SA1_IN, &self.sa1);
        mlp("encoder.sa2", self.sa1_out() + 3, &self.sa2);
        mlp("encoder.global", self.sa2_out() + 3, &self.global);
        let h0 = self.head.first().copied().unwrap_or(0);
        out.push((
            "head.first".into(),
            2 * self.feature_dim() + PAIR_FEATURES,
            h0,
        ));
        let mut d = h0;
        for (i, &w) in self.head.iter().enumerate().skip(1) {
            out.push((format!("head.rest.layers.{}", i - 1), d, w));
            d = w;
        }
        out.push(("head.out".into(), d, 1));
        out
    }

    /// Refuses sizes the network cannot run with on patches of `spec`: empty layers, zero or
    /// absurd widths, more centres or neighbours than the points they are chosen from.
    pub fn validate(&self, spec: &PatchSpec) -> Result<()> {
        let points = spec.points();
        for (name, widths) in [
            ("sa1", &self.sa1),
            ("sa2", &self.sa2),
            ("global", &self.global),
            ("head", &self.head),
        ] {
            if widths.is_empty() {
                return Err(config_error(format!("layer list `{name}` is empty")));
            }
            if let Some(w) = widths.iter().find(|&&w| w == 0 || w > MAX_LAYER_WIDTH) {
                return Err(config_error(format!(
                    "layer list `{name}` has width {w}; widths must be 1..={MAX_LAYER_WIDTH}"
                )));
            }
        }
        let check = |what: &str, v: usize, lo: usize, hi: usize, of: &str| {
            if v < lo || v > hi {
                Err(config_error(format!(
                    "{what} = {v} must be in {lo}..={hi} ({of})"
                )))
            } else {
                Ok(())
            }
        };
        check(
            "s1",
            self.s1,
            1,
            points,
            "SA1 centres are chosen among the patch points",
        )?;
        check(
            "k1",
            self.k1,
            1,
            points,
            "SA1 neighbours are chosen among the patch points",
        )?;
        check(
            "s2",
            self.s2,
            1,
            self.s1,
            "SA2 centres are chosen among the SA1 centres",
        )?;
        check(
            "k2",
            self.k2,
            1,
            self.s1,
            "SA2 neighbours are chosen among the SA1 centres",
        )?;
        Ok(())
    }
}
