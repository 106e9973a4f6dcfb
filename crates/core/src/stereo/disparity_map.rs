//! A disparity map in plain Rust (OpenCV's fixed point copied out of the `Mat`), so reprojection,
//! error figures and the PNG writer need no OpenCV.

/// SGBM's output: `raw[v * width + u]` is the disparity × 16, `invalid` where none was found.
#[derive(Clone, Debug, PartialEq)]
pub struct DisparityMap {
    pub width: usize,
    pub height: usize,
    pub raw: Vec<i16>,
    /// The raw value of "no disparity" (`(min_disparity − 1) · 16`).
    pub invalid: i16,
}

impl DisparityMap {
    /// Disparity in pixels at `i`, `None` where SGBM found none.
    pub fn at(&self, i: usize) -> Option<f32> {
        let r = self.raw[i];
        (r > self.invalid).then(|| r as f32 / 16.0)
    }

    /// Pixels with a disparity.
    pub fn valid_count(&self) -> usize {
        self.raw.iter().filter(|&&r| r > self.invalid).count()
    }

    /// A 16-bit grey PNG of the disparity × 16 (OpenCV's fixed point; 0 = no disparity), the
    /// format Middlebury-style tools and `cv::imread(…, IMREAD_ANYDEPTH)` read back exactly.
    pub fn png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            enc.set_color(png::ColorType::Grayscale);
            enc.set_depth(png::BitDepth::Sixteen);
            let mut w = enc.write_header().expect("in-memory PNG header");
            let bytes: Vec<u8> = self
                .raw
                .iter()
                .flat_map(|&r| {
                    let v = if r > self.invalid { r.max(0) as u16 } else { 0 };
                    v.to_be_bytes()
                })
                .collect();
            w.write_image_data(&bytes).expect("in-memory PNG data");
        }
        out
    }
}
