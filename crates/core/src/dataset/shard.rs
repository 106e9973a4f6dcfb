//! Writing and reading shards; see the module docs for the format.
use crate::constraints::{PairGeometry, Violations};
use crate::io_util::write_atomic;
use crate::patch::{Patch, PatchPair, CHANNELS};
use crate::synth::{Generator, PairTruth, Sample, SampleKind, SynthConfig};
use crate::{CoreError, Result};
use safetensors::tensor::{Dtype, TensorView};
use safetensors::SafeTensors;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};

/// Pairs per shard (about 200 MB of points).
pub const SHARD_PAIRS: usize = 4096;
const FORMAT_VERSION: u32 = 1;

/// What a shard's header says about how it was made.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardMeta {
    pub format_version: u32,
    pub seed: u64,
    pub start: u64,
    pub count: usize,
    pub config: SynthConfig,
}

/// `manifest.json`: the whole data set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub format_version: u32,
    pub seed: u64,
    pub count: usize,
    pub config: SynthConfig,
    pub shards: Vec<String>,
    /// Kind code → name, for readers without this crate.
    pub kinds: Vec<String>,
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> CoreError {
    CoreError::file(path, e)
}

fn f32_bytes(v: impl IntoIterator<Item = f32>) -> Vec<u8> {
    v.into_iter().flat_map(f32::to_le_bytes).collect()
}

/// Writes `count` samples of `generator` to `dir` as shards, calling `progress(done)` after each
/// chunk. Every file is written to a temporary name and renamed, so an error leaves no partial
/// shard; the manifest is written last.
pub fn write_dataset(
    generator: &Generator,
    count: usize,
    dir: &Path,
    mut progress: impl FnMut(usize),
) -> Result<Manifest> {
    if count == 0 {
        return Err(CoreError::Config("count must be at least 1".into()));
    }
    fs::create_dir_all(dir).map_err(|e| CoreError::io(dir, "cannot create output folder", e))?;
    let mut shards = Vec::new();
    let mut written = Vec::new();
    let result = (|| {
        for (n, start) in (0..count).step_by(SHARD_PAIRS).enumerate() {
            let len = SHARD_PAIRS.min(count - start);
            let mut samples = Vec::with_capacity(len);
            for chunk_start in (start..start + len).step_by(256) {
                let chunk = 256.min(start + len - chunk_start);
                samples.extend(generator.samples(chunk_start as u64, chunk));
                progress(chunk_start + chunk);
            }
            let meta = ShardMeta {
                format_version: FORMAT_VERSION,
                seed: generator.seed(),
                start: start as u64,
                count: len,
                config: generator.config().clone(),
            };
            let name = format!("shard-{n:05}.safetensors");
            let path = dir.join(&name);
            write_atomic(&path, &encode_shard(&samples, &meta)?)?;
            written.push(path);
            shards.push(name);
        }
        let manifest = Manifest {
            format_version: FORMAT_VERSION,
            seed: generator.seed(),
            count,
            config: generator.config().clone(),
            shards: shards.clone(),
            kinds: SampleKind::ALL
                .iter()
                .map(|k| k.name().to_string())
                .collect(),
        };
        let json = serde_json::to_vec_pretty(&manifest).expect("manifest serialises");
        write_atomic(&dir.join("manifest.json"), &json)?;
        Ok(manifest)
    })();
    if result.is_err() {
        for p in written {
            let _ = fs::remove_file(p);
        }
    }
    result
}

/// Serialises samples into one shard's bytes.
pub fn encode_shard(samples: &[Sample], meta: &ShardMeta) -> Result<Vec<u8>> {
    let n = samples.len();
    let pts = samples.first().map_or(0, |s| s.pair.a.points.len());
    let points = f32_bytes(
        samples
            .iter()
            .flat_map(|s| [&s.pair.a, &s.pair.b])
            .flat_map(|p| p.points.iter().flatten().copied()),
    );
    let graspable: Vec<u8> = samples.iter().map(|s| s.truth.graspable as u8).collect();
    let kind: Vec<u8> = samples.iter().map(|s| s.truth.kind.code()).collect();
    let violations: Vec<u8> = samples
        .iter()
        .flat_map(|s| s.truth.violations.0.to_le_bytes())
        .collect();
    let centres = f32_bytes(
        samples
            .iter()
            .flat_map(|s| s.truth.centres.into_iter().flatten()),
    );
    let normals = f32_bytes(
        samples
            .iter()
            .flat_map(|s| s.truth.normals.into_iter().flatten()),
    );
    let geometry = f32_bytes(samples.iter().flat_map(|s| {
        let g = s.truth.geometry;
        [g.separation, g.angle_deg, g.lateral, g.outwardness]
    }));
    let index: Vec<u8> = (0..n as u64)
        .flat_map(|i| (meta.start + i).to_le_bytes())
        .collect();
    let view = |dtype, shape: Vec<usize>, data| {
        TensorView::new(dtype, shape, data).expect("shape matches data")
    };
    let tensors = vec![
        (
            "points",
            view(Dtype::F32, vec![n, 2, pts, CHANNELS], &points),
        ),
        ("graspable", view(Dtype::U8, vec![n], &graspable)),
        ("kind", view(Dtype::U8, vec![n], &kind)),
        ("violations", view(Dtype::U16, vec![n], &violations)),
        ("centres", view(Dtype::F32, vec![n, 2, 3], &centres)),
        ("normals", view(Dtype::F32, vec![n, 2, 3], &normals)),
        ("geometry", view(Dtype::F32, vec![n, 4], &geometry)),
        ("index", view(Dtype::U64, vec![n], &index)),
    ];
    // One metadata key only: a HashMap's order is random, and shards must be byte-identical.
    let info = HashMap::from([(
        "rcvgrasp".to_string(),
        serde_json::to_string(meta).expect("meta serialises"),
    )]);
    safetensors::serialize(tensors, &Some(info))
        .map_err(|e| CoreError::Input(format!("cannot encode shard: {e}")))
}

fn f32s(path: &Path, st: &SafeTensors, name: &str, shape: &[usize]) -> Result<Vec<f32>> {
    let t = tensor(path, st, name, Dtype::F32, shape)?;
    let v: Vec<f32> = t
        .data()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    if v.iter().any(|x| !x.is_finite()) {
        return Err(io_err(
            path,
            format!("tensor `{name}` holds non-finite values"),
        ));
    }
    Ok(v)
}

fn tensor<'a>(
    path: &Path,
    st: &'a SafeTensors,
    name: &str,
    dtype: Dtype,
    shape: &[usize],
) -> Result<TensorView<'a>> {
    let t = st
        .tensor(name)
        .map_err(|_| io_err(path, format!("missing tensor `{name}`")))?;
    if t.dtype() != dtype || t.shape() != shape {
        return Err(io_err(
            path,
            format!(
                "tensor `{name}` is {:?} {:?}, expected {:?} {:?}",
                t.dtype(),
                t.shape(),
                dtype,
                shape
            ),
        ));
    }
    Ok(t)
}

/// Reads one shard back into samples, checking every shape, dtype and value.
pub fn read_shard(path: &Path) -> Result<(ShardMeta, Vec<Sample>)> {
    let bytes = fs::read(path).map_err(|e| CoreError::io(path, "cannot read", e))?;
    let st = SafeTensors::deserialize(&bytes)
        .map_err(|e| io_err(path, format!("not a valid safetensors shard ({e:?})")))?;
    let (_, header) = SafeTensors::read_metadata(&bytes)
        .map_err(|e| io_err(path, format!("bad header ({e:?})")))?;
    let meta: ShardMeta = header
        .metadata()
        .as_ref()
        .and_then(|m| m.get("rcvgrasp"))
        .ok_or_else(|| io_err(path, "no rcvgrasp metadata in the header"))
        .and_then(|s| {
            serde_json::from_str(s).map_err(|e| CoreError::parse(path, "bad rcvgrasp metadata", e))
        })?;
    if meta.format_version != FORMAT_VERSION {
        return Err(io_err(
            path,
            format!(
                "shard format {} (this build reads {FORMAT_VERSION})",
                meta.format_version
            ),
        ));
    }
    let n = meta.count;
    let pts = meta.config.spec.points();
    let points = f32s(path, &st, "points", &[n, 2, pts, CHANNELS])?;
    let graspable = tensor(path, &st, "graspable", Dtype::U8, &[n])?
        .data()
        .to_vec();
    let kind = tensor(path, &st, "kind", Dtype::U8, &[n])?.data().to_vec();
    let violations = tensor(path, &st, "violations", Dtype::U16, &[n])?
        .data()
        .to_vec();
    let centres = f32s(path, &st, "centres", &[n, 2, 3])?;
    let normals = f32s(path, &st, "normals", &[n, 2, 3])?;
    let geometry = f32s(path, &st, "geometry", &[n, 4])?;
    let patch = |i: usize, j: usize| -> Patch {
        let base = (i * 2 + j) * pts * CHANNELS;
        let points = points[base..base + pts * CHANNELS]
            .chunks_exact(CHANNELS)
            .map(|c| c.try_into().expect("chunk of CHANNELS"))
            .collect();
        Patch { points }
    };
    let v3 = |v: &[f32], i: usize, j: usize| -> [f32; 3] {
        let b = (i * 2 + j) * 3;
        [v[b], v[b + 1], v[b + 2]]
    };
    let mut samples = Vec::with_capacity(n);
    for i in 0..n {
        let kind = SampleKind::from_code(kind[i])
            .ok_or_else(|| io_err(path, format!("pair {i}: unknown kind {}", kind[i])))?;
        let g = &geometry[i * 4..i * 4 + 4];
        samples.push(Sample {
            pair: PatchPair {
                a: patch(i, 0),
                b: patch(i, 1),
            },
            truth: PairTruth {
                graspable: graspable[i] == 1,
                kind,
                violations: Violations(u16::from_le_bytes([
                    violations[2 * i],
                    violations[2 * i + 1],
                ])),
                centres: [v3(&centres, i, 0), v3(&centres, i, 1)],
                normals: [v3(&normals, i, 0), v3(&normals, i, 1)],
                geometry: PairGeometry {
                    separation: g[0],
                    angle_deg: g[1],
                    lateral: g[2],
                    outwardness: g[3],
                },
            },
        });
    }
    Ok((meta, samples))
}

/// Reads every shard a folder's manifest lists.
pub fn read_dataset(dir: &Path) -> Result<(Manifest, Vec<Sample>)> {
    let mpath: PathBuf = dir.join("manifest.json");
    let text = fs::read_to_string(&mpath)
        .map_err(|e| CoreError::io(&mpath, "cannot read data-set manifest", e))?;
    let manifest: Manifest = serde_json::from_str(&text)
        .map_err(|e| CoreError::parse(&mpath, "not a valid manifest", e))?;
    let mut all = Vec::with_capacity(manifest.count);
    for name in &manifest.shards {
        let (_, samples) = read_shard(&dir.join(name))?;
        all.extend(samples);
    }
    if all.len() != manifest.count {
        return Err(io_err(
            &mpath,
            format!(
                "manifest says {} pairs, shards hold {}",
                manifest.count,
                all.len()
            ),
        ));
    }
    Ok((manifest, all))
}
