//! Reader throughput on an 8 MiB CSV recording held in memory. Baseline measured in the
//! same run: splitting the same bytes into lines (`LineReader`), the floor any reader pays.
//! Run: `cargo bench -p myolab-io --bench read`.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use myolab_io::csv_source::{ColumnMap, CsvSource};
use myolab_io::csvline::LineReader;
use myolab_io::recording::RowSource;
use std::path::Path;

fn data() -> Vec<u8> {
    let mut s = String::from("time_s,length_mm,force_mN,stimulus\n");
    let mut i = 0u64;
    while s.len() < 8 << 20 {
        use std::fmt::Write;
        let _ = writeln!(
            s,
            "{}.{:03},1.{:04},{}.{},{}",
            i / 1000,
            i % 1000,
            6000 + i % 977,
            (i % 1013) / 10,
            (i % 1013) % 10,
            u8::from(i.is_multiple_of(100))
        );
        i += 1;
    }
    s.into_bytes()
}

fn benches(c: &mut Criterion) {
    let bytes = data();
    let mut g = c.benchmark_group("read_8MiB_csv");
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("baseline_lines_only", |b| {
        b.iter(|| {
            let mut r = LineReader::new(bytes.as_slice(), Path::new("b"));
            let mut n = 0usize;
            while r.advance().unwrap() {
                n += r.current().len();
            }
            black_box(n)
        })
    });
    g.bench_function("csv_recording_rows", |b| {
        b.iter(|| {
            let mut s =
                CsvSource::new(bytes.as_slice(), Path::new("b"), &ColumnMap::default()).unwrap();
            let mut row = Vec::new();
            let mut sum = 0.0;
            while s.next_row(&mut row).unwrap() {
                sum += row[2];
            }
            black_box(sum)
        })
    });
    g.finish();
}

criterion_group! {
    name = read_benches;
    config = Criterion::default().sample_size(10).warm_up_time(std::time::Duration::from_secs(1)).measurement_time(std::time::Duration::from_secs(4));
    targets = benches
}
criterion_main!(read_benches);
