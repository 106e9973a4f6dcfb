//! Limits on every size a user gives, with the reason, so a typo cannot start a run that cannot
//! work or would not finish. Used as clap value parsers: the message names the flag.

/// Parses a whole number in `lo..=hi`, saying why the limit is there.
fn bounded(s: &str, lo: usize, hi: usize, why: &str) -> Result<usize, String> {
    let v: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a whole number ≥ 0"))?;
    if v < lo || v > hi {
        Err(format!("{v} is outside {lo}..={hi}: {why}"))
    } else {
        Ok(v)
    }
}

/// Contact samples per detection.
pub fn samples(s: &str) -> Result<usize, String> {
    bounded(
        s,
        2,
        2_000,
        "a pair needs two contacts, and all-samples pairing scores every ordered pair \
         (2 000 samples are 4 M pairs)",
    )
}

/// Points sampled from a mesh input.
pub fn mesh_samples(s: &str) -> Result<usize, String> {
    bounded(
        s,
        1_000,
        5_000_000,
        "fewer points cannot carry a 20 mm patch on household objects; more only cost memory \
         (the cloud is voxelised to 1 mm anyway)",
    )
}

/// Grasps returned.
pub fn top(s: &str) -> Result<usize, String> {
    bounded(
        s,
        1,
        1_000,
        "at least one grasp; more than a thousand non-overlapping grasps do not exist on one object",
    )
}

/// Synthetic pairs written by `synth`.
pub fn pair_count(s: &str) -> Result<usize, String> {
    bounded(
        s,
        1,
        1_000_000,
        "each pair takes 49 KB on disk (2 × 1 024 points × 6 floats): a million pairs are 49 GB",
    )
}

/// Rendered image width or height in pixels.
pub fn image_side(s: &str) -> Result<usize, String> {
    bounded(
        s,
        16,
        8_192,
        "every pixel is one ray cast: 8 192 × 8 192 is 67 M rays per view",
    )
}

/// Rendered views.
pub fn views(s: &str) -> Result<usize, String> {
    bounded(
        s,
        1,
        64,
        "each view is a full depth image; 64 views already cover an object densely",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_inclusive_and_say_why() {
        assert_eq!(samples("2"), Ok(2));
        assert_eq!(samples("2000"), Ok(2000));
        let e = samples("5000000").unwrap_err();
        assert!(e.contains("2..=2000") && e.contains("pairs"), "{e}");
        assert!(samples("-3").unwrap_err().contains("whole number"));
        assert!(top("0").unwrap_err().contains("1..=1000"));
    }
}
