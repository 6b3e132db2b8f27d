//! The table file format (version 1): the versioned, checksummed bytes of a [`Table`], written
//! atomically and read with every failure named.
//!
//! All integers and floats are little-endian:
//!
//! | offset | size | content |
//! |---|---|---|
//! | 0 | 8 | magic `\x89EMBTBL\n` |
//! | 8 | 4 | u32 format version (1) |
//! | 12 | 4 | u32 header length H (bytes from offset 16 to the payload) |
//! | 16 | 1 | u8 layout kind: 0 thesis (Fcl_r, Fcl, ω, Tm), 1 force error (Fcl_r, Fcl − Fcl_r, ω, Tm) |
//! | 17 | 1 | u8 storage: 0 f64, 1 f32, 2 scaled i16 |
//! | 18 | 2 | u16 reserved (0) |
//! | 20 | 16 | 4 × u32 axis lengths n0..n3 |
//! | 36 | 8 | u64 value count (= n0·n1·n2·n3) |
//! | 44 | 8 | f64 value scale (i16 storage; 1 otherwise) |
//! | 52 | 8 | u64 parameter hash (the caller's) |
//! | 60 | 8 | i64 creation time [s since 1970] |
//! | 68 | … | creator: u32 length + UTF-8 |
//! | … | … | knots: n0 + n1 + n2 + n3 f64 |
//! | … | … | settings: u32 count, then per entry key (u32 length + UTF-8), u8 tag (0 f64, 1 text), f64 or (u32 length + UTF-8) |
//! | 16 + H | 4 | u32 CRC-32 (IEEE) of bytes 0 .. 16 + H (the header checksum) |
//! | 20 + H | count × 8/4/2 | values, row-major (last axis fastest) |
//! | end − 4 | 4 | u32 CRC-32 (IEEE) of every byte before it |
//!
//! Reading checks, in order: magic ("not an embcore table file"), version ("unknown format
//! version"), the header's size ("truncated"), the header checksum ("corrupt header"), the
//! header's contents, the file size against the header ("truncated" / "unexpected bytes"), the
//! file checksum ("corrupt values") and finally the caller's expected parameter hash
//! ("mismatched parameters"). Each failure is an [`EmbError::TableFile`] (or
//! [`EmbError::TableMismatch`]) naming the file and the problem; nothing panics. The header
//! checksum makes a size read from the header trustworthy, so truncation is told apart from
//! corruption.

use std::collections::BTreeMap;

use super::{Axis, LayoutKind, Setting, Storage, Table, TableInfo, TableLayout, Values, INPUTS};
use crate::error::{EmbError, Result};

/// File magic bytes (PNG-style: a high byte and a newline catch text-mode transfers).
pub const MAGIC: [u8; 8] = *b"\x89EMBTBL\n";
/// The file format version this code writes and reads.
pub const FORMAT_VERSION: u32 = 1;
const FIXED_HEADER: usize = 16;
const CHECKSUM: usize = 4;

impl Table {
    /// The file's bytes (see the module docs for the layout).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut header = Vec::new();
        header.push(self.layout.kind().code());
        header.push(self.storage().code());
        header.extend_from_slice(&0u16.to_le_bytes());
        for axis in self.layout.axes() {
            header.extend_from_slice(&(axis.len() as u32).to_le_bytes());
        }
        header.extend_from_slice(&(self.values.len() as u64).to_le_bytes());
        header.extend_from_slice(&self.values.scale().to_le_bytes());
        header.extend_from_slice(&self.info.parameter_hash.to_le_bytes());
        header.extend_from_slice(&self.info.created_unix_s.to_le_bytes());
        put_str(&mut header, &self.info.creator);
        for axis in self.layout.axes() {
            for k in axis.knots() {
                header.extend_from_slice(&k.to_le_bytes());
            }
        }
        header.extend_from_slice(&(self.info.settings.len() as u32).to_le_bytes());
        for (key, value) in &self.info.settings {
            put_str(&mut header, key);
            match value {
                Setting::Number(x) => {
                    header.push(0);
                    header.extend_from_slice(&x.to_le_bytes());
                }
                Setting::Text(s) => {
                    header.push(1);
                    put_str(&mut header, s);
                }
            }
        }
        let mut out = Vec::with_capacity(FIXED_HEADER + header.len() + self.nbytes() + 2 * CHECKSUM);
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        let header_crc = crc32fast::hash(&out);
        out.extend_from_slice(&header_crc.to_le_bytes());
        match &self.values {
            Values::F64(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Values::F32(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Values::I16 { data, .. } => data.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        }
        let crc = crc32fast::hash(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Write the table to `path` (through a temporary file renamed into place, so a reader never
    /// sees a half-written table).
    pub fn save(&self, path: &str) -> Result<()> {
        let error = |e: std::io::Error| EmbError::TableFile { path: path.into(), reason: format!("cannot write: {e}") };
        let temporary = format!("{path}.partial");
        std::fs::write(&temporary, self.to_bytes()).map_err(error)?;
        std::fs::rename(&temporary, path).map_err(|e| {
            std::fs::remove_file(&temporary).ok();
            error(e)
        })
    }

    /// Read a table file; with `expected_hash`, a table built for another parameter hash is an
    /// [`EmbError::TableMismatch`].
    pub fn load(path: &str, expected_hash: Option<u64>) -> Result<Self> {
        let bytes = std::fs::read(path)
            .map_err(|e| EmbError::TableFile { path: path.into(), reason: format!("cannot read: {e}") })?;
        Self::from_bytes(&bytes, path, expected_hash)
    }

    /// Parse a table file's bytes; `path` only names the file in errors.
    pub fn from_bytes(bytes: &[u8], path: &str, expected_hash: Option<u64>) -> Result<Self> {
        let table = parse(bytes).map_err(|reason| EmbError::TableFile { path: path.into(), reason })?;
        if let Some(expected) = expected_hash {
            if expected != table.info.parameter_hash {
                return Err(EmbError::TableMismatch { path: path.into(), expected, found: table.info.parameter_hash });
            }
        }
        Ok(table)
    }
}

fn put_str(out: &mut Vec<u8>, s: &str) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

/// A bounds-checked little-endian reader over the header.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> std::result::Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|e| *e <= self.bytes.len());
        match end {
            Some(end) => {
                let out = &self.bytes[self.at..end];
                self.at = end;
                Ok(out)
            }
            None => Err(format!("corrupt header: {what} runs past the header's end")),
        }
    }

    fn array<const N: usize>(&mut self, what: &str) -> std::result::Result<[u8; N], String> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N, what)?);
        Ok(out)
    }

    fn u8(&mut self, what: &str) -> std::result::Result<u8, String> {
        Ok(self.array::<1>(what)?[0])
    }

    fn u32(&mut self, what: &str) -> std::result::Result<u32, String> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }

    fn u64(&mut self, what: &str) -> std::result::Result<u64, String> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }

    fn f64(&mut self, what: &str) -> std::result::Result<f64, String> {
        Ok(f64::from_le_bytes(self.array(what)?))
    }

    fn string(&mut self, what: &str) -> std::result::Result<String, String> {
        let n = self.u32(what)? as usize;
        let raw = self.take(n, what)?;
        String::from_utf8(raw.to_vec()).map_err(|_| format!("corrupt header: {what} is not UTF-8"))
    }
}

fn le_u32(bytes: &[u8], at: usize) -> u32 {
    let mut b = [0u8; 4];
    b.copy_from_slice(&bytes[at..at + 4]);
    u32::from_le_bytes(b)
}

fn parse(bytes: &[u8]) -> std::result::Result<Table, String> {
    let n = bytes.len();
    if n < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        if n < MAGIC.len() && MAGIC.starts_with(bytes) {
            return Err(format!("truncated: {n} bytes, not even the 8 magic bytes"));
        }
        return Err("not an embcore table file (bad magic bytes)".into());
    }
    if n < FIXED_HEADER {
        return Err(format!("truncated: {n} bytes, the fixed header alone is {FIXED_HEADER}"));
    }
    let version = le_u32(bytes, 8);
    if version != FORMAT_VERSION {
        return Err(format!(
            "unknown format version {version} (this embcore reads version {FORMAT_VERSION}; rebuild the table)"
        ));
    }
    let header_end = FIXED_HEADER + le_u32(bytes, 12) as usize;
    let payload_at = header_end + CHECKSUM;
    if n < payload_at {
        return Err(format!("truncated: the header needs {payload_at} bytes, the file has {n}"));
    }
    let (stored, computed) = (le_u32(bytes, header_end), crc32fast::hash(&bytes[..header_end]));
    if stored != computed {
        return Err(format!("corrupt header: checksum mismatch (stored {stored:#010x}, computed {computed:#010x})"));
    }
    // The header is what the writer wrote: parse it in full.
    let mut reader = Reader { bytes: &bytes[FIXED_HEADER..header_end], at: 0 };
    let kind_code = reader.u8("layout kind")?;
    let kind = LayoutKind::from_code(kind_code).ok_or_else(|| format!("corrupt header: unknown layout kind {kind_code}"))?;
    let storage_code = reader.u8("storage")?;
    let storage = Storage::from_code(storage_code).ok_or_else(|| format!("corrupt header: unknown storage code {storage_code}"))?;
    reader.take(2, "reserved bytes")?;
    let mut shape = [0usize; INPUTS];
    for (i, s) in shape.iter_mut().enumerate() {
        *s = reader.u32(&format!("length of axis {i}"))? as usize;
    }
    let count = reader.u64("value count")?;
    let scale = reader.f64("value scale")?;
    let parameter_hash = reader.u64("parameter hash")?;
    let created_unix_s = reader.u64("creation time")? as i64;
    let creator = reader.string("creator")?;
    let mut axes = Vec::with_capacity(INPUTS);
    for (i, len) in shape.iter().enumerate() {
        let raw = reader.take(len.checked_mul(8).ok_or("corrupt header: axis too long")?, &format!("knots of axis {i}"))?;
        let knots = raw.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect();
        axes.push(Axis::new(knots).map_err(|e| format!("corrupt header: axis {i} ({}): {e}", kind.axis_names()[i]))?);
    }
    let mut settings = BTreeMap::new();
    let entries = reader.u32("settings count")?;
    for _ in 0..entries {
        let key = reader.string("setting name")?;
        let value = match reader.u8("setting tag")? {
            0 => Setting::Number(reader.f64("setting value")?),
            1 => Setting::Text(reader.string("setting value")?),
            tag => return Err(format!("corrupt header: setting {key:?} has unknown tag {tag}")),
        };
        settings.insert(key, value);
    }
    if reader.at != reader.bytes.len() {
        return Err(format!("corrupt header: {} unread header bytes", reader.bytes.len() - reader.at));
    }
    let axes: [Axis; INPUTS] = axes.try_into().map_err(|_| "corrupt header: not 4 axes".to_string())?;
    let layout = TableLayout::new(kind, axes).map_err(|e| format!("corrupt header: {e}"))?;
    if layout.points() as u64 != count {
        return Err(format!("corrupt header: {count} values for a grid of {} points", layout.points()));
    }
    let expected = payload_at + layout.points() * storage.size() + CHECKSUM;
    if n < expected {
        return Err(format!("truncated: expected {expected} bytes, the file has {n}"));
    }
    if n > expected {
        return Err(format!("{} unexpected bytes after the end of the table (expected {expected} bytes)", n - expected));
    }
    let (stored, computed) = (le_u32(bytes, n - CHECKSUM), crc32fast::hash(&bytes[..n - CHECKSUM]));
    if stored != computed {
        return Err(format!("corrupt values: checksum mismatch (stored {stored:#010x}, computed {computed:#010x})"));
    }
    let payload = &bytes[payload_at..n - CHECKSUM];
    let values = match storage {
        Storage::F64 => Values::F64(payload.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))).collect()),
        Storage::F32 => Values::F32(payload.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap_or([0; 4]))).collect()),
        Storage::I16 => {
            if !(scale.is_finite() && scale > 0.0) {
                return Err(format!("corrupt header: i16 value scale {scale} must be finite and > 0"));
            }
            let data = payload.chunks_exact(2).map(|c| i16::from_le_bytes([c[0], c[1]])).collect();
            Values::I16 { data, scale }
        }
    };
    if let Some(i) = (0..values.len()).find(|i| !values.get(*i).is_finite()) {
        return Err(format!("corrupt values: value {i} is not finite"));
    }
    let info = TableInfo { parameter_hash, settings, created_unix_s, creator };
    Ok(Table { layout, values, info })
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::{info, law, small_layout};
    use super::*;

    #[test]
    fn save_and_load_are_bit_exact() {
        let dir = std::env::temp_dir();
        for storage in [Storage::F64, Storage::F32, Storage::I16] {
            let table = Table::build(small_layout(LayoutKind::ForceError), info(), law, 100, |_, _| ()).unwrap().with_storage(storage);
            let path = dir.join(format!("embcore-table-{}-{}.embt", std::process::id(), storage.name()));
            let path = path.to_str().unwrap();
            table.save(path).unwrap();
            let back = Table::load(path, Some(info().parameter_hash)).unwrap();
            assert_eq!(back, table);
            assert_eq!(back.to_bytes(), table.to_bytes());
            std::fs::remove_file(path).ok();
        }
    }

    #[test]
    fn damaged_files_name_the_problem() {
        let table = Table::build(small_layout(LayoutKind::Thesis), info(), law, 100, |_, _| ()).unwrap().with_storage(Storage::F32);
        let bytes = table.to_bytes();
        let err = |b: &[u8], hash: Option<u64>| Table::from_bytes(b, "t.embt", hash).unwrap_err().to_string();
        assert!(err(b"hello, not a table", None).contains("bad magic"));
        assert!(err(&bytes[..5], None).contains("truncated"));
        assert!(err(&bytes[..12], None).contains("truncated"));
        for cut in [20, 60, 200, bytes.len() / 2, bytes.len() - 1] {
            assert!(err(&bytes[..cut], None).contains("truncated"), "cut {cut}: {}", err(&bytes[..cut], None));
        }
        let mut v2 = bytes.clone();
        v2[8] = 2;
        assert!(err(&v2, None).contains("unknown format version 2"));
        let mut flipped = bytes.clone();
        let at = bytes.len() - 40;
        flipped[at] ^= 0x10;
        assert!(err(&flipped, None).contains("corrupt values: checksum mismatch"));
        let mut header = bytes.clone();
        header[17] = 9; // storage code
        assert!(err(&header, None).contains("corrupt header: checksum mismatch"));
        let mut longer = bytes.clone();
        longer.extend_from_slice(b"junk");
        assert!(err(&longer, None).contains("unexpected bytes"));
        let mismatch = err(&bytes, Some(1));
        assert!(mismatch.contains("mismatched parameters") && mismatch.contains("0xdeadbeef01234567"), "{mismatch}");
        assert!(Table::load("/nonexistent/t.embt", None).unwrap_err().to_string().contains("cannot read"));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]
        #[test]
        fn mangled_files_error_and_never_panic(cut in 0usize..4000, flips in proptest::collection::vec((0usize..4000, 1u8..=255), 0..4)) {
            let layout = TableLayout::new(LayoutKind::ForceError, [
                Axis::uniform(0.0, 30e3, 3).unwrap(),
                Axis::dense_near_zero(-1e3, 1e3, 7, 10.0).unwrap(),
                Axis::uniform(-330.0, 330.0, 3).unwrap(),
                Axis::uniform(-3.0, 3.0, 5).unwrap(),
            ]).unwrap();
            let bytes = Table::build(layout, info(), law, 50, |_, _| ()).unwrap().to_bytes();
            let mut mangled = bytes[..cut.min(bytes.len())].to_vec();
            for (at, mask) in &flips {
                if let Some(b) = mangled.get_mut(*at) { *b ^= mask; }
            }
            let result = Table::from_bytes(&mangled, "p.embt", None);
            if mangled != bytes {
                proptest::prop_assert!(result.is_err());
            } else {
                proptest::prop_assert!(result.is_ok());
            }
        }
    }
}
