//! Logs written and read back bit for bit.

use std::collections::BTreeMap;

use super::super::mcap::*;
use super::super::read::read_log;
use super::super::schema::CHANNELS;
use crate::error::Result;

/// Closed-loop rows: one column per channel of [`CHANNELS`], time first.
fn columns(rows: usize, offset: usize) -> Vec<Vec<f64>> {
    let mut c: Vec<Vec<f64>> = (0..CHANNELS.len())
        .map(|k| (0..rows).map(|r| (offset + r) as f64 * 1e-3 + k as f64 * 1e3 + 1.0 / 3.0).collect())
        .collect();
    c[0] = (0..rows).map(|r| (offset + r) as f64 * 1e-3).collect();
    c
}

fn append(writer: &mut LogWriter, columns: &[Vec<f64>]) -> Result<()> {
    let slices: Vec<&[f64]> = columns.iter().map(Vec::as_slice).collect();
    writer.append_columns(&slices)
}

fn temp(name: &str) -> String {
    let path = std::env::temp_dir().join(format!("embcore-{}-{name}.mcap", std::process::id()));
    std::fs::remove_file(&path).ok();
    path.to_string_lossy().into()
}

#[test]
fn round_trip_is_bitwise() {
    let path = temp("roundtrip");
    let mut writer = LogWriter::create(&path, "duration = 1.0", &BTreeMap::new(), LogOptions::default()).unwrap();
    let mut all = vec![Vec::new(); CHANNELS.len()];
    for chunk in 0..7 {
        let c = columns(333, chunk * 333);
        for (t, s) in all.iter_mut().zip(&c) {
            t.extend_from_slice(s);
        }
        append(&mut writer, &c).unwrap();
    }
    writer.finish().unwrap();
    let read = read_log(&path, None, None, None).unwrap();
    assert!(read.warning.is_none());
    assert_eq!(read.scenario.as_deref(), Some("duration = 1.0"));
    for ((name, values), (expected_name, expected)) in read.columns.iter().zip(CHANNELS.iter().zip(&all)) {
        assert_eq!(name, expected_name);
        assert!(values.iter().zip(expected.iter()).all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(values.len(), expected.len());
    }
    let window = read_log(&path, Some(&["clamp_force".into()]), Some(0.5), Some(1.0)).unwrap();
    assert_eq!(window.columns.len(), 2);
    assert_eq!(window.columns[0].1.len(), 501);
    std::fs::remove_file(&path).ok();
}

#[test]
fn a_channel_subset_is_logged_and_read_back() {
    let path = temp("subset");
    let options = LogOptions::default().with_channels(&["clamp_force".into(), "voltage".into()]).unwrap();
    let mut writer = LogWriter::create(&path, "", &BTreeMap::new(), options).unwrap();
    append(&mut writer, &columns(1200, 0)).unwrap();
    writer.finish().unwrap();
    let read = read_log(&path, None, None, None).unwrap();
    let names: Vec<&str> = read.columns.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["time", "clamp_force", "voltage"]);
    let missing = read_log(&path, Some(&["current".into()]), None, None).unwrap_err();
    assert!(missing.to_string().contains("not in this log"));
    assert!(LogOptions::default().with_channels(&["torque".into()]).is_err());
    std::fs::remove_file(&path).ok();
}

#[test]
fn foreign_and_truncated_files() {
    let path = temp("foreign");
    std::fs::write(&path, b"hello, not mcap").unwrap();
    assert!(read_log(&path, None, None, None).unwrap_err().to_string().contains("not an MCAP file"));
    let path = temp("truncated");
    let mut writer = LogWriter::create(&path, "", &BTreeMap::new(), LogOptions { flush_period: 0.2, ..Default::default() }).unwrap();
    append(&mut writer, &columns(3000, 0)).unwrap();
    writer.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    for cut in [bytes.len() / 3, bytes.len() / 2, bytes.len() - 7] {
        std::fs::write(&path, &bytes[..cut]).unwrap();
        match read_log(&path, None, None, None) {
            Ok(read) => {
                assert!(read.columns[0].1.len() <= 3000);
                assert!(read.warning.is_some() || read.columns[0].1.len() == 3000);
            }
            Err(e) => assert!(e.to_string().contains("log file")),
        }
    }
    std::fs::remove_file(&path).ok();
}


#[test]
fn a_killed_writer_leaves_every_row_before_the_previous_flush() {
    let path = temp("flushed");
    let options = LogOptions { flush_period: 0.2, rows_per_block: 100, ..Default::default() };
    let mut writer = LogWriter::create(&path, "", &BTreeMap::new(), options).unwrap();
    // Chunks of 0.1 s (1 ms rows), one block each: a flush is asked for when a chunk ends 0.2 s
    // or more after the last one, after rows 300 (t = 0.299 s) and 600 (t = 0.599 s); asking for
    // the second waits until the first (the blocks of rows < 300) is on disk, whatever the thread
    // has done since.
    for chunk in 0..6 {
        append(&mut writer, &columns(100, chunk * 100)).unwrap();
    }
    let read = read_log(&path, None, None, None).unwrap();
    assert!(read.warning.is_some());
    assert!(read.columns[0].1.len() >= 300, "{} rows on disk", read.columns[0].1.len());
    writer.finish().unwrap();
    assert_eq!(read_log(&path, None, None, None).unwrap().columns[0].1.len(), 600);
    std::fs::remove_file(&path).ok();
}

#[test]
fn a_dropped_writer_completes_its_log() {
    let path = temp("dropped");
    let mut writer = LogWriter::create(&path, "", &BTreeMap::new(), LogOptions::default()).unwrap();
    append(&mut writer, &columns(1234, 0)).unwrap();
    drop(writer);
    let read = read_log(&path, None, None, None).unwrap();
    assert!(read.warning.is_none());
    assert_eq!(read.columns[0].1.len(), 1234);
    std::fs::remove_file(&path).ok();
}

#[test]
fn an_append_after_finish_is_an_error() {
    let path = temp("after");
    let mut writer = LogWriter::create(&path, "", &BTreeMap::new(), LogOptions::default()).unwrap();
    writer.finish().unwrap();
    assert!(append(&mut writer, &columns(3, 0)).unwrap_err().to_string().contains("append after finish"));
    assert!(writer.finish().is_ok());
    std::fs::remove_file(&path).ok();
}

#[test]
fn blocks_are_encoded_as_prost_encodes_them() {
    use super::super::schema::{encode_block, Column, ColumnBlock};
    use prost::Message;
    let time = [0.0, 1e-3, 2e-3];
    let force = [1.0, f64::NAN, -0.0];
    let mut out = Vec::new();
    for first_row in [0, 1, 1 << 40] {
        for columns in [vec![("time", &time[..]), ("clamp_force", &force[..])], vec![("time", &time[..0])], vec![]] {
            encode_block(first_row, columns.iter().copied(), &mut out);
            let owned = columns.iter().map(|(n, v)| Column { name: (*n).into(), values: v.to_vec() }).collect();
            assert_eq!(out, ColumnBlock { first_row, columns: owned }.encode_to_vec());
        }
    }
}
