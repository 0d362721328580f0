//! A small CDR codec: XCDR1 (classic OMG CDR), little endian, as used by ROS 2 and read by
//! Foxglove, PlotJuggler and `mcap-ros2-support`.
//!
//! Layout rules implemented here:
//! - a 4-byte encapsulation header `00 01 00 00` (CDR_LE, no options) starts every message;
//! - every primitive is aligned to its own size (1, 2, 4 or 8 bytes), measured from the end
//!   of the encapsulation header, not from the start of the buffer;
//! - `string`: `u32` length including the terminating NUL, the UTF-8 bytes, the NUL;
//! - unbounded sequences (`T[]`): `u32` element count, then the elements (each aligned);
//! - fixed arrays (`T[n]`): the elements only, no count.
//!
//! The encoder writes into a caller-owned `Vec<u8>` that is cleared and reused, so encoding a
//! message allocates only until the buffer has grown to the largest message once.

use thiserror::Error;

/// CDR encapsulation header for little-endian plain CDR (XCDR1).
pub const ENCAPSULATION_CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Why a CDR message could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CdrError {
    #[error("CDR message of {len} bytes is shorter than the 4-byte encapsulation header")]
    NoHeader { len: usize },
    #[error("unsupported CDR encapsulation {found:02x?} (expected little-endian CDR 00 01 00 00)")]
    UnsupportedEncapsulation { found: [u8; 4] },
    #[error("CDR message ends at byte {len} but {field} needs {need} bytes at offset {at}")]
    Truncated {
        field: &'static str,
        at: usize,
        need: usize,
        len: usize,
    },
    #[error("CDR string {field} at offset {at} is not NUL-terminated")]
    StringNotTerminated { field: &'static str, at: usize },
    #[error("CDR string {field} at offset {at} is not valid UTF-8")]
    StringNotUtf8 { field: &'static str, at: usize },
    #[error("CDR string {field} at offset {at} has length 0 (must count its NUL)")]
    StringEmptyLength { field: &'static str, at: usize },
    #[error("CDR sequence {field} claims {count} elements but only {available} bytes remain")]
    SequenceTooLong {
        field: &'static str,
        count: u32,
        available: usize,
    },
    #[error("CDR sequence {field} has {count} elements, more than the {max} allowed")]
    SequenceOverCapacity {
        field: &'static str,
        count: usize,
        max: usize,
    },
}

/// Writes one CDR message into a reused buffer.
pub struct CdrWriter<'a> {
    buf: &'a mut Vec<u8>,
}

impl<'a> CdrWriter<'a> {
    /// Clears `buf` and writes the encapsulation header.
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        buf.clear();
        buf.extend_from_slice(&ENCAPSULATION_CDR_LE);
        Self { buf }
    }

    fn align(&mut self, n: usize) {
        let body = self.buf.len() - ENCAPSULATION_CDR_LE.len();
        let pad = (n - body % n) % n;
        for _ in 0..pad {
            self.buf.push(0);
        }
    }

    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    pub fn bool(&mut self, v: bool) {
        self.buf.push(u8::from(v));
    }

    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn u64(&mut self, v: u64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    pub fn string(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// `string[]`.
    pub fn string_seq<S: AsRef<str>>(&mut self, items: &[S]) {
        self.u32(items.len() as u32);
        for s in items {
            self.string(s.as_ref());
        }
    }

    /// `float64[]`.
    pub fn f64_seq(&mut self, items: &[f64]) {
        self.u32(items.len() as u32);
        self.f64_array(items);
    }

    /// `float64[n]`: the elements without a count.
    pub fn f64_array(&mut self, items: &[f64]) {
        for &v in items {
            self.f64(v);
        }
    }

    /// Bytes written so far, header included.
    pub fn len(&self) -> usize {
        self.buf.len()
    }

    pub fn is_empty(&self) -> bool {
        self.buf.len() == ENCAPSULATION_CDR_LE.len()
    }
}

/// Reads one CDR message.
pub struct CdrReader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header and positions the reader after it.
    pub fn new(data: &'a [u8]) -> Result<Self, CdrError> {
        if data.len() < 4 {
            return Err(CdrError::NoHeader { len: data.len() });
        }
        let found = [data[0], data[1], data[2], data[3]];
        if found != ENCAPSULATION_CDR_LE {
            return Err(CdrError::UnsupportedEncapsulation { found });
        }
        Ok(Self { data, pos: 4 })
    }

    fn align(&mut self, n: usize) {
        let body = self.pos - 4;
        self.pos += (n - body % n) % n;
    }

    fn take(&mut self, field: &'static str, n: usize) -> Result<&'a [u8], CdrError> {
        if self.pos + n > self.data.len() {
            return Err(CdrError::Truncated {
                field,
                at: self.pos,
                need: n,
                len: self.data.len(),
            });
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    pub fn u8(&mut self, field: &'static str) -> Result<u8, CdrError> {
        Ok(self.take(field, 1)?[0])
    }

    pub fn bool(&mut self, field: &'static str) -> Result<bool, CdrError> {
        Ok(self.u8(field)? != 0)
    }

    pub fn i32(&mut self, field: &'static str) -> Result<i32, CdrError> {
        self.align(4);
        let b = self.take(field, 4)?;
        Ok(i32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    pub fn u32(&mut self, field: &'static str) -> Result<u32, CdrError> {
        self.align(4);
        let b = self.take(field, 4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    pub fn u64(&mut self, field: &'static str) -> Result<u64, CdrError> {
        self.align(8);
        let b = self.take(field, 8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }

    pub fn f64(&mut self, field: &'static str) -> Result<f64, CdrError> {
        Ok(f64::from_bits(self.u64(field)?))
    }

    pub fn string(&mut self, field: &'static str) -> Result<String, CdrError> {
        let len = self.u32(field)? as usize;
        let at = self.pos;
        if len == 0 {
            return Err(CdrError::StringEmptyLength { field, at });
        }
        let bytes = self.take(field, len)?;
        let (nul, text) = bytes.split_last().expect("len > 0");
        if *nul != 0 {
            return Err(CdrError::StringNotTerminated { field, at });
        }
        std::str::from_utf8(text)
            .map(str::to_owned)
            .map_err(|_| CdrError::StringNotUtf8 { field, at })
    }

    fn count(&mut self, field: &'static str, min_elem: usize) -> Result<usize, CdrError> {
        let count = self.u32(field)?;
        let available = self.data.len() - self.pos.min(self.data.len());
        if count as usize * min_elem > available {
            return Err(CdrError::SequenceTooLong {
                field,
                count,
                available,
            });
        }
        Ok(count as usize)
    }

    pub fn string_seq(&mut self, field: &'static str) -> Result<Vec<String>, CdrError> {
        let n = self.count(field, 5)?;
        (0..n).map(|_| self.string(field)).collect()
    }

    pub fn f64_seq(&mut self, field: &'static str) -> Result<Vec<f64>, CdrError> {
        let n = self.count(field, 8)?;
        (0..n).map(|_| self.f64(field)).collect()
    }

    /// `float64[]` into a fixed array, failing when the message carries more than fits.
    pub fn f64_seq_into(
        &mut self,
        field: &'static str,
        out: &mut [f64],
    ) -> Result<usize, CdrError> {
        let n = self.count(field, 8)?;
        if n > out.len() {
            return Err(CdrError::SequenceOverCapacity {
                field,
                count: n,
                max: out.len(),
            });
        }
        for v in out.iter_mut().take(n) {
            *v = self.f64(field)?;
        }
        Ok(n)
    }

    /// `float64[n]`.
    pub fn f64_array(&mut self, field: &'static str, out: &mut [f64]) -> Result<(), CdrError> {
        for v in out.iter_mut() {
            *v = self.f64(field)?;
        }
        Ok(())
    }

    /// Offset of the next byte, header included.
    pub fn position(&self) -> usize {
        self.pos
    }

    /// Whether every byte has been read (messages from older schemas end early).
    pub fn at_end(&self) -> bool {
        self.pos >= self.data.len()
    }
}
