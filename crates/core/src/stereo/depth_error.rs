//! Stereo depth against the true depth of the same (left) pixels: how far off, and how much of
//! the surface is reconstructed at all.
use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DepthErrors {
    /// Pixels with a true depth (the ones measured).
    pub pixels: usize,
    /// % of them with a stereo depth.
    pub valid_pct: f64,
    /// Median and 90th percentile of |stereo − true| (mm) over the valid ones.
    pub median_mm: f64,
    pub p90_mm: f64,
}

/// Compares `stereo` (NaN = none) with `truth` (0 = none) on the pixels where `mask` holds and
/// the truth is known; `None` when there is no such pixel.
pub fn depth_errors(stereo: &[f32], truth: &[f32], mask: &[bool]) -> Option<DepthErrors> {
    let mut errs = Vec::new();
    let mut pixels = 0;
    for ((&s, &t), &m) in stereo.iter().zip(truth).zip(mask) {
        if !m || t <= 0.0 {
            continue;
        }
        pixels += 1;
        if s.is_finite() {
            errs.push(((s - t).abs() * 1e3) as f64);
        }
    }
    if pixels == 0 {
        return None;
    }
    errs.sort_by(f64::total_cmp);
    let q = |f: f64| {
        if errs.is_empty() {
            f64::NAN
        } else {
            errs[((errs.len() - 1) as f64 * f).round() as usize]
        }
    };
    Some(DepthErrors {
        pixels,
        valid_pct: 100.0 * errs.len() as f64 / pixels as f64,
        median_mm: q(0.5),
        p90_mm: q(0.9),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_over_valid_masked_pixels() {
        let truth = [1.0, 1.0, 1.0, 1.0, 0.0, 1.0];
        let stereo = [1.001, 1.003, f32::NAN, 0.990, 1.0, 5.0];
        let mask = [true, true, true, true, true, false];
        let e = depth_errors(&stereo, &truth, &mask).unwrap();
        assert_eq!(e.pixels, 4);
        assert!((e.valid_pct - 75.0).abs() < 1e-9);
        assert!((e.median_mm - 3.0).abs() < 1e-3, "{e:?}");
        assert!((e.p90_mm - 10.0).abs() < 1e-3, "{e:?}");
        assert!(depth_errors(&stereo, &truth, &[false; 6]).is_none());
    }
}
