//! Generation throughput (pairs/s), one core and all cores: `cargo bench -p rcvgrasp-core`.
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rcvgrasp_core::synth::{Generator, SynthConfig};

fn generation(c: &mut Criterion) {
    let gen = Generator::new(SynthConfig::default(), 1).unwrap();
    let n = 512;
    let mut group = c.benchmark_group("generate");
    group.throughput(Throughput::Elements(n as u64));
    group.sample_size(10);
    for threads in [1, num_threads()] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        group.bench_function(format!("{threads}_threads_{n}_pairs"), |b| {
            b.iter(|| pool.install(|| gen.samples(0, n)))
        });
    }
    group.finish();
}

fn num_threads() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

criterion_group!(benches, generation);
criterion_main!(benches);
