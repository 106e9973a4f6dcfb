//! Disparity error against a ground-truth map, in the Middlebury figures: bad-1, bad-2 (share of
//! known pixels off by more than 1 or 2 px) and mean absolute error.
use super::disparity_map::DisparityMap;
use crate::error::{CoreError, Result};

/// Error figures of one disparity map.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct DisparityErrors {
    /// Pixels with a known ground truth.
    pub known: usize,
    /// Share of known pixels with an estimate (%).
    pub coverage_pct: f64,
    /// % of known pixels with error > 1 px, a pixel without estimate counting as bad.
    pub bad1_pct: f64,
    pub bad2_pct: f64,
    /// The same, over the known pixels with an estimate only.
    pub bad1_valid_pct: f64,
    pub bad2_valid_pct: f64,
    /// Mean |error| (px) over known pixels with an estimate.
    pub mae_px: f64,
}

/// Compares `disp` with `gt` (row-major, same size; `gt[i] == 0` unknown) whose disparity in
/// pixels is `gt[i] / gt_scale`. Errors when the sizes differ or no pixel is known.
pub fn disparity_errors(disp: &DisparityMap, gt: &[u8], gt_scale: f64) -> Result<DisparityErrors> {
    if gt.len() != disp.width * disp.height {
        return Err(CoreError::Input(format!(
            "ground truth has {} pixels, the disparity map {}×{}",
            gt.len(),
            disp.width,
            disp.height
        )));
    }
    let (mut known, mut valid, mut b1, mut b2, mut vb1, mut vb2, mut abs) = (0, 0, 0, 0, 0, 0, 0.0);
    for (i, &g) in gt.iter().enumerate() {
        if g == 0 {
            continue;
        }
        known += 1;
        let Some(d) = disp.at(i) else {
            b1 += 1;
            b2 += 1;
            continue;
        };
        valid += 1;
        let e = (d as f64 - g as f64 / gt_scale).abs();
        abs += e;
        if e > 1.0 {
            b1 += 1;
            vb1 += 1;
        }
        if e > 2.0 {
            b2 += 1;
            vb2 += 1;
        }
    }
    if known == 0 {
        return Err(CoreError::Input("ground truth has no known pixel".into()));
    }
    let pct = |n: usize, of: usize| 100.0 * n as f64 / of.max(1) as f64;
    Ok(DisparityErrors {
        known,
        coverage_pct: pct(valid, known),
        bad1_pct: pct(b1, known),
        bad2_pct: pct(b2, known),
        bad1_valid_pct: pct(vb1, valid),
        bad2_valid_pct: pct(vb2, valid),
        mae_px: abs / valid.max(1) as f64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_count_missing_pixels_as_bad() {
        // GT 10, 10, 10, unknown; estimates 10.5, 12.5, none, 3.
        let disp = DisparityMap {
            width: 4,
            height: 1,
            raw: vec![168, 200, -16, 48],
            invalid: -16,
        };
        let e = disparity_errors(&disp, &[10, 10, 10, 0], 1.0).unwrap();
        assert_eq!(e.known, 3);
        assert!((e.coverage_pct - 200.0 / 3.0).abs() < 1e-9);
        assert!((e.bad1_pct - 200.0 / 3.0).abs() < 1e-9);
        assert!((e.bad2_pct - 200.0 / 3.0).abs() < 1e-9);
        assert!((e.bad1_valid_pct - 50.0).abs() < 1e-9);
        assert!((e.mae_px - 1.5).abs() < 1e-9);
        // GT stored ×2: 10 means 5 px.
        let e = disparity_errors(&disp, &[10, 10, 10, 0], 2.0).unwrap();
        assert!((e.mae_px - (5.5 + 7.5) / 2.0).abs() < 1e-9);
        assert!(disparity_errors(&disp, &[0; 4], 1.0).is_err());
        assert!(disparity_errors(&disp, &[1; 3], 1.0).is_err());
    }
}
