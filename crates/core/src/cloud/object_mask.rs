//! An object mask beside a depth image (`detect --mask`): which pixels show the objects to grasp.
//!
//! Segmentation usually comes with a depth image (GQ-CNN's and Dex-Net's `segmask`, GraspNet's
//! and OCID's label images, an instance segmenter's output), and in clutter it is what tells
//! the objects from the bin and from each other: a bin's walls would otherwise take most
//! contacts, and touching objects would be one Euclidean cluster. The mask labels points by
//! projecting them back into the image through the camera, so it holds for every point the
//! preprocessing makes (voxel centroids, the cloud after `--extrinsic`). Pixels that are 0 are
//! background: what lies there stays an obstacle and observed free space, but takes no contact
//! and is not completed. Each other value is one object (a binary 0/255 mask is one label, which
//! Euclidean clustering then splits).
use std::path::Path;

use crate::camera::{transform, Extrinsics, Intrinsics};
use crate::cloud::io::decode_png;
use crate::error::{CoreError, Result};
use crate::geometry::P3;

/// A label per pixel of the depth image it belongs to, with that image's camera.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectMask {
    pub width: usize,
    pub height: usize,
    /// Row-major labels: 0 = background.
    pub labels: Vec<u16>,
    pub intrinsics: Intrinsics,
    /// The cloud's frame → the camera's (the inverse of the depth image's `--extrinsic`).
    pub to_camera: Extrinsics,
}

impl ObjectMask {
    /// The label of the pixel `p` (in the cloud's frame) projects to; 0 outside the image or
    /// behind the camera.
    pub fn label_at(&self, p: P3) -> u16 {
        let Some([u, v]) = self.intrinsics.project(transform(&self.to_camera, p)) else {
            return 0;
        };
        let (u, v) = (u.round(), v.round());
        if u < 0.0 || v < 0.0 || u >= self.width as f32 || v >= self.height as f32 {
            return 0;
        }
        self.labels[v as usize * self.width + u as usize]
    }

    /// Pixels with a label other than 0.
    pub fn object_pixels(&self) -> usize {
        self.labels.iter().filter(|&&l| l != 0).count()
    }

    /// Reads a mask PNG (8- or 16-bit greyscale) for a depth image of `size` (width, height)
    /// seen through `intrinsics`, whose cloud was moved by `extrinsic` (sensor → target), if any.
    /// Errors name the file: not a greyscale PNG, another size than the depth image, no object
    /// pixel.
    pub fn load(
        path: &Path,
        size: (usize, usize),
        intrinsics: Intrinsics,
        extrinsic: Option<Extrinsics>,
    ) -> Result<Self> {
        let (width, height, labels) = read_label_png(path)?;
        if (width, height) != size {
            return Err(CoreError::file(
                path,
                format!(
                    "mask is {width} × {height} pixels but the depth image is {} × {}: it must be the depth image's own mask",
                    size.0, size.1
                ),
            ));
        }
        Self::new(width, height, labels, intrinsics, extrinsic)
            .map_err(|e| CoreError::file(path, e))
    }

    /// A mask from row-major `labels` of `width` × `height` pixels (see [`ObjectMask::load`]).
    /// Errors when the labels are not one per pixel or none is an object.
    pub fn new(
        width: usize,
        height: usize,
        labels: Vec<u16>,
        intrinsics: Intrinsics,
        extrinsic: Option<Extrinsics>,
    ) -> std::result::Result<Self, String> {
        if width.checked_mul(height) != Some(labels.len()) {
            return Err(format!(
                "mask has {} labels for {width} × {height} pixels",
                labels.len()
            ));
        }
        intrinsics.validate()?;
        let mask = ObjectMask {
            width,
            height,
            labels,
            intrinsics,
            to_camera: extrinsic.map_or_else(Extrinsics::identity, |e| e.inverse()),
        };
        if mask.object_pixels() == 0 {
            return Err("mask has no object pixel (every value is 0)".into());
        }
        Ok(mask)
    }
}

fn read_label_png(path: &Path) -> Result<(usize, usize, Vec<u16>)> {
    let (info, buf) = decode_png(path, "mask PNG", "cannot read mask")?;
    let bytes = match (info.color_type, info.bit_depth) {
        (png::ColorType::Grayscale, png::BitDepth::Eight) => 1,
        (png::ColorType::Grayscale, png::BitDepth::Sixteen) => 2,
        (c, b) => {
            return Err(CoreError::file(
                path,
                format!("mask PNG must be 8- or 16-bit greyscale (0 = background, another value per object), got {c:?} {b:?}"),
            ))
        }
    };
    let (w, h) = (info.width as usize, info.height as usize);
    let mut labels = Vec::with_capacity(w * h);
    for v in 0..h {
        let row = &buf[v * info.line_size..v * info.line_size + bytes * w];
        match bytes {
            1 => labels.extend(row.iter().map(|&b| b as u16)),
            _ => labels.extend(
                row.chunks_exact(2)
                    .map(|b| u16::from_be_bytes([b[0], b[1]])),
            ),
        }
    }
    Ok((w, h, labels))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cloud::io::tests::{assert_err, tmp};

    fn write_png(
        path: &Path,
        w: u32,
        h: u32,
        colour: png::ColorType,
        depth: png::BitDepth,
        data: &[u8],
    ) {
        let f = std::fs::File::create(path).unwrap();
        let mut e = png::Encoder::new(std::io::BufWriter::new(f), w, h);
        e.set_color(colour);
        e.set_depth(depth);
        e.write_header().unwrap().write_image_data(data).unwrap();
    }

    /// An 8-bit greyscale PNG: the usual mask.
    fn grey8(path: &Path, w: u32, h: u32, data: &[u8]) {
        write_png(
            path,
            w,
            h,
            png::ColorType::Grayscale,
            png::BitDepth::Eight,
            data,
        );
    }

    #[test]
    fn labels_points_through_the_camera_and_its_extrinsic() {
        let d = tmp();
        let path = d.path().join("mask.png");
        // 4 × 2 pixels; pixel (2, 1) is object 7.
        let mut data = vec![0u8; 8];
        data[4 + 2] = 7;
        grey8(&path, 4, 2, &data);
        let k = Intrinsics::new(10.0, 10.0, 1.5, 0.5);
        let seen = k.backproject(2.0, 1.0, 0.8);
        let m = ObjectMask::load(&path, (4, 2), k, None).unwrap();
        assert_eq!(m.object_pixels(), 1);
        assert_eq!(m.label_at(seen), 7);
        assert_eq!(m.label_at(k.backproject(1.0, 1.0, 0.8)), 0);
        assert_eq!(
            m.label_at(k.backproject(9.0, 1.0, 0.8)),
            0,
            "outside the image"
        );
        assert_eq!(m.label_at([0.0, 0.0, -1.0]), 0, "behind the camera");
        // The cloud moved 1 m along x by the extrinsic: the moved point has the label.
        let shift = Extrinsics::translation(1.0, 0.0, 0.0);
        let moved = ObjectMask::load(&path, (4, 2), k, Some(shift)).unwrap();
        assert_eq!(moved.label_at([seen[0] + 1.0, seen[1], seen[2]]), 7);
        assert_eq!(moved.label_at(seen), 0);
    }

    #[test]
    fn sixteen_bit_labels_are_read() {
        let d = tmp();
        let path = d.path().join("labels.png");
        write_png(
            &path,
            2,
            1,
            png::ColorType::Grayscale,
            png::BitDepth::Sixteen,
            &[0, 0, 1, 44],
        );
        let m = ObjectMask::load(&path, (2, 1), Intrinsics::new(1.0, 1.0, 0.0, 0.0), None).unwrap();
        assert_eq!(m.labels, vec![0, 300]);
    }

    #[test]
    fn bad_masks_are_refused_naming_the_file() {
        let d = tmp();
        let k = Intrinsics::new(1.0, 1.0, 0.0, 0.0);
        let rgb = d.path().join("rgb.png");
        write_png(
            &rgb,
            1,
            1,
            png::ColorType::Rgb,
            png::BitDepth::Eight,
            &[1, 2, 3],
        );
        assert_err(
            ObjectMask::load(&rgb, (1, 1), k, None),
            &["rgb.png", "8- or 16-bit greyscale"],
        );
        let small = d.path().join("small.png");
        grey8(&small, 2, 1, &[0, 255]);
        assert_err(
            ObjectMask::load(&small, (4, 2), k, None),
            &[
                "small.png",
                "mask is 2 × 1 pixels but the depth image is 4 × 2",
            ],
        );
        let empty = d.path().join("empty.png");
        grey8(&empty, 2, 1, &[0, 0]);
        assert_err(
            ObjectMask::load(&empty, (2, 1), k, None),
            &["empty.png", "no object pixel"],
        );
        let junk = d.path().join("junk.png");
        std::fs::write(&junk, b"not a png").unwrap();
        assert_err(
            ObjectMask::load(&junk, (2, 1), k, None),
            &["junk.png", "bad mask PNG"],
        );
        assert_err(
            ObjectMask::load(&d.path().join("missing.png"), (2, 1), k, None),
            &["missing.png", "cannot read mask"],
        );
    }
}
