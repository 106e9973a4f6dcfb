//! Data-set files: a folder of safetensors shards plus `manifest.json`.
//!
//! Each `shard-NNNNN.safetensors` holds, for `n` pairs (graspable = 1, never the thesis' 0):
//!
//! | tensor | dtype | shape | meaning |
//! |---|---|---|---|
//! | `points` | F32 | `[n, 2, 1024, 6]` | x y z (m) and unit outward normal per point, pair frame |
//! | `graspable` | U8 | `[n]` | 1 = graspable |
//! | `kind` | U8 | `[n]` | [`crate::synth::SampleKind`] code (0 positive … 8 multi) |
//! | `violations` | U16 | `[n]` | bit flags of [`crate::Violations`] |
//! | `centres`, `normals` | F32 | `[n, 2, 3]` | true contacts and outward normals |
//! | `geometry` | F32 | `[n, 4]` | separation (m), angle (°), lateral offset (m), outwardness |
//! | `index` | U64 | `[n]` | sample index in the generator's stream |
//!
//! Python: `safetensors.numpy.load_file(path)`. The header's `__metadata__["rcvgrasp"]` is a JSON
//! string with the generator seed and configuration.
mod shard;

pub use shard::{read_dataset, read_shard, write_dataset, Manifest, ShardMeta, SHARD_PAIRS};
