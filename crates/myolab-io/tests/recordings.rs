//! Readers on real data and fixtures, round trips, and the bad-input matrix.

use myolab_io::csv_source::{ColumnMap, CsvSource};
use myolab_io::ddf::DdfSource;
use myolab_io::open::{detect, import, inspect, open, read_recording};
use myolab_io::recording::{Format, ProtocolStep, Role, RowSource};
use myolab_io::sto::StoSource;
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}
fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}
fn herzog() -> PathBuf {
    repo().join("data/herzog-leonard-2002/figure6-7a.csv")
}

#[test]
fn herzog_file_is_read_with_its_trials_and_ragged_tail_reported() {
    let i = inspect(open(&herzog(), &ColumnMap::default()).unwrap()).unwrap();
    assert_eq!(i.format, Format::Csv);
    assert_eq!(i.samples, 1500);
    assert!((i.sample_rate_hz.unwrap() - 100.0).abs() < 1e-9);
    assert!((i.duration_s - 14.99).abs() < 1e-12);
    assert_eq!(i.trials, ["43", "44", "45", "47", "49", "50"]);
    assert_eq!(i.channels.len(), 12);
    let f43 = &i.channels[0];
    assert_eq!(
        (f43.name.as_str(), f43.role, f43.unit.as_str()),
        ("F43 (N)", Role::Force, "N")
    );
    assert!((f43.max - 21.9501).abs() < 1e-12);
    assert_eq!(i.channels[1].role, Role::Length);
    let w = i.warnings.join("\n");
    assert!(
        w.contains("dropped 14072 rows from line 1502") && w.contains("F50 (N), L50 (mm)"),
        "{w}"
    );
    assert!(w.contains("6 trials"), "{w}");
}

#[test]
fn a_trial_or_a_column_map_selects_channels() {
    let map = ColumnMap {
        trial: Some("45".into()),
        ..Default::default()
    };
    let r = read_recording(&herzog(), &map).unwrap();
    assert_eq!(
        r.header
            .channels
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>(),
        ["F45 (N)", "L45 (mm)"]
    );
    assert_eq!(r.time_s.len(), 1500);
    assert_eq!(r.channel(Role::Length).unwrap().1[0], 6.1137);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t45.csv");
    import(&herzog(), &map, &out, false).unwrap();
    let back = read_recording(&out, &ColumnMap::default()).unwrap();
    assert_eq!(back.header.metadata["trial"], "45");
    assert_eq!(back.header.metadata["source"], "figure6-7a.csv");
    let mut map = ColumnMap::default();
    map.columns.insert("time".into(), "Time (s)".into());
    map.columns.insert("force".into(), "F49 (N)".into());
    // a named column's trial selects the columns filled in beside it
    let r = read_recording(&herzog(), &map).unwrap();
    let names: Vec<&str> = r.header.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["F49 (N)", "L49 (mm)"]);
    assert_eq!(r.data[0][0], 0.545);
    let bad = ColumnMap {
        trial: Some("99".into()),
        ..Default::default()
    };
    assert!(read_recording(&herzog(), &bad)
        .unwrap_err()
        .to_string()
        .contains("no trial `99` (trials: 43, 44, 45, 47, 49, 50)"));
}

#[test]
fn ddf_is_converted_to_physical_units_with_stimulus_and_protocol() {
    assert_eq!(detect(&fixture("basic.ddf")).unwrap(), Format::AuroraDdf);
    let r = read_recording(&fixture("basic.ddf"), &ColumnMap::default()).unwrap();
    assert_eq!(r.header.sample_rate_hz, Some(1000.0));
    assert_eq!(r.time_s.len(), 60);
    assert_eq!(r.time_s[7], 0.007);
    let roles: Vec<Role> = r.header.channels.iter().map(|c| c.role).collect();
    assert_eq!(
        roles,
        [
            Role::Length,
            Role::Force,
            Role::LengthCommand,
            Role::ForceCommand,
            Role::Stimulus
        ]
    );
    // (volts + offset) × scale: AI1 at sample 10 is (0.1 + 0.01·10 + 0.02) × 50 mN
    assert!((r.data[1][10] - 0.22 * 50.0).abs() < 1e-12);
    assert!((r.data[0][10] - 1.66).abs() < 1e-12);
    assert_eq!(r.stimulus_times_s, [0.012, 0.022, 0.032]);
    assert_eq!(r.header.metadata["dmc_version"], "5.3");
    assert!(r.header.metadata["comments"].contains("muscle E"));
    match &r.header.protocol[0] {
        ProtocolStep::StimulusTrain {
            start_s,
            offset_s,
            rate_hz,
            pulse_width_ms,
            pulses,
            cycle_hz,
        } => {
            assert_eq!(
                (
                    *start_s,
                    *offset_s,
                    *rate_hz,
                    *pulse_width_ms,
                    *pulses,
                    *cycle_hz
                ),
                (0.01, 0.002, 100.0, 0.2, 3, 0.0)
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(
        matches!(r.header.protocol[1], ProtocolStep::SineWave { frequency_hz, amplitude, cycles, .. } if (frequency_hz, amplitude, cycles) == (28.0, 3.15, 6.0))
    );
    assert!((r.header.protocol[2].start_s() - 0.08).abs() < 1e-12);
    // the protocol as spike times: 3 pulses at 100 Hz from 12 ms, as the Stim column shows
    let from_protocol = myolab_io::recording::protocol_stimulus_times(&r.header.protocol, 1.0)
        .unwrap()
        .times_s;
    assert_eq!(from_protocol.len(), 3);
    for (a, b) in from_protocol.iter().zip(&r.stimulus_times_s) {
        assert!((a - b).abs() < 1e-12);
    }
}

#[test]
fn ddf_variants_crlf_extra_channels_versions() {
    let r = read_recording(&fixture("crlf-extra.ddf"), &ColumnMap::default()).unwrap();
    assert_eq!(r.header.channels.len(), 7);
    let ai3 = r
        .header
        .channels
        .iter()
        .position(|c| c.name == "AI3")
        .unwrap();
    assert!((r.data[ai3][0] - (0.2 - 0.1) * 10.0).abs() < 1e-12);
    let ai2 = r
        .header
        .channels
        .iter()
        .position(|c| c.name == "AI2")
        .unwrap();
    assert_eq!(r.header.channels[ai2].role, Role::Other);
    let r = read_recording(&fixture("no-protocol.ddf"), &ColumnMap::default()).unwrap();
    assert!(r.header.protocol.is_empty() && r.time_s.len() == 30);
    let r = read_recording(&fixture("future-version.ddf"), &ColumnMap::default()).unwrap();
    assert!(r
        .header
        .warnings
        .iter()
        .any(|w| w.contains("`7.1` is untested")));
    let e = read_recording(&fixture("unreadable-version.ddf"), &ColumnMap::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("unreadable-version.ddf")
            && e.contains("unknown .ddf version `9.0` with a layout that cannot be read"),
        "{e}"
    );
}

fn same(a: &myolab_io::recording::Recording, b: &myolab_io::recording::Recording) {
    assert_eq!(a.time_s, b.time_s);
    assert_eq!(a.data.len(), b.data.len());
    for (x, y) in a.data.iter().zip(&b.data) {
        assert_eq!(x, y);
    }
}

#[test]
fn every_format_round_trips_through_csv_and_sto_exactly() {
    let dir = tempfile::tempdir().unwrap();
    for (src, map) in [
        (fixture("basic.ddf"), ColumnMap::default()),
        (fixture("crlf-extra.ddf"), ColumnMap::default()),
        (
            herzog(),
            ColumnMap {
                trial: Some("50".into()),
                ..Default::default()
            },
        ),
    ] {
        let original = read_recording(&src, &map).unwrap();
        let csv = dir.path().join("r.csv");
        let sto = dir.path().join("r.sto");
        import(&src, &map, &csv, false).unwrap();
        import(&src, &map, &sto, false).unwrap();
        let from_csv = read_recording(&csv, &ColumnMap::default()).unwrap();
        let from_sto = read_recording(&sto, &ColumnMap::default()).unwrap();
        same(&original, &from_csv);
        same(&original, &from_sto);
        // and again: the toolkit's own files are a fixed point
        let csv2 = dir.path().join("r2.csv");
        import(&sto, &ColumnMap::default(), &csv2, false).unwrap();
        assert_eq!(
            std::fs::read_to_string(&csv).unwrap(),
            std::fs::read_to_string(&csv2).unwrap()
        );
        // metadata survives the CSV round trip
        for (k, v) in &original.header.metadata {
            assert_eq!(
                from_csv.header.metadata.get(k),
                Some(&v.replace('\n', " / ")),
                "metadata `{k}`"
            );
        }
        let roles: Vec<Role> = from_sto.header.channels.iter().map(|c| c.role).collect();
        assert_eq!(
            roles,
            original
                .header
                .channels
                .iter()
                .map(|c| c.role)
                .collect::<Vec<_>>()
        );
    }
}

#[test]
fn import_of_a_multi_trial_file_needs_a_trial_and_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.csv");
    let e = import(&herzog(), &ColumnMap::default(), &out, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("choose one with --trial"), "{e}");
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

fn csv_err(text: &str) -> String {
    let src = CsvSource::new(text.as_bytes(), Path::new("bad.csv"), &ColumnMap::default());
    match src {
        Err(e) => e.to_string(),
        Ok(mut s) => {
            let mut row = Vec::new();
            loop {
                match s.next_row(&mut row) {
                    Ok(true) => {}
                    Ok(false) => return String::from("no error"),
                    Err(e) => return e.to_string(),
                }
            }
        }
    }
}

#[test]
fn bad_csv_input_names_file_line_column_and_value() {
    let cases = [
        (
            "time_s,force_N\n0,1\n0.1,2,3\n",
            "bad.csv:3: `0.1,2,3`: 3 fields where the header has 2",
        ),
        (
            "time_s,force_N\n0,\"1\n",
            "bad.csv:2: column 2: unterminated quote",
        ),
        (
            "time_s,force_N\n0,abc\n",
            "bad.csv:2: column 2 (`force_N`): not a number: `abc`",
        ),
        (
            "time_s,force_N\n0,NaN\n",
            "bad.csv:2: column 2 (`force_N`): NaN and infinite values are not accepted: `NaN`",
        ),
        (
            "time_s,force_N\n0,inf\n",
            "NaN and infinite values are not accepted: `inf`",
        ),
        (
            "time_s,force_N\n0,\"1,5\"\n",
            "column 2 (`force_N`): decimal comma",
        ),
        ("time_s;force_N\n0;1,5\n", "decimal comma"),
        (
            "time_s,force_N\n0,1,5\n",
            "if this looks like a decimal comma",
        ),
        ("", "bad.csv: the file is empty"),
        (
            "time_s,force_N,force_N\n",
            "duplicate column `force_N` (columns 2 and 3)",
        ),
        (
            "time_s,force_N\n0.2,1\n0.1,1\n",
            "bad.csv:3: time must increase strictly: 0.1 s follows 0.2 s (line 2)",
        ),
        ("time_s,force_N\n0.2,1\n0.2,1\n", "0.2 s follows 0.2 s"),
        (
            "time_s,force (furlong)\n0,1\n",
            "bad.csv:1: column 2 `force (furlong)`: unknown unit `furlong`",
        ),
        (
            "time_s,force_furlong\n0,1\n",
            "column 2 `force_furlong` has no unit",
        ),
        ("time_s,force\n0,1\n", "column 2 `force` has no unit"),
        ("force_N\n1\n", "no time column"),
        (
            "time_s,force_N\n0,1\n,2\n0.2,3\n",
            "bad.csv:4: a timed row follows rows without time (from line 3)",
        ),
        (
            "time_s,force_N\n0,\n",
            "bad.csv:2: column 2 (`force_N`): empty cell where a number is required",
        ),
    ];
    for (text, want) in cases {
        let got = csv_err(text);
        assert!(
            got.contains(want),
            "input {text:?}\n  got  {got}\n  want {want}"
        );
    }
    // a header with no rows
    let i = inspect(Box::new(
        CsvSource::new(
            "time_s,force_N\n".as_bytes(),
            Path::new("bad.csv"),
            &ColumnMap::default(),
        )
        .unwrap(),
    ));
    assert!(i
        .unwrap_err()
        .to_string()
        .contains("bad.csv: the header has no data rows"));
}

#[test]
fn bad_ddf_and_sto_input_is_refused_with_positions() {
    let base = std::fs::read_to_string(fixture("basic.ddf")).unwrap();
    let e = |text: &str| -> String {
        match DdfSource::new(text.as_bytes(), Path::new("x.ddf")) {
            Err(e) => e.to_string(),
            Ok(mut s) => {
                let mut row = Vec::new();
                loop {
                    match s.next_row(&mut row) {
                        Ok(true) => {}
                        Ok(false) => return "no error".into(),
                        Err(e) => return e.to_string(),
                    }
                }
            }
        }
    };
    assert!(e("hello\n").contains("x.ddf:1: not an Aurora DMC data file"));
    assert!(e(&base.replacen("Scale (units/V)", "Scale", 1)).contains("no `Scale (units/V)` row"));
    assert!(e(&base.replacen("\n5\t1.6550", "\n5\t1,6550", 1)).contains("decimal comma"));
    let bad_row = base.replacen("\n3\t1.6530", "\n3\tx", 1);
    assert!(
        e(&bad_row).contains("x.ddf:24: column 2 (`AI0`): not a number: `x`"),
        "{}",
        e(&bad_row)
    );
    let short_row = base.replacen("\n3\t1.6530\t", "\n3\t", 1);
    assert!(
        e(&short_row).contains(
            "x.ddf:24: `3\t0.1300\t1.6500\t0.0000\t0`: 5 fields where the data header has 6"
        ),
        "{}",
        e(&short_row)
    );
    let sto = "name\nnRows=2\nendheader\ntime\tforce_N\n0\t1\n0\t2\n";
    let mut s = StoSource::new(sto.as_bytes(), Path::new("x.sto")).unwrap();
    let mut row = Vec::new();
    s.next_row(&mut row).unwrap();
    assert!(s
        .next_row(&mut row)
        .unwrap_err()
        .to_string()
        .contains("x.sto:6: time must increase strictly"));
    assert!(StoSource::new("a\nb\n".as_bytes(), Path::new("x.sto"))
        .err()
        .unwrap()
        .to_string()
        .contains("no `endheader`"));
    assert!(
        StoSource::new("endheader\nforce\tx\n".as_bytes(), Path::new("x.sto"))
            .err()
            .unwrap()
            .to_string()
            .contains("first column must be `time`")
    );
}

#[test]
fn opensim_columns_without_units_are_kept_and_flagged() {
    let sto = "Thelen\nversion=1\nnRows=2\nnColumns=3\ninDegrees=no\nendheader\ntime\tactivation\ttendon_force\n0\t0.05\t49.9\n0.001\t0.06\t50.1\n";
    let s = StoSource::new(sto.as_bytes(), Path::new("o.sto")).unwrap();
    let h = s.header();
    assert_eq!(h.channels[0].role, Role::Activation);
    assert_eq!(
        (h.channels[1].role, h.channels[1].unit.as_str()),
        (Role::Other, "?")
    );
    assert!(h.warnings[0].contains("tendon_force"));
}

fn drain(mut s: impl RowSource) {
    let mut row = Vec::new();
    while let Ok(true) = s.next_row(&mut row) {}
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn no_reader_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600), kind in 0u8..4) {
        let path = Path::new("fuzz");
        match kind {
            0 => if let Ok(s) = CsvSource::new(bytes.as_slice(), path, &ColumnMap::default()) { drain(s) },
            1 => if let Ok(s) = DdfSource::new(bytes.as_slice(), path) { drain(s) },
            2 => if let Ok(s) = StoSource::new(bytes.as_slice(), path) { drain(s) },
            _ => { let _ = myolab_io::spikes::read_spike_trials(bytes.as_slice(), path); }
        }
    }

    #[test]
    fn no_reader_panics_on_mutated_fixtures(pos in 0usize..2000, byte in any::<u8>(), which in 0usize..3) {
        let name = ["basic.ddf", "crlf-extra.ddf", "no-protocol.ddf"][which];
        let mut bytes = std::fs::read(fixture(name)).unwrap();
        let p = pos % bytes.len();
        bytes[p] = byte;
        if let Ok(s) = DdfSource::new(bytes.as_slice(), Path::new(name)) { drain(s) }
    }
}

#[test]
fn the_protocol_gives_the_length_program_the_lever_ran() {
    let r = read_recording(&fixture("basic.ddf"), &ColumnMap::default()).unwrap();
    // (about 5 mm: the fixture's 3.15 mm amplitude would take 1.65 mm below zero, which
    // is refused)
    let prog = myolab_io::recording::protocol_length_program(&r.header.protocol, 5.0)
        .unwrap()
        .unwrap();
    // Sine Wave 28 Hz, 3.15, 6 cycles, starting 0.03 s (waits 0.01 + 0.02)
    assert_eq!(prog.eval(0.0).0, 5.0);
    let quarter = 0.03 + 0.25 / 28.0;
    assert!((prog.eval(quarter).0 - (5.0 + 3.15)).abs() < 1e-9);
    assert_eq!(prog.eval(1.0), (5.0, 0.0));
    assert!(myolab_io::recording::protocol_length_program(&r.header.protocol, 1.65).is_err());
    let none = read_recording(&fixture("no-protocol.ddf"), &ColumnMap::default()).unwrap();
    assert!(
        myolab_io::recording::protocol_length_program(&none.header.protocol, 1.65)
            .unwrap()
            .is_none()
    );
}

#[test]
fn a_mapped_column_that_is_absent_is_named() {
    let mut map = ColumnMap::default();
    map.columns.insert("force".into(), "F99 (N)".into());
    let e = read_recording(&herzog(), &map).unwrap_err().to_string();
    assert!(
        e.contains("figure6-7a.csv: no column `F99 (N)` (columns: Time (s), F43 (N)"),
        "{e}"
    );
    let mut map = ColumnMap::default();
    map.columns.insert("torque".into(), "F43 (N)".into());
    assert!(read_recording(&herzog(), &map)
        .unwrap_err()
        .to_string()
        .contains("unknown role `torque`"));
}

/// A lab's export as written (Reuvers et al.'s rat files): SI units, an empty unit on the
/// stimulator's output in volts, and a second force channel of another muscle.
fn rat_like(dir: &std::path::Path) -> std::path::PathBuf {
    let mut s = String::from("Time [s],Lmtc [m],STIM [ ],fGM [N],fGL [N]\n");
    for k in 0..40 {
        let t = k as f64 * 5e-4;
        // 7.95 V pulses of 3 samples every 10 samples from sample 10 on
        let v = if k >= 10 && (k - 10) % 10 < 3 {
            7.95
        } else {
            0.0003
        };
        s.push_str(&format!(
            "{t},{},{v},{},0.07\n",
            0.0455 + 1e-6 * k as f64,
            0.1 + 0.01 * k as f64
        ));
    }
    let p = dir.join("ISOM01.csv");
    std::fs::write(&p, s).unwrap();
    p
}

#[test]
fn a_lab_export_opens_as_written_and_one_named_role_leaves_the_rest_to_the_headers() {
    let dir = tempfile::tempdir().unwrap();
    let p = rat_like(dir.path());
    let r = read_recording(&p, &ColumnMap::default()).unwrap();
    let roles: Vec<(Role, &str)> = r
        .header
        .channels
        .iter()
        .map(|c| (c.role, c.unit.as_str()))
        .collect();
    assert_eq!(
        roles,
        [
            (Role::Length, "mm"),
            (Role::Stimulus, "1"),
            (Role::Force, "N"),
            (Role::Force, "N")
        ]
    );
    assert!((r.channel(Role::Length).unwrap().1[0] - 45.5).abs() < 1e-9);
    // pulses read at half the stimulator's range, with their ends
    assert_eq!(r.stimulus_times_s.len(), 3);
    assert!((r.stimulus_times_s[0] - 10.0 * 5e-4).abs() < 1e-12);
    assert!((r.stimulus_ends_s[0] - 13.0 * 5e-4).abs() < 1e-12);
    let mut map = ColumnMap::default();
    map.columns.insert("force".into(), "fGM [N]".into());
    let r = read_recording(&p, &map).unwrap();
    let names: Vec<&str> = r.header.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["fGM [N]", "Lmtc [m]", "STIM [ ]"]);
    assert_eq!(r.stimulus_times_s.len(), 3);
}

#[test]
fn a_noise_only_stimulus_channel_has_no_pulses() {
    use myolab_io::recording::{pulse_threshold, pulses};
    let t: Vec<f64> = (0..100).map(|k| k as f64 * 1e-3).collect();
    let noise: Vec<f64> = (0..100)
        .map(|k| 3e-4 * ((k * 7919) % 13) as f64 / 13.0)
        .collect();
    assert_eq!(pulse_threshold(&noise), 0.5);
    assert!(pulses(&t, &noise).is_empty());
    let ttl: Vec<f64> = (0..100).map(|k| f64::from(k % 20 == 5)).collect();
    let p = pulses(&t, &ttl);
    assert_eq!(p.len(), 5);
    assert_eq!(p[0], (t[5], Some(t[6])));
    // a pulse still high at the end has no end
    let mut open = vec![0.0; 10];
    open[9] = 1.0;
    assert_eq!(pulses(&t[..10], &open), [(t[9], None)]);
}
