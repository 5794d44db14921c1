//! Bounded memory: a 1 GiB CSV recording is inspected in one pass while a counting global
//! allocator records the peak heap in use. The bound myolab states: one line (at most
//! 1 MiB), per-channel statistics, and at most 10,000 listed stimulus times, independent of
//! the file size. The file is generated on the fly (never written to disk).

use myolab_io::csv_source::{ColumnMap, CsvSource};
use myolab_io::open::{import, inspect};
use std::alloc::{GlobalAlloc, Layout, System};
use std::io::{BufReader, Read};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering::SeqCst};

struct Counting;
static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = CURRENT.fetch_add(l.size(), SeqCst) + l.size();
            PEAK.fetch_max(now, SeqCst);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        CURRENT.fetch_sub(l.size(), SeqCst);
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// `time_s,length_mm,force_mN,stimulus` rows at 1 kHz, a stimulus every 100 rows, until
/// `total` bytes have been produced.
struct Synthetic {
    total: u64,
    produced: u64,
    row: u64,
    pending: Vec<u8>,
    at: usize,
}

impl Read for Synthetic {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.at == self.pending.len() {
            if self.produced >= self.total {
                return Ok(0);
            }
            self.pending.clear();
            self.at = 0;
            use std::io::Write;
            if self.row == 0 {
                writeln!(self.pending, "time_s,length_mm,force_mN,stimulus")?;
            }
            for _ in 0..256 {
                let i = self.row;
                // integer formatting (same values): float formatting would dominate the run
                writeln!(
                    self.pending,
                    "{}.{:03},1.{:04},{}.{},{}",
                    i / 1000,
                    i % 1000,
                    6000 + i % 977,
                    (i % 1013) / 10,
                    (i % 1013) % 10,
                    u8::from(i.is_multiple_of(100))
                )?;
                self.row += 1;
            }
            self.produced += self.pending.len() as u64;
        }
        let n = buf.len().min(self.pending.len() - self.at);
        buf[..n].copy_from_slice(&self.pending[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

#[test]
fn a_gibibyte_is_inspected_in_bounded_memory() {
    let total = 1u64 << 30;
    let src = Synthetic {
        total,
        produced: 0,
        row: 0,
        pending: Vec::new(),
        at: 0,
    };
    let source = CsvSource::new(
        BufReader::with_capacity(1 << 16, src),
        Path::new("synthetic.csv"),
        &ColumnMap::default(),
    )
    .unwrap();
    let base = CURRENT.load(SeqCst);
    PEAK.store(base, SeqCst);
    let report = inspect(Box::new(source)).unwrap();
    let peak = PEAK.load(SeqCst) - base;
    eprintln!(
        "1 GiB: {} samples, {} stimuli, peak heap above baseline {} KiB",
        report.samples,
        report.stimulus_count,
        peak / 1024
    );
    assert!(report.samples > 25_000_000);
    // pulses at rows 0, 100, 200, …; the one at row 0 is high from the first sample and
    // has no rising edge in the record
    assert_eq!(
        report.stimulus_count as u64,
        report.samples.div_ceil(100) - 1
    );
    assert_eq!(report.stimulus_times_s.len(), 10_000);
    assert!(peak < 2 << 20, "peak heap {} bytes", peak);
}

#[test]
fn import_streams_too() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.csv");
    let mut src = Synthetic {
        total: 64 << 20,
        produced: 0,
        row: 0,
        pending: Vec::new(),
        at: 0,
    };
    std::io::copy(&mut src, &mut std::fs::File::create(&input).unwrap()).unwrap();
    let out = dir.path().join("out.csv");
    let base = CURRENT.load(SeqCst);
    PEAK.store(base, SeqCst);
    let r = import(&input, &ColumnMap::default(), &out, false).unwrap();
    let peak = PEAK.load(SeqCst) - base;
    eprintln!(
        "64 MiB import: {} samples, peak heap above baseline {} KiB",
        r.samples,
        peak / 1024
    );
    assert!(r.samples > 1_000_000);
    assert!(peak < 2 << 20, "peak heap {} bytes", peak);
}
