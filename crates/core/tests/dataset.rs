//! Shards: deterministic, round-trip exactly, and refuse damaged files by name.
use rcvgrasp_core::dataset::{read_dataset, read_shard, write_dataset};
use rcvgrasp_core::synth::{Generator, SynthConfig};
use std::fs;

fn write(seed: u64, count: usize, dir: &std::path::Path) {
    let g = Generator::new(SynthConfig::default(), seed).unwrap();
    write_dataset(&g, count, dir, |_| {}).unwrap();
}

#[test]
fn same_seed_gives_byte_identical_shards_and_other_seeds_differ() {
    let t = tempfile::tempdir().unwrap();
    let (a, b, c) = (t.path().join("a"), t.path().join("b"), t.path().join("c"));
    write(9, 40, &a);
    write(9, 40, &b);
    write(10, 40, &c);
    let shard = |d: &std::path::Path| fs::read(d.join("shard-00000.safetensors")).unwrap();
    assert_eq!(shard(&a), shard(&b));
    assert_ne!(shard(&a), shard(&c));
}

#[test]
fn shards_round_trip_through_the_reader() {
    let t = tempfile::tempdir().unwrap();
    write(3, 30, t.path());
    let (manifest, samples) = read_dataset(t.path()).unwrap();
    assert_eq!(manifest.count, 30);
    let expected = Generator::new(SynthConfig::default(), 3)
        .unwrap()
        .samples(0, 30);
    assert_eq!(samples, expected);
}

#[test]
fn truncated_and_corrupt_shards_are_refused_by_name() {
    let t = tempfile::tempdir().unwrap();
    write(4, 10, t.path());
    let path = t.path().join("shard-00000.safetensors");
    let bytes = fs::read(&path).unwrap();
    fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let e = read_shard(&path).unwrap_err().to_string();
    assert!(e.contains("shard-00000.safetensors"), "{e}");
    fs::write(&path, b"not a shard at all").unwrap();
    assert!(read_shard(&path).is_err());
    assert!(read_dataset(&t.path().join("missing"))
        .unwrap_err()
        .to_string()
        .contains("manifest.json"));
}

#[test]
fn an_unwritable_output_leaves_no_partial_shard() {
    let t = tempfile::tempdir().unwrap();
    let file = t.path().join("a-file");
    fs::write(&file, b"x").unwrap();
    let g = Generator::new(SynthConfig::default(), 1).unwrap();
    // A folder cannot be created inside a regular file.
    assert!(write_dataset(&g, 10, &file.join("out"), |_| {}).is_err());
    assert!(write_dataset(&g, 0, &t.path().join("zero"), |_| {}).is_err());
    assert!(!t
        .path()
        .join("zero")
        .join("shard-00000.safetensors")
        .exists());
}
