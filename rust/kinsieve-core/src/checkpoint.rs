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
//! corrupted file is an [`Error::InvalidParameter`] naming `checkpoint`, never a panic.

use crate::error::{Error, Result};

/// The eight bytes every checkpoint starts with.
pub const MAGIC: &[u8; 8] = b"KINSIEVE";
/// Version of the layout and of every kind's state encoding. A file of another version is
/// refused: states are exact, so there is no lossy upgrade path.
pub const FORMAT_VERSION: u32 = 1;

/// The parts of a checkpoint.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Checkpoint {
    /// What the state is the state of (`"automaton"`, `"continuum"`).
    pub kind: String,
    /// The front end's description of the object (UTF-8 JSON).
    pub spec: String,
    /// The kind's state encoding.
    pub state: Vec<u8>,
}

impl Checkpoint {
    /// The checkpoint as bytes, checksum included.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = StateWriter::default();
        out.put_raw(MAGIC);
        out.put_u32(FORMAT_VERSION);
        let kind = self.kind.as_bytes();
        out.put_u32(kind.len() as u32);
        out.put_raw(kind);
        out.put_bytes(self.spec.as_bytes());
        out.put_bytes(&self.state);
        let mut bytes = out.into_bytes();
        let crc = crc32fast::hash(&bytes);
        bytes.extend_from_slice(&crc.to_le_bytes());
        bytes
    }

    /// Read a checkpoint of kind `expected`, refusing a foreign, truncated, corrupted or
    /// incompatible one with a message that says which.
    pub fn from_bytes(bytes: &[u8], expected: &str) -> Result<Checkpoint> {
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            return Err(bad(
                "this is not a kinsieve checkpoint (no KINSIEVE header)",
            ));
        }
        let Some(body_len) = bytes.len().checked_sub(4) else {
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
        let state = reader.bytes()?.to_vec();
        reader.finish()?;
        Ok(Checkpoint { kind, spec, state })
    }
}

fn utf8(bytes: &[u8], part: &str) -> Result<String> {
    String::from_utf8(bytes.to_vec()).map_err(|_| bad(format!("the {part} is not UTF-8")))
}

/// The error every unreadable checkpoint gives.
pub fn bad(reason: impl Into<String>) -> Error {
    Error::invalid("checkpoint", reason)
}

/// Writes a state field by field, little-endian.
#[derive(Debug, Default)]
pub struct StateWriter {
    bytes: Vec<u8>,
}

impl StateWriter {
    /// Append bytes as they are.
    pub fn put_raw(&mut self, bytes: &[u8]) {
        self.bytes.extend_from_slice(bytes);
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

    /// Append a length-prefixed slice of `u64`.
    pub fn put_u64s(&mut self, values: &[u64]) {
        self.put_u64(values.len() as u64);
        self.bytes.reserve(8 * values.len());
        values.iter().for_each(|&v| self.put_u64(v));
    }

    /// Append a length-prefixed slice of `f64`, bit for bit.
    pub fn put_f64s(&mut self, values: &[f64]) {
        self.put_u64(values.len() as u64);
        self.bytes.reserve(8 * values.len());
        values.iter().for_each(|&v| self.put_f64(v));
    }

    /// The bytes written.
    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }
}

/// Reads what a [`StateWriter`] wrote; every read past the end is an error, not a panic.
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

    /// The next length-prefixed slice of `u64`.
    pub fn u64s(&mut self) -> Result<Vec<u64>> {
        let n = self.usize()?;
        let raw = self.raw(n.checked_mul(8).ok_or_else(|| bad("a length overflows"))?)?;
        Ok(raw
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect())
    }

    /// The next length-prefixed slice of `f64`.
    pub fn f64s(&mut self) -> Result<Vec<f64>> {
        Ok(self.u64s()?.into_iter().map(f64::from_bits).collect())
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

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Checkpoint {
        let mut state = StateWriter::default();
        state.put_u64(7);
        state.put_f64s(&[0.25, -0.0, f64::MIN_POSITIVE]);
        Checkpoint {
            kind: "automaton".into(),
            spec: r#"{"height": 4}"#.into(),
            state: state.into_bytes(),
        }
    }

    #[test]
    fn round_trips_bit_for_bit() {
        let checkpoint = sample();
        let read = Checkpoint::from_bytes(&checkpoint.to_bytes(), "automaton").unwrap();
        assert_eq!(read, checkpoint);
        let mut state = StateReader::new(&read.state);
        assert_eq!(state.u64().unwrap(), 7);
        let values = state.f64s().unwrap();
        assert_eq!(values[1].to_bits(), (-0.0f64).to_bits());
        state.finish().unwrap();
    }

    #[test]
    fn every_truncation_is_refused() {
        let bytes = sample().to_bytes();
        for n in 0..bytes.len() {
            let err = Checkpoint::from_bytes(&bytes[..n], "automaton").unwrap_err();
            assert!(err.to_string().starts_with("checkpoint:"), "{n}: {err}");
        }
    }

    #[test]
    fn every_flipped_byte_is_refused() {
        let bytes = sample().to_bytes();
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
        let bytes = sample().to_bytes();
        let err = Checkpoint::from_bytes(&bytes, "continuum").unwrap_err();
        assert!(err.to_string().contains("automaton state"), "{err}");
        let mut newer = bytes[..bytes.len() - 4].to_vec();
        newer[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
        let crc = crc32fast::hash(&newer);
        newer.extend_from_slice(&crc.to_le_bytes());
        let err = Checkpoint::from_bytes(&newer, "automaton").unwrap_err();
        assert!(err.to_string().contains("format version 2"), "{err}");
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
        let mut huge = StateWriter::default();
        huge.put_u64(u64::MAX);
        assert!(StateReader::new(&huge.into_bytes()).u64s().is_err());
    }
}
