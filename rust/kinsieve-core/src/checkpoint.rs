//! The checkpoint container: one byte layout for every saved state (automaton, continuum
//! solver), so that a file is recognised, versioned and checked the same way whatever it holds.
//!
//! Layout (all integers little-endian):
//!
//! | bytes        | content                                                     |
//! |--------------|-------------------------------------------------------------|
//! | 8            | magic `KINSIEVE`                                            |
//! | 4            | format version ([`FORMAT_VERSION`])                         |
//! | 4 + n        | kind: length, then UTF-8 (`"automaton"`, `"continuum"`, …)  |
//! | 8 + n        | spec: length, then UTF-8 JSON written by the front end       |
//! | 8 + n        | state: length, then the kind's own encoding ([`StateWriter`]) |
//! | 4            | CRC-32 (IEEE) of every byte before it                        |
//!
//! The spec is opaque to the core: it is whatever the front end needs to rebuild the object
//! (for Python, the `RunSpec` as JSON). The state is written and read field by field with
//! [`StateWriter`] and [`StateReader`], whose reads are bounds-checked, so a truncated or
//! corrupted file is an [`Error::Checkpoint`], never a panic.

use rayon::prelude::*;

use crate::error::{Error, Result};

/// The eight bytes every checkpoint starts with.
pub const MAGIC: &[u8; 8] = b"KINSIEVE";
/// Version of the layout and of every kind's state encoding. A file of another version is
/// refused: states are exact, so there is no lossy upgrade path. (Version 2: the watched
/// gates' heights, species and share, the start's seed, and the continuum grid are part of
/// the state, stored once.)
pub const FORMAT_VERSION: u32 = 2;

/// What to reduce when a checkpoint being read does not fit in memory: nothing about the
/// file is wrong, the memory is short.
pub const LOAD_REDUCE: &str = "the memory in use, or load it where more is free";

/// Bytes of the checksum that ends every checkpoint.
const CRC_BYTES: usize = 4;

/// The parts of a checkpoint, borrowing its state from the bytes it was read from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Checkpoint<'a> {
    /// What the state is the state of (`"automaton"`, `"continuum"`).
    pub kind: String,
    /// The front end's description of the object (UTF-8 JSON).
    pub spec: String,
    /// The kind's state encoding.
    pub state: &'a [u8],
}

/// Something that writes a kind's state encoding; written twice, once to learn its size and
/// once into a buffer of exactly that size, so that a save holds the state and one copy of
/// its bytes and nothing more.
pub trait State {
    /// Write the state's fields to `out`.
    fn write(&self, out: &mut StateWriter<'_>);
}

/// A state already encoded.
impl State for &[u8] {
    fn write(&self, out: &mut StateWriter<'_>) {
        out.put_raw(self);
    }
}

/// The size in bytes of the checkpoint of `kind` holding `spec` and `state`.
pub fn encoded_len(kind: &str, spec: &str, state: &dyn State) -> usize {
    let mut counter = StateWriter::counting();
    write_body(&mut counter, kind, spec, state);
    counter.written() + CRC_BYTES
}

/// Write the checkpoint of `kind` holding `spec` and `state` into `buf`, which must be
/// [`encoded_len`] bytes long.
pub fn write_into(buf: &mut [u8], kind: &str, spec: &str, state: &dyn State) {
    let body_len = buf.len() - CRC_BYTES;
    let (body, crc) = buf.split_at_mut(body_len);
    let mut out = StateWriter::into_slice(body);
    write_body(&mut out, kind, spec, state);
    assert_eq!(out.written(), body_len, "the state wrote what it counted");
    crc.copy_from_slice(&crc32fast::hash(body).to_le_bytes());
}

/// The checkpoint of `kind` holding `spec` and `state` as a new vector, allocated fallibly
/// (too large: [`Error::TooLarge`] naming `reduce`, the parameter behind the state's size).
pub fn to_vec(kind: &str, spec: &str, state: &dyn State, reduce: &'static str) -> Result<Vec<u8>> {
    let len = encoded_len(kind, spec, state);
    let mut bytes = crate::memory::zeroed_vec::<u8>("the checkpoint", reduce, len)?;
    write_into(&mut bytes, kind, spec, state);
    Ok(bytes)
}

fn write_body(out: &mut StateWriter<'_>, kind: &str, spec: &str, state: &dyn State) {
    out.put_raw(MAGIC);
    out.put_u32(FORMAT_VERSION);
    out.put_u32(kind.len() as u32);
    out.put_raw(kind.as_bytes());
    out.put_bytes(spec.as_bytes());
    let mut counter = StateWriter::counting();
    state.write(&mut counter);
    out.put_u64(counter.written() as u64);
    state.write(out);
}

impl<'a> Checkpoint<'a> {
    /// The checkpoint as bytes, checksum included; [`Error::TooLarge`] when they do not fit.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        to_vec(&self.kind, &self.spec, &self.state, "the state")
    }

    /// Read a checkpoint of kind `expected`, refusing a foreign, truncated, corrupted or
    /// incompatible one with a message that says which.
    pub fn from_bytes(bytes: &'a [u8], expected: &str) -> Result<Checkpoint<'a>> {
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            return Err(bad(
                "this is not a kinsieve checkpoint (no KINSIEVE header)",
            ));
        }
        let Some(body_len) = bytes.len().checked_sub(CRC_BYTES) else {
            return Err(bad("the file is truncated"));
        };
        let mut header = StateReader::new(&bytes[MAGIC.len()..body_len.max(MAGIC.len())]);
        let version = header.u32().map_err(|_| bad("the file is truncated"))?;
        if version != FORMAT_VERSION {
            return Err(bad(format!(
                "the file has format version {version}; this kinsieve reads version \
                 {FORMAT_VERSION} only (load it with the kinsieve that wrote it)"
            )));
        }
        let (body, stored) = bytes.split_at(body_len);
        let stored = u32::from_le_bytes(stored.try_into().expect("four checksum bytes"));
        if crc32fast::hash(body) != stored {
            return Err(bad(
                "the checksum does not match: the file is truncated or corrupted",
            ));
        }
        let mut reader = StateReader::new(&body[MAGIC.len() + 4..]);
        let kind_len = reader.u32()? as usize;
        let kind = utf8(reader.raw(kind_len)?, "kind")?;
        if kind != expected {
            return Err(bad(format!(
                "the file holds a {kind} state, not a {expected} state"
            )));
        }
        let spec = utf8(reader.bytes()?, "spec")?;
        let state = reader.bytes()?;
        reader.finish()?;
        Ok(Checkpoint { kind, spec, state })
    }
}

fn utf8(bytes: &[u8], part: &str) -> Result<String> {
    let text = std::str::from_utf8(bytes).map_err(|_| bad(format!("the {part} is not UTF-8")))?;
    let mut owned =
        crate::memory::empty_vec::<u8>("loading the checkpoint", LOAD_REDUCE, text.len())?;
    owned.extend_from_slice(text.as_bytes());
    Ok(String::from_utf8(owned).expect("checked UTF-8"))
}

/// A checkpoint being read that does not fit in memory, said as such: whatever part ran short
/// ("the lattice", "the continuum state"), the file is not to be made smaller.
pub fn loading(error: Error) -> Error {
    match error {
        Error::TooLarge {
            bytes, available, ..
        } => Error::TooLarge {
            what: "loading the checkpoint",
            reduce: LOAD_REDUCE,
            bytes,
            available,
        },
        other => other,
    }
}

/// The error every unreadable checkpoint gives.
pub fn bad(reason: impl Into<String>) -> Error {
    Error::Checkpoint {
        reason: reason.into(),
    }
}

/// Where a [`StateWriter`] puts its bytes.
#[derive(Debug)]
enum Sink<'a> {
    /// Nowhere: only the count is kept (the first of the two passes).
    Count,
    /// Into a buffer of the final size.
    Slice(&'a mut [u8]),
}

/// Writes a state field by field, little-endian, into a buffer of exactly the state's size
/// (or only counts the bytes, to learn that size).
#[derive(Debug)]
pub struct StateWriter<'a> {
    sink: Sink<'a>,
    written: usize,
}

/// Words of a run below which [`StateWriter::put_word_rows`] writes on the calling thread.
const PARALLEL_WORDS: usize = 1 << 16;

/// Words a writer packs before copying them out at once.
const WORD_BATCH: usize = 512;

impl<'a> StateWriter<'a> {
    /// A writer that only counts.
    pub fn counting() -> StateWriter<'static> {
        StateWriter {
            sink: Sink::Count,
            written: 0,
        }
    }

    /// A writer into `buf`; writing past its end panics (the size was counted first).
    pub fn into_slice(buf: &'a mut [u8]) -> StateWriter<'a> {
        StateWriter {
            sink: Sink::Slice(buf),
            written: 0,
        }
    }

    /// Bytes written (or counted) so far.
    pub fn written(&self) -> usize {
        self.written
    }

    /// True when the writer only counts (so that a caller may skip computing the values).
    pub fn is_counting(&self) -> bool {
        matches!(self.sink, Sink::Count)
    }

    /// Append bytes as they are.
    pub fn put_raw(&mut self, bytes: &[u8]) {
        if let Sink::Slice(buf) = &mut self.sink {
            buf[self.written..self.written + bytes.len()].copy_from_slice(bytes);
        }
        self.written += bytes.len();
    }

    /// Append a `u32`.
    pub fn put_u32(&mut self, value: u32) {
        self.put_raw(&value.to_le_bytes());
    }

    /// Append a `u64`.
    pub fn put_u64(&mut self, value: u64) {
        self.put_raw(&value.to_le_bytes());
    }

    /// Append an `f64`, bit for bit.
    pub fn put_f64(&mut self, value: f64) {
        self.put_u64(value.to_bits());
    }

    /// Append a length-prefixed byte string.
    pub fn put_bytes(&mut self, bytes: &[u8]) {
        self.put_u64(bytes.len() as u64);
        self.put_raw(bytes);
    }

    /// Append a length-prefixed run of `len` `u64` that `words` yields; a counting writer
    /// does not draw them.
    pub fn put_word_run(&mut self, len: usize, words: impl Iterator<Item = u64>) {
        self.put_u64(len as u64);
        if self.is_counting() {
            self.written += 8 * len;
            return;
        }
        let start = self.written;
        let mut batch = [0u8; 8 * WORD_BATCH];
        let mut filled = 0;
        for word in words {
            batch[filled..filled + 8].copy_from_slice(&word.to_le_bytes());
            filled += 8;
            if filled == batch.len() {
                self.put_raw(&batch);
                filled = 0;
            }
        }
        self.put_raw(&batch[..filled]);
        assert_eq!(
            self.written - start,
            8 * len,
            "the run has its stated length"
        );
    }

    /// Append a length-prefixed run of `rows × per_row` `u64`, row `r` being the `per_row`
    /// words `row_words(r)` yields; large runs are written by several threads at once, each
    /// row into its own place. A counting writer draws no words.
    pub fn put_word_rows<I>(
        &mut self,
        rows: usize,
        per_row: usize,
        row_words: impl Fn(usize) -> I + Sync,
    ) where
        I: Iterator<Item = u64>,
    {
        let len = rows * per_row;
        self.put_u64(len as u64);
        if let Sink::Slice(buf) = &mut self.sink {
            let out = &mut buf[self.written..self.written + 8 * len];
            let fill = |(row, bytes): (usize, &mut [u8])| {
                let mut words = 0;
                for (place, word) in bytes.chunks_exact_mut(8).zip(row_words(row)) {
                    place.copy_from_slice(&word.to_le_bytes());
                    words += 1;
                }
                assert_eq!(words, per_row, "row {row} has its stated length");
            };
            let row_bytes = (8 * per_row).max(1);
            if len < PARALLEL_WORDS {
                out.chunks_exact_mut(row_bytes).enumerate().for_each(fill);
            } else {
                out.par_chunks_exact_mut(row_bytes)
                    .enumerate()
                    .for_each(fill);
            }
        }
        self.written += 8 * len;
    }

    /// Append a length-prefixed slice of `u64`.
    pub fn put_u64s(&mut self, values: &[u64]) {
        self.put_word_run(values.len(), values.iter().copied());
    }

    /// Append a length-prefixed slice of `f64`, bit for bit.
    pub fn put_f64s(&mut self, values: &[f64]) {
        self.put_word_run(values.len(), values.iter().map(|v| v.to_bits()));
    }
}

/// Reads what a [`StateWriter`] wrote; every read past the end is an error, not a panic, and
/// every vector it returns is allocated fallibly ([`Error::TooLarge`], never an abort).
#[derive(Debug)]
pub struct StateReader<'a> {
    rest: &'a [u8],
}

impl<'a> StateReader<'a> {
    /// A reader over `bytes`.
    pub fn new(bytes: &'a [u8]) -> StateReader<'a> {
        StateReader { rest: bytes }
    }

    /// The next `n` bytes as they are.
    pub fn raw(&mut self, n: usize) -> Result<&'a [u8]> {
        if n > self.rest.len() {
            return Err(bad("the state ends early"));
        }
        let (head, tail) = self.rest.split_at(n);
        self.rest = tail;
        Ok(head)
    }

    /// The next `u32`.
    pub fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(
            self.raw(4)?.try_into().expect("4 bytes"),
        ))
    }

    /// The next `u64`.
    pub fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(
            self.raw(8)?.try_into().expect("8 bytes"),
        ))
    }

    /// The next `u64` as a `usize`.
    pub fn usize(&mut self) -> Result<usize> {
        usize::try_from(self.u64()?).map_err(|_| bad("a size does not fit this machine"))
    }

    /// The next `f64`.
    pub fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }

    /// The next length-prefixed byte string.
    pub fn bytes(&mut self) -> Result<&'a [u8]> {
        let n = self.usize()?;
        self.raw(n)
    }

    /// The raw little-endian words of the next length-prefixed run of `u64`, present in full.
    pub fn word_run(&mut self) -> Result<&'a [u8]> {
        let n = self.usize()?;
        self.raw(n.checked_mul(8).ok_or_else(|| bad("a length overflows"))?)
    }

    /// The next length-prefixed slice of `u64`, allocated fallibly.
    pub fn u64s(&mut self) -> Result<Vec<u64>> {
        let raw = self.word_run()?;
        let mut out =
            crate::memory::empty_vec("loading the checkpoint", LOAD_REDUCE, raw.len() / 8)?;
        out.extend(words_of(raw));
        Ok(out)
    }

    /// The next length-prefixed slice of `f64`, allocated fallibly.
    pub fn f64s(&mut self) -> Result<Vec<f64>> {
        let raw = self.word_run()?;
        let mut out =
            crate::memory::empty_vec("loading the checkpoint", LOAD_REDUCE, raw.len() / 8)?;
        out.extend(words_of(raw).map(f64::from_bits));
        Ok(out)
    }

    /// True when every byte has been read (for a field written only when it is set).
    pub fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }

    /// Check that nothing is left over (a state of the right kind has no tail).
    pub fn finish(self) -> Result<()> {
        if self.rest.is_empty() {
            Ok(())
        } else {
            Err(bad(format!(
                "{} unexpected bytes after the state",
                self.rest.len()
            )))
        }
    }
}

/// The little-endian `u64` of `raw` (a multiple of 8 bytes long).
pub fn words_of(raw: &[u8]) -> impl Iterator<Item = u64> + '_ {
    raw.chunks_exact(8)
        .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Sample;

    impl State for Sample {
        fn write(&self, out: &mut StateWriter<'_>) {
            out.put_u64(7);
            out.put_f64s(&[0.25, -0.0, f64::MIN_POSITIVE]);
        }
    }

    fn sample_bytes() -> Vec<u8> {
        to_vec("automaton", r#"{"height": 4}"#, &Sample, "the state").unwrap()
    }

    #[test]
    fn round_trips_bit_for_bit() {
        let bytes = sample_bytes();
        assert_eq!(
            bytes.len(),
            encoded_len("automaton", r#"{"height": 4}"#, &Sample)
        );
        let read = Checkpoint::from_bytes(&bytes, "automaton").unwrap();
        assert_eq!(
            (read.kind.as_str(), read.spec.as_str()),
            ("automaton", r#"{"height": 4}"#)
        );
        assert_eq!(read.to_bytes().unwrap(), bytes);
        let mut state = StateReader::new(read.state);
        assert_eq!(state.u64().unwrap(), 7);
        let values = state.f64s().unwrap();
        assert_eq!(values[1].to_bits(), (-0.0f64).to_bits());
        state.finish().unwrap();
    }

    #[test]
    fn every_truncation_is_refused() {
        let bytes = sample_bytes();
        for n in 0..bytes.len() {
            let err = Checkpoint::from_bytes(&bytes[..n], "automaton").unwrap_err();
            assert!(matches!(err, Error::Checkpoint { .. }), "{n}: {err}");
            assert!(err.to_string().starts_with("checkpoint: "), "{n}: {err}");
        }
    }

    #[test]
    fn every_flipped_byte_is_refused() {
        let bytes = sample_bytes();
        for i in 0..bytes.len() {
            let mut corrupted = bytes.clone();
            corrupted[i] ^= 0x10;
            assert!(
                Checkpoint::from_bytes(&corrupted, "automaton").is_err(),
                "{i}"
            );
        }
    }

    #[test]
    fn foreign_kinds_and_versions_are_named() {
        let bytes = sample_bytes();
        let err = Checkpoint::from_bytes(&bytes, "continuum").unwrap_err();
        assert!(err.to_string().contains("automaton state"), "{err}");
        let mut newer = bytes[..bytes.len() - 4].to_vec();
        newer[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
        let crc = crc32fast::hash(&newer);
        newer.extend_from_slice(&crc.to_le_bytes());
        let err = Checkpoint::from_bytes(&newer, "automaton").unwrap_err();
        assert!(err.to_string().contains("format version 3"), "{err}");
        let mut older = bytes[..bytes.len() - 4].to_vec();
        older[8..12].copy_from_slice(&1u32.to_le_bytes());
        let crc = crc32fast::hash(&older);
        older.extend_from_slice(&crc.to_le_bytes());
        let err = Checkpoint::from_bytes(&older, "automaton").unwrap_err();
        assert!(err.to_string().contains("format version 1"), "{err}");
        let err = Checkpoint::from_bytes(b"PK\x03\x04 a zip file", "automaton").unwrap_err();
        assert!(
            err.to_string().contains("not a kinsieve checkpoint"),
            "{err}"
        );
    }

    #[test]
    fn reads_past_the_end_are_errors() {
        let mut reader = StateReader::new(&[1, 2, 3]);
        assert!(reader.u64().is_err());
        let huge = u64::MAX.to_le_bytes();
        assert!(StateReader::new(&huge).u64s().is_err());
    }
}
