//! The reader on logs the writer made and then damaged, and the recovery of their prefix.

use std::sync::mpsc;
use std::time::Duration;

use proptest::prelude::*;

use std::collections::BTreeMap;

use prost::Message;

use super::super::mcap::{LogOptions, LogWriter, BLOCK_TOPIC};
use super::super::read::*;
use super::super::recover::recover_log;
use super::super::schema::{ColumnBlock, CLOSED_LOOP};
use crate::error::Result;

const ROWS: usize = 2400;

/// A fresh temporary path (unique across the test threads).
fn temp(name: &str) -> String {
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!("embcore-read-{}-{k}-{name}.mcap", std::process::id()));
    std::fs::remove_file(&path).ok();
    path.to_string_lossy().into()
}

/// A closed-loop log of `ROWS` rows in 6 flushed chunks, and its columns.
fn write_log(path: &str, time: impl Fn(usize) -> f64) -> Vec<Vec<f64>> {
    let options = LogOptions { rows_per_block: 100, preview_every: 10, flush_period: 0.35, channels: None };
    let mut writer = LogWriter::create(path, "name = 'fuzz'", &BTreeMap::from([("k".into(), "v".into())]), options).unwrap();
    let truth: Vec<Vec<f64>> = (0..CLOSED_LOOP.channels.len())
        .map(|k| (0..ROWS).map(|r| if k == 0 { time(r) } else { (r as f64 * 0.37 + k as f64).sin() * 1e4 }).collect())
        .collect();
    for start in (0..ROWS).step_by(400) {
        let columns: Vec<&[f64]> = truth.iter().map(|c| &c[start..start + 400]).collect();
        writer.append_columns(&columns).unwrap();
    }
    writer.finish().unwrap();
    truth
}

fn sample_log() -> (Vec<u8>, Vec<Vec<f64>>) {
    let path = temp("sample");
    let truth = write_log(&path, |r| r as f64 * 1e-3);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).ok();
    (bytes, truth)
}

/// (offset, opcode, total length) of every top-level record.
fn records(bytes: &[u8]) -> Vec<(usize, u8, usize)> {
    let mut out = Vec::new();
    let mut at = 8;
    while at + 9 <= bytes.len() - 8 {
        let length = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        out.push((at, bytes[at], 9 + length));
        at += 9 + length;
    }
    out
}

fn chunks(bytes: &[u8]) -> Vec<(usize, usize)> {
    records(bytes).into_iter().filter(|r| r.1 == 0x06).map(|(at, _, len)| (at, len)).collect()
}

/// Read `bytes` as a log on another thread; a hang (> 20 s) fails the test.
fn read_bytes(bytes: &[u8], name: &str) -> Result<LogContents> {
    let path = temp(name);
    std::fs::write(&path, bytes).unwrap();
    let (send, receive) = mpsc::channel();
    let reader = path.clone();
    std::thread::spawn(move || send.send(read_log(&reader, None, None, None)).ok());
    let result = receive.recv_timeout(Duration::from_secs(20)).expect("read_log hangs");
    std::fs::remove_file(&path).ok();
    result
}

/// The oracle: an error, or a bitwise prefix of the truth, with a warning if rows are missing.
fn check_prefix(result: &Result<LogContents>, truth: &[Vec<f64>]) -> usize {
    let Ok(read) = result else {
        assert!(result.as_ref().unwrap_err().to_string().starts_with("log file"));
        return 0;
    };
    let n = read.columns[0].1.len();
    for ((_, values), expected) in read.columns.iter().zip(truth) {
        assert_eq!(values.len(), n);
        assert!(values.iter().zip(expected).all(|(a, b)| a.to_bits() == b.to_bits()), "a damaged row was returned");
    }
    assert!(n == ROWS || read.warning.is_some(), "{n} of {ROWS} rows without a warning");
    n
}

#[test]
fn an_intact_log_reads_whole_without_a_warning() {
    let (bytes, truth) = sample_log();
    assert!(chunks(&bytes).len() >= 6);
    let read = read_bytes(&bytes, "intact").unwrap();
    assert_eq!(read.warning, None);
    assert_eq!(check_prefix(&Ok(read.clone()), &truth), ROWS);
    assert_eq!(read.scenario.as_deref(), Some("name = 'fuzz'"));
    assert_eq!(read.metadata["k"], "v");
}

#[test]
fn a_raised_uncompressed_size_neither_hangs_nor_yields_the_chunk() {
    let (bytes, truth) = sample_log();
    for (k, (at, _)) in chunks(&bytes).into_iter().enumerate() {
        for delta in [1i64, -1, 1 << 40] {
            let mut damaged = bytes.clone();
            let field = at + 9 + 16;
            let size = u64::from_le_bytes(damaged[field..field + 8].try_into().unwrap()) as i64 + delta;
            damaged[field..field + 8].copy_from_slice(&(size as u64).to_le_bytes());
            let read = read_bytes(&damaged, "size");
            check_prefix(&read, &truth);
            let warning = read.unwrap().warning.unwrap();
            assert!(warning.contains(&format!("byte {at}")) && warning.contains("declare"), "chunk {k}: {warning}");
        }
    }
}

#[test]
fn a_chunk_failing_its_crc_gives_no_rows() {
    let (bytes, truth) = sample_log();
    let (at, len) = chunks(&bytes)[3];
    let mut damaged = bytes.clone();
    damaged[at + len - 40] ^= 0x10;
    let read = read_bytes(&damaged, "crc").unwrap();
    let n = check_prefix(&Ok(read.clone()), &truth);
    let intact = read_bytes(&bytes[..at], "before").unwrap();
    assert_eq!(n, intact.columns[0].1.len());
    assert!(read.warning.unwrap().contains(&format!("is damaged at byte {at} (a record of opcode 0x06)")));
}

#[test]
fn foreign_bytes_after_the_magic_are_damage_not_a_panic() {
    let mut bytes = b"\x89MCAP0\r\n".to_vec();
    bytes.extend([0xff; 1000]);
    let read = read_bytes(&bytes, "ff").unwrap();
    assert!(read.columns[0].1.is_empty() && read.warning.unwrap().contains("ends inside a record"));
    let read = read_bytes(&bytes[..8], "magic").unwrap();
    assert!(read.warning.unwrap().contains("ends without its summary"));
}

#[test]
fn a_log_cut_at_a_chunk_end_warns() {
    let (bytes, truth) = sample_log();
    for (at, len) in chunks(&bytes) {
        let read = read_bytes(&bytes[..at + len], "cut");
        check_prefix(&read, &truth);
        assert!(read.unwrap().warning.unwrap().contains("ends without its summary"));
    }
    let data_end = records(&bytes).into_iter().find(|r| r.1 == 0x0F).unwrap();
    let read = read_bytes(&bytes[..data_end.0 + data_end.2], "summary").unwrap();
    assert_eq!(read.columns[0].1.len(), ROWS);
    assert!(read.warning.unwrap().contains("ends in its summary section"));
}

#[test]
fn non_finite_or_decreasing_time_ends_the_prefix() {
    for (name, bad) in [("nan", f64::NAN), ("inf", f64::INFINITY), ("back", -1.0)] {
        let path = temp(name);
        let truth = write_log(&path, |r| if r == 1234 { bad } else { r as f64 * 1e-3 });
        let read = read_log(&path, None, None, None).unwrap();
        std::fs::remove_file(&path).ok();
        assert_eq!(check_prefix(&Ok(read.clone()), &truth), 1200, "{name}");
        let warning = read.warning.unwrap();
        assert!(warning.contains("time NaN at row 1234") || warning.contains("time inf at row 1234") || warning.contains("time -1 at row 1234") && warning.contains("1200 rows, t ≤ 1.199 s"), "{warning}");
    }
}

#[test]
fn a_missing_block_ends_the_prefix() {
    let path = temp("gap");
    let file = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    let mut writer = super::super::mcap::write_options().create(file).unwrap();
    let schema = writer.add_schema("embcore.ColumnBlock", "protobuf", &super::super::schema::descriptor_set(&CLOSED_LOOP)).unwrap();
    let channel = writer.add_channel(schema, BLOCK_TOPIC, "protobuf", &BTreeMap::new()).unwrap();
    for (sequence, first_row) in [0u64, 2, 5].into_iter().enumerate() {
        let time = super::super::schema::Column { name: "time".into(), values: vec![first_row as f64, first_row as f64 + 1.0] };
        let block = ColumnBlock { first_row, columns: vec![time] };
        let header = ::mcap::records::MessageHeader { channel_id: channel, sequence: sequence as u32, log_time: 0, publish_time: 0 };
        writer.write_to_known_channel(&header, &block.encode_to_vec()).unwrap();
    }
    writer.finish().unwrap();
    drop(writer);
    let read = read_log(&path, None, None, None).unwrap();
    std::fs::remove_file(&path).ok();
    assert_eq!(read.columns, [("time".to_string(), vec![0.0, 1.0, 2.0, 3.0])]);
    let warning = read.warning.unwrap();
    assert!(warning.contains("has block 2 starting at row 5, expected 4 (a block is missing)"), "{warning}");
}

#[test]
fn recover_rewrites_the_intact_prefix_as_a_complete_log() {
    let (bytes, truth) = sample_log();
    let (at, len) = chunks(&bytes)[4];
    let src = temp("killed");
    std::fs::write(&src, &bytes[..at + len]).unwrap();
    let broken = read_log(&src, None, None, None).unwrap();
    assert!(broken.warning.is_some());
    let dst = temp("recovered");
    let recovered = recover_log(&src, &dst).unwrap();
    assert!(recovered.problem.unwrap().contains("ends without its summary"));
    let fixed = read_log(&dst, None, None, None).unwrap();
    assert_eq!(fixed.warning, None);
    assert_eq!(recovered.rows as usize, broken.columns[0].1.len());
    assert!(check_prefix(&Ok(broken.clone()), &truth) < ROWS);
    let bits = |c: &[(String, Vec<f64>)]| c.iter().map(|(n, v)| (n.clone(), v.iter().map(|x| x.to_bits()).collect())).collect::<Vec<(String, Vec<u64>)>>();
    assert_eq!(bits(&fixed.columns), bits(&broken.columns));
    assert_eq!((fixed.scenario, fixed.metadata), (broken.scenario, broken.metadata));
    let again = recover_log(&src, &dst).unwrap_err().to_string();
    assert!(again.contains("exists already"), "{again}");
    std::fs::write(&src, &bytes[..chunks(&bytes)[1].0]).unwrap();
    let empty = temp("empty");
    let nothing = recover_log(&src, &empty).unwrap_err().to_string();
    assert!(nothing.contains("ends without its summary") && nothing.contains("no intact rows to recover"), "{nothing}");
    assert!(!std::path::Path::new(&empty).exists());
    assert!(mcap::MessageStream::new(&std::fs::read(&dst).unwrap()).unwrap().all(|m| m.is_ok()));
    std::fs::remove_file(&src).ok();
    std::fs::remove_file(&dst).ok();
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Set(usize, u8),
    Ones(usize, usize),
    Cut(usize),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0u8..8).prop_map(|(at, bit)| Mutation::Flip(at, bit)),
        (any::<usize>(), any::<u8>()).prop_map(|(at, v)| Mutation::Set(at, v)),
        (any::<usize>(), 1usize..64).prop_map(|(at, n)| Mutation::Ones(at, n)),
        any::<usize>().prop_map(Mutation::Cut),
        (any::<usize>(), proptest::collection::vec(any::<u8>(), 1..16)).prop_map(|(at, b)| Mutation::Insert(at, b)),
        (any::<usize>(), 1usize..32).prop_map(|(at, n)| Mutation::Delete(at, n)),
    ]
}

fn apply(bytes: &mut Vec<u8>, mutation: &Mutation) {
    let len = bytes.len();
    match mutation {
        Mutation::Flip(at, bit) => bytes[at % len] ^= 1 << bit,
        Mutation::Set(at, v) => bytes[at % len] = *v,
        Mutation::Ones(at, n) => bytes[at % len..(at % len + n).min(len)].fill(0xff),
        Mutation::Cut(at) => bytes.truncate(at % len),
        Mutation::Insert(at, b) => {
            bytes.splice(at % len..at % len, b.iter().copied());
        }
        Mutation::Delete(at, n) => {
            bytes.drain(at % len..(at % len + n).min(len));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn mutated_logs_give_an_intact_prefix_or_an_error(mutations in proptest::collection::vec(mutation(), 1..4)) {
        thread_local! { static SAMPLE: (Vec<u8>, Vec<Vec<f64>>) = sample_log(); }
        let (mut bytes, truth) = SAMPLE.with(|s| s.clone());
        for m in &mutations {
            apply(&mut bytes, m);
            if bytes.is_empty() {
                return Ok(());
            }
        }
        let read = read_bytes(&bytes, "mutated");
        check_prefix(&read, &truth);
    }
}

