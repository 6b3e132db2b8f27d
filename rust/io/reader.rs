//! A streaming MCAP record reader that trusts nothing in the file.
//!
//! MCAP framing is simple (magic, then records of opcode u8 + length u64 LE + body), so it is
//! read here rather than by the mcap crate, whose readers hang, panic or over-allocate on some
//! damaged files. Every length is checked against the bytes left in the file and against a hard
//! cap before anything is allocated; bodies are parsed with checked little-endian reads; a chunk
//! is decompressed with an output bound and must have exactly its declared size and CRC-32
//! before any of its records is handed out. Memory is bounded by the largest record (at most the
//! bytes the file holds, and 256 MiB) or decompressed chunk (64 MiB), not by the file; a chunk's
//! records are parsed from its bytes as they are handed out. The reader stops at the first damage or truncation and says what it found
//! ([`McapReader::problem`]); everything handed out before that is intact.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufReader, Read};

use crate::error::{EmbError, Result};

pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// The longest record (and decompressed chunk) the reader accepts [bytes].
pub const MAX_RECORD_BYTES: u64 = 256 << 20;
/// The largest decompressed chunk the reader accepts [bytes]: 16 × the 4 MiB chunks embcore
/// writes, so a small file cannot make it allocate much more.
pub const MAX_CHUNK_BYTES: u64 = 64 << 20;

const OP_FOOTER: u8 = 0x02;
const OP_SCHEMA: u8 = 0x03;
const OP_CHANNEL: u8 = 0x04;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;
const OP_ATTACHMENT: u8 = 0x09;
const OP_METADATA: u8 = 0x0C;
const OP_DATA_END: u8 = 0x0F;
/// The length of a chunk the mcap writer has begun but not finished (it patches it at the end).
const UNFINISHED: u64 = u64::MAX;
/// Opcode + length.
const RECORD_HEADER_BYTES: u64 = 9;

/// A parse result; the error says what is wrong.
type Parse<T> = std::result::Result<T, String>;

/// A record of the data section that a log reader needs (others are skipped).
#[derive(Debug, Clone, PartialEq)]
pub enum Record {
    Schema { id: u16, name: String, encoding: String, data: Vec<u8> },
    Channel { id: u16, schema_id: u16, topic: String, message_encoding: String, metadata: BTreeMap<String, String> },
    Message { channel_id: u16, sequence: u32, log_time: u64, publish_time: u64, data: Vec<u8> },
    Attachment { log_time: u64, create_time: u64, name: String, media_type: String, data: Vec<u8> },
    Metadata { name: String, metadata: BTreeMap<String, String> },
}

/// Reads the data section of an MCAP file record by record (chunks expanded).
pub struct McapReader {
    file: BufReader<File>,
    /// Bytes of the file.
    len: u64,
    /// Offset of the next unread byte.
    pos: u64,
    /// CRC-32 of every byte read before the DataEnd record.
    crc: crc32fast::Hasher,
    /// Records of the last validated chunk not yet handed out.
    /// The last validated chunk's decompressed records, and the offset of the next one to hand
    /// out (parsed on demand, so memory is the chunk's bytes, not one object per record).
    chunk: Vec<u8>,
    chunk_pos: usize,
    /// Whether the data section has ended (DataEnd read, or damage).
    done: bool,
    problem: Option<String>,
}

fn log_error(path: &str, reason: impl std::fmt::Display) -> EmbError {
    EmbError::Log { path: path.into(), reason: reason.to_string() }
}

impl McapReader {
    /// Open `path` and check its magic bytes (nothing else is read yet).
    pub fn open(path: &str) -> Result<Self> {
        let file = File::open(path).map_err(|e| log_error(path, e))?;
        let metadata = file.metadata().map_err(|e| log_error(path, e))?;
        if metadata.is_dir() {
            return Err(log_error(path, "is a directory, not a log file"));
        }
        let len = metadata.len();
        let mut file = BufReader::with_capacity(1 << 16, file);
        let mut magic = [0u8; 8];
        if len < MAGIC.len() as u64 || file.read_exact(&mut magic).is_err() || &magic != MAGIC {
            return Err(log_error(path, "not an MCAP file (bad magic bytes)"));
        }
        let mut crc = crc32fast::Hasher::new();
        crc.update(&magic);
        Ok(Self { file, len, pos: 8, crc, chunk: Vec::new(), chunk_pos: 0, done: false, problem: None })
    }

    /// Why reading stopped before a complete file's end, once [`Self::next_record`] returned
    /// `None`: damage, truncation or a missing summary. `None` for a complete, intact file.
    pub fn problem(&self) -> Option<&str> {
        self.problem.as_deref()
    }

    /// The next record of the data section; `None` at its end or at the first damage.
    pub fn next_record(&mut self) -> Option<Record> {
        loop {
            if let Some(record) = self.next_chunk_record() {
                return Some(record);
            }
            if self.done {
                return None;
            }
            match self.step() {
                Ok(Some(record)) => return Some(record),
                Ok(None) => {}
                Err(reason) => {
                    self.problem = Some(reason);
                    self.done = true;
                }
            }
        }
    }

    /// The next record of the validated chunk, if any is left.
    fn next_chunk_record(&mut self) -> Option<Record> {
        while self.chunk_pos < self.chunk.len() {
            let mut c = Cursor::new(&self.chunk[self.chunk_pos..]);
            let record = next_in_chunk(&mut c);
            self.chunk_pos = self.chunk.len() - c.data.len();
            match record {
                Ok(Some(record)) => return Some(record),
                Ok(None) => {}
                // Unreachable: the whole chunk parsed when it was read; stop rather than guess.
                Err(reason) => {
                    (self.problem, self.done, self.chunk_pos) = (Some(reason), true, self.chunk.len());
                    return None;
                }
            }
        }
        None
    }

    /// Read one top-level record: `Some` for a wanted record outside chunks, `None` after a
    /// chunk (its records are pending) or a skipped record.
    fn step(&mut self) -> Parse<Option<Record>> {
        let start = self.pos;
        let before_record = self.crc.clone();
        let left = self.len - self.pos;
        if left == 0 {
            return Err(format!("ends without its summary after byte {start} (a killed run, or a copy cut at a record's end?)"));
        }
        if left < RECORD_HEADER_BYTES {
            return Err(format!("ends inside a record header at byte {start}"));
        }
        let mut head = [0u8; 9];
        self.read_exact(&mut head)?;
        let opcode = head[0];
        let length = u64::from_le_bytes(head[1..].try_into().expect("8 bytes"));
        if opcode == 0 {
            return Err(format!("is damaged at byte {start}: reserved opcode 0x00"));
        }
        if opcode == OP_CHUNK && length == UNFINISHED {
            return Err(format!("ends without its summary, in the unfinished chunk at byte {start} (a killed run?)"));
        }
        if length > self.len - self.pos {
            return Err(format!(
                "ends inside a record at byte {start} (opcode {opcode:#04x} declares {length} bytes, {} left)",
                self.len - self.pos
            ));
        }
        match opcode {
            OP_SCHEMA | OP_CHANNEL | OP_MESSAGE | OP_ATTACHMENT | OP_METADATA | OP_CHUNK | OP_DATA_END => {
                if length > MAX_RECORD_BYTES {
                    return Err(format!("is damaged at byte {start}: a record of {length} bytes (at most {MAX_RECORD_BYTES})"));
                }
                let mut body = vec![0u8; length as usize];
                if opcode == OP_DATA_END {
                    let crc = before_record.finalize();
                    self.read_exact_unhashed(&mut body)?;
                    self.done = true;
                    let declared = Cursor::new(&body).u32().map_err(|e| format!("has a damaged DataEnd record at byte {start}: {e}"))?;
                    if declared != 0 && declared != crc {
                        return Err(format!("is damaged outside its chunks: data section CRC {crc:#010x}, expected {declared:#010x}"));
                    }
                    return self.summary().map(|()| None);
                }
                self.read_exact(&mut body)?;
                let at = |e: String| format!("is damaged at byte {start} (a record of opcode {opcode:#04x}): {e}");
                if opcode == OP_CHUNK {
                    self.chunk = chunk_records(&body).map_err(at)?;
                    self.chunk_pos = 0;
                    return Ok(None);
                }
                parse_record(opcode, &body).map_err(at)
            }
            _ => {
                self.skip(length)?;
                Ok(None)
            }
        }
    }

    /// After DataEnd: the summary records (skipped), the Footer and the closing magic, which
    /// must end the file.
    fn summary(&mut self) -> Parse<()> {
        let missing = |at: u64| format!("ends in its summary section at byte {at} (all chunks intact)");
        loop {
            let start = self.pos;
            if self.len - self.pos < RECORD_HEADER_BYTES {
                return Err(missing(start));
            }
            let mut head = [0u8; 9];
            self.read_exact_unhashed(&mut head)?;
            let length = u64::from_le_bytes(head[1..].try_into().expect("8 bytes"));
            if head[0] == 0 || length > self.len - self.pos {
                return Err(missing(start));
            }
            self.skip_unhashed(length)?;
            if head[0] == OP_FOOTER {
                let mut magic = [0u8; 8];
                if self.len - self.pos != 8 || self.read_exact_unhashed(&mut magic).is_err() || &magic != MAGIC {
                    return Err(format!("is damaged after its footer at byte {} (no closing magic; all chunks intact)", self.pos));
                }
                return Ok(());
            }
        }
    }

    fn read_exact(&mut self, buf: &mut [u8]) -> Parse<()> {
        self.read_exact_unhashed(buf)?;
        self.crc.update(buf);
        Ok(())
    }

    fn read_exact_unhashed(&mut self, buf: &mut [u8]) -> Parse<()> {
        self.file.read_exact(buf).map_err(|e| format!("is unreadable at byte {}: {e}", self.pos))?;
        self.pos += buf.len() as u64;
        Ok(())
    }

    fn skip(&mut self, length: u64) -> Parse<()> {
        let mut sink = HashSink(&mut self.crc);
        let copied = io::copy(&mut (&mut self.file).take(length), &mut sink).map_err(|e| format!("is unreadable at byte {}: {e}", self.pos))?;
        self.pos += copied;
        if copied != length {
            return Err(format!("ends inside a record at byte {}", self.pos));
        }
        Ok(())
    }

    fn skip_unhashed(&mut self, length: u64) -> Parse<()> {
        let copied = io::copy(&mut (&mut self.file).take(length), &mut io::sink()).map_err(|e| format!("is unreadable at byte {}: {e}", self.pos))?;
        self.pos += copied;
        if copied != length {
            return Err(format!("ends inside a record at byte {}", self.pos));
        }
        Ok(())
    }
}

struct HashSink<'a>(&'a mut crc32fast::Hasher);

impl io::Write for HashSink<'_> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0.update(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Checked little-endian reads from a record body.
struct Cursor<'a> {
    data: &'a [u8],
}

impl<'a> Cursor<'a> {
    fn new(data: &'a [u8]) -> Self {
        Self { data }
    }

    fn take(&mut self, n: u64) -> Parse<&'a [u8]> {
        if n > self.data.len() as u64 {
            return Err(format!("a field of {n} bytes runs past the record's end ({} left)", self.data.len()));
        }
        let (head, rest) = self.data.split_at(n as usize);
        self.data = rest;
        Ok(head)
    }

    fn array<const N: usize>(&mut self) -> Parse<[u8; N]> {
        Ok(self.take(N as u64)?.try_into().expect("N bytes"))
    }

    fn u16(&mut self) -> Parse<u16> {
        Ok(u16::from_le_bytes(self.array()?))
    }

    fn u32(&mut self) -> Parse<u32> {
        Ok(u32::from_le_bytes(self.array()?))
    }

    fn u64(&mut self) -> Parse<u64> {
        Ok(u64::from_le_bytes(self.array()?))
    }

    fn string(&mut self) -> Parse<String> {
        let n = self.u32()?;
        let bytes = self.take(n.into())?;
        String::from_utf8(bytes.to_vec()).map_err(|_| "a string is not UTF-8".to_string())
    }

    fn bytes_u32(&mut self) -> Parse<&'a [u8]> {
        let n = self.u32()?;
        self.take(n.into())
    }

    fn bytes_u64(&mut self) -> Parse<&'a [u8]> {
        let n = self.u64()?;
        self.take(n)
    }

    fn map(&mut self) -> Parse<BTreeMap<String, String>> {
        let mut entries = Cursor::new(self.bytes_u32()?);
        let mut map = BTreeMap::new();
        while !entries.data.is_empty() {
            let key = entries.string()?;
            map.insert(key, entries.string()?);
        }
        Ok(map)
    }

    fn rest(&mut self) -> &'a [u8] {
        std::mem::take(&mut self.data)
    }
}

/// A wanted record's body; `None` for records skipped inside a chunk.
fn parse_record(opcode: u8, body: &[u8]) -> Parse<Option<Record>> {
    let mut c = Cursor::new(body);
    Ok(Some(match opcode {
        OP_SCHEMA => Record::Schema { id: c.u16()?, name: c.string()?, encoding: c.string()?, data: c.bytes_u32()?.to_vec() },
        OP_CHANNEL => Record::Channel {
            id: c.u16()?,
            schema_id: c.u16()?,
            topic: c.string()?,
            message_encoding: c.string()?,
            metadata: c.map()?,
        },
        OP_MESSAGE => Record::Message {
            channel_id: c.u16()?,
            sequence: c.u32()?,
            log_time: c.u64()?,
            publish_time: c.u64()?,
            data: c.rest().to_vec(),
        },
        OP_ATTACHMENT => {
            let (log_time, create_time, name, media_type) = (c.u64()?, c.u64()?, c.string()?, c.string()?);
            let data = c.bytes_u64()?.to_vec();
            let fields = body.len() - c.data.len();
            let declared = c.u32()?;
            let crc = crc32fast::hash(&body[..fields]);
            if declared != 0 && declared != crc {
                return Err(format!("attachment {name:?} fails its CRC ({crc:#010x}, expected {declared:#010x})"));
            }
            Record::Attachment { log_time, create_time, name, media_type, data }
        }
        OP_METADATA => Record::Metadata { name: c.string()?, metadata: c.map()? },
        _ => return Ok(None),
    }))
}

/// The decompressed records of a chunk body, all or none: the chunk must decompress to exactly
/// its declared size with its declared CRC-32 and every record in it must parse.
fn chunk_records(body: &[u8]) -> Parse<Vec<u8>> {
    let mut c = Cursor::new(body);
    let (_start, _end, size, declared_crc) = (c.u64()?, c.u64()?, c.u64()?, c.u32()?);
    let compression = c.string()?;
    let compressed = c.bytes_u64()?;
    if size > MAX_CHUNK_BYTES {
        return Err(format!("a chunk declares {size} uncompressed bytes (at most {MAX_CHUNK_BYTES})"));
    }
    let data = match compression.as_str() {
        "" => compressed.to_vec(),
        "zstd" => {
            let decoder = zstd::stream::read::Decoder::with_buffer(compressed).map_err(|e| format!("zstd: {e}"))?;
            let mut out = Vec::with_capacity(size as usize + 1); // one byte more shows an overlong chunk
            decoder.take(size + 1).read_to_end(&mut out).map_err(|e| format!("the chunk does not decompress: {e}"))?;
            out
        }
        other => return Err(format!("unsupported chunk compression {other:?}")),
    };
    if data.len() as u64 != size {
        return Err(format!("the chunk decompresses to {}{} bytes, declared {size}", data.len(), if data.len() as u64 > size { "+" } else { "" }));
    }
    let crc = crc32fast::hash(&data);
    if declared_crc != 0 && crc != declared_crc {
        return Err(format!("the chunk fails its CRC ({crc:#010x}, expected {declared_crc:#010x})"));
    }
    let mut c = Cursor::new(&data);
    while !c.data.is_empty() {
        next_in_chunk(&mut c)?;
    }
    Ok(data)
}

/// The next record of a decompressed chunk (None for one a log reader skips).
fn next_in_chunk(c: &mut Cursor<'_>) -> Parse<Option<Record>> {
    let opcode = c.array::<1>()?[0];
    let body = c.bytes_u64()?;
    match opcode {
        OP_SCHEMA | OP_CHANNEL | OP_MESSAGE => parse_record(opcode, body),
        0 => Err("a record in the chunk has the reserved opcode 0x00".into()),
        _ => Ok(None),
    }
}
