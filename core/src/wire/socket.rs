//! The control protocol on a Unix-domain stream socket (issue 17 §1.2): the operators'
//! transport, for users in the daemon's `[access] group` who may not use armd's iceoryx2 root.
//!
//! One frame per request and per response, each a little-endian `u32` length of the body,
//! then the body:
//! - request body: a [`ControlRequestHeader`] (312 bytes, `#[repr(C)]`, native byte order:
//!   the socket is local) followed by `n` [`ControlPoint`]s (200 bytes each); the length must
//!   be exactly `312 + 200 n`. The kind [`SOCKET_STATUS_KIND`] (socket-only) asks for the
//!   newest status;
//! - response body: a [`ControlResponseHeader`] (40 bytes) followed by the UTF-8 text of the
//!   answer, or, for the status request, the [`Status`] (544 bytes).
//!
//! A request's length is checked against the receiver's point limit *before* anything is
//! read or allocated, so an oversized length costs nothing.

use std::io::{self, Read, Write};

use super::{ControlPoint, ControlRequestHeader, ControlResponseHeader, Status};

/// Request kind of the socket-only status request (not a [`super::RequestKind`]: the
/// iceoryx2 transport has a status service of its own).
pub const SOCKET_STATUS_KIND: u32 = 0x100;

/// Bytes of a request header on the socket.
pub const REQUEST_HEADER_BYTES: usize = core::mem::size_of::<ControlRequestHeader>();
/// Bytes of a response header on the socket.
pub const RESPONSE_HEADER_BYTES: usize = core::mem::size_of::<ControlResponseHeader>();
/// Bytes of one point on the socket.
pub const POINT_BYTES: usize = core::mem::size_of::<ControlPoint>();
/// Bytes of a status on the socket.
pub const STATUS_BYTES: usize = core::mem::size_of::<Status>();

/// A frame that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    /// The peer closed the connection cleanly before a frame began.
    #[error("the connection was closed")]
    Closed,
    #[error("truncated frame: {got} of its 4 length bytes arrived")]
    TruncatedLength { got: usize },
    /// `got` of the body's `expected` bytes (after the 4-byte length).
    #[error("truncated frame: {got} of {expected} bytes arrived (after its length)")]
    Truncated { expected: usize, got: usize },
    #[error("frame of {len} bytes is shorter than its {min}-byte header")]
    Short { len: usize, min: usize },
    #[error("request frame of {len} bytes is not a {REQUEST_HEADER_BYTES}-byte header plus whole {POINT_BYTES}-byte points")]
    Misaligned { len: usize },
    #[error("frame of {len} bytes is larger than the limit of {limit} bytes")]
    Oversized { len: usize, limit: usize },
    #[error("request of {points} points is longer than the limit of {limit} points")]
    TooManyPoints { points: usize, limit: usize },
    #[error("{0}")]
    Io(#[from] io::Error),
}

/// Plain-old-data wire types: `#[repr(C)]`, no padding (their sizes are asserted to be the
/// sums of their fields), every bit pattern a valid value.
///
/// # Safety
/// Only for types with exactly those properties.
unsafe trait Plain: Copy {}
// SAFETY: repr(C) structs of u32/u8/u64/i64/f32/f64 fields and arrays of them, laid out
// without padding (sizes asserted in their modules).
unsafe impl Plain for ControlRequestHeader {}
// SAFETY: as above.
unsafe impl Plain for ControlResponseHeader {}
// SAFETY: as above.
unsafe impl Plain for ControlPoint {}
// SAFETY: as above.
unsafe impl Plain for Status {}

fn bytes_of<T: Plain>(values: &[T]) -> &[u8] {
    // SAFETY: `T: Plain` has no padding, so every byte of the slice is initialised.
    unsafe { std::slice::from_raw_parts(values.as_ptr().cast(), std::mem::size_of_val(values)) }
}

fn bytes_of_mut<T: Plain>(values: &mut [T]) -> &mut [u8] {
    // SAFETY: every bit pattern is a valid `T: Plain`, so any bytes written are a valid value.
    unsafe {
        std::slice::from_raw_parts_mut(values.as_mut_ptr().cast(), std::mem::size_of_val(values))
    }
}

fn read_plain<T: Plain>(bytes: &[u8]) -> T {
    assert_eq!(bytes.len(), std::mem::size_of::<T>());
    // SAFETY: the length is checked; every bit pattern is a valid `T: Plain`.
    unsafe { std::ptr::read_unaligned(bytes.as_ptr().cast()) }
}

/// Read exactly `buf.len()` bytes; `Truncated` when the stream ends (or times out) early.
fn read_full(
    r: &mut impl Read,
    buf: &mut [u8],
    expected: usize,
    before: usize,
) -> Result<(), FrameError> {
    let mut got = 0;
    while got < buf.len() {
        match r.read(&mut buf[got..]) {
            Ok(0) => {
                return Err(FrameError::Truncated {
                    expected,
                    got: before + got,
                })
            }
            Ok(n) => got += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) && before + got > 0 =>
            {
                return Err(FrameError::Truncated {
                    expected,
                    got: before + got,
                })
            }
            Err(e) => return Err(e.into()),
        }
    }
    Ok(())
}

/// The body length of the next frame (`Closed` if the stream ends before it).
fn read_len(r: &mut impl Read) -> Result<usize, FrameError> {
    let mut len = [0u8; 4];
    let mut got = 0;
    while got < 4 {
        match r.read(&mut len[got..]) {
            Ok(0) if got == 0 => return Err(FrameError::Closed),
            Ok(0) => return Err(FrameError::TruncatedLength { got }),
            Ok(n) => got += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) if got > 0 => {
                let _ = e;
                return Err(FrameError::TruncatedLength { got });
            }
            Err(e) => return Err(e.into()),
        }
    }
    Ok(u32::from_le_bytes(len) as usize)
}

/// How many points a request body of `len` bytes carries, checked against `max_points`
/// (nothing is read or allocated before this check).
pub fn request_points(len: usize, max_points: usize) -> Result<usize, FrameError> {
    if len < REQUEST_HEADER_BYTES {
        return Err(FrameError::Short {
            len,
            min: REQUEST_HEADER_BYTES,
        });
    }
    let rest = len - REQUEST_HEADER_BYTES;
    if !rest.is_multiple_of(POINT_BYTES) {
        return Err(FrameError::Misaligned { len });
    }
    let points = rest / POINT_BYTES;
    if points > max_points {
        return Err(FrameError::TooManyPoints {
            points,
            limit: max_points,
        });
    }
    Ok(points)
}

/// Write one request frame.
pub fn write_request(
    w: &mut impl Write,
    header: &ControlRequestHeader,
    points: &[ControlPoint],
) -> io::Result<()> {
    let len = REQUEST_HEADER_BYTES + points.len() * POINT_BYTES;
    let len = u32::try_from(len).map_err(|_| {
        io::Error::new(io::ErrorKind::InvalidInput, "request too large for a frame")
    })?;
    w.write_all(&len.to_le_bytes())?;
    w.write_all(bytes_of(std::slice::from_ref(header)))?;
    w.write_all(bytes_of(points))?;
    w.flush()
}

/// Read one request frame of at most `max_points` points.
pub fn read_request(
    r: &mut impl Read,
    max_points: usize,
) -> Result<(ControlRequestHeader, Vec<ControlPoint>), FrameError> {
    let len = read_len(r)?;
    let n = request_points(len, max_points)?;
    let mut header = [0u8; REQUEST_HEADER_BYTES];
    read_full(r, &mut header, len, 0)?;
    let mut points = vec![ControlPoint::default(); n];
    read_full(r, bytes_of_mut(&mut points), len, REQUEST_HEADER_BYTES)?;
    Ok((read_plain(&header), points))
}

/// Write one response frame.
pub fn write_response(
    w: &mut impl Write,
    header: &ControlResponseHeader,
    payload: &[u8],
) -> io::Result<()> {
    let len = u32::try_from(RESPONSE_HEADER_BYTES + payload.len())
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "answer too large for a frame"))?;
    w.write_all(&len.to_le_bytes())?;
    w.write_all(bytes_of(std::slice::from_ref(header)))?;
    w.write_all(payload)?;
    w.flush()
}

/// Read one response frame whose body is at most `max_bytes` long.
pub fn read_response(
    r: &mut impl Read,
    max_bytes: usize,
) -> Result<(ControlResponseHeader, Vec<u8>), FrameError> {
    let len = read_len(r)?;
    if len < RESPONSE_HEADER_BYTES {
        return Err(FrameError::Short {
            len,
            min: RESPONSE_HEADER_BYTES,
        });
    }
    if len > max_bytes {
        return Err(FrameError::Oversized {
            len,
            limit: max_bytes,
        });
    }
    let mut header = [0u8; RESPONSE_HEADER_BYTES];
    read_full(r, &mut header, len, 0)?;
    let mut payload = vec![0u8; len - RESPONSE_HEADER_BYTES];
    read_full(r, &mut payload, len, RESPONSE_HEADER_BYTES)?;
    Ok((read_plain(&header), payload))
}

/// The bytes of a status, for the answer to [`SOCKET_STATUS_KIND`].
pub fn status_bytes(status: &Status) -> &[u8] {
    bytes_of(std::slice::from_ref(status))
}

/// The status in the payload of an answer to [`SOCKET_STATUS_KIND`], if it has its size.
pub fn status_from_bytes(bytes: &[u8]) -> Option<Status> {
    (bytes.len() == STATUS_BYTES).then(|| read_plain(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::RequestKind;

    fn frame(header: &ControlRequestHeader, points: &[ControlPoint]) -> Vec<u8> {
        let mut out = Vec::new();
        write_request(&mut out, header, points).unwrap();
        out
    }

    #[test]
    fn request_round_trips_header_and_points() {
        let h = ControlRequestHeader::command(RequestKind::SwitchController, "compliance");
        let mut p = ControlPoint {
            t: 1.5,
            ..Default::default()
        };
        p.values[2] = -0.25;
        let bytes = frame(&h, &[p, ControlPoint::default()]);
        assert_eq!(bytes.len(), 4 + 312 + 2 * 200);
        let (got, points) = read_request(&mut bytes.as_slice(), 10).unwrap();
        assert_eq!(got, h);
        assert_eq!(got.name(), "compliance");
        assert_eq!(points, vec![p, ControlPoint::default()]);
    }

    #[test]
    fn truncated_request_is_reported_with_what_arrived() {
        let h = ControlRequestHeader::command(RequestKind::Hold, "");
        let bytes = frame(&h, &[ControlPoint::default()]);
        let cut = &bytes[..4 + 100];
        match read_request(&mut &cut[..], 10) {
            Err(FrameError::Truncated { expected, got }) => {
                assert_eq!((expected, got), (512, 100));
            }
            other => panic!("expected Truncated, got {other:?}"),
        }
        match read_request(&mut &bytes[..2], 10) {
            Err(FrameError::TruncatedLength { got: 2 }) => {}
            other => panic!("expected a truncated length, got {other:?}"),
        }
        assert!(matches!(
            read_request(&mut &bytes[..0], 10),
            Err(FrameError::Closed)
        ));
    }

    #[test]
    fn oversized_request_length_is_refused_before_reading_the_body() {
        // A length claiming 4 GB of points, and nothing behind it: refused from the length
        // alone (reading the body would report Truncated instead).
        let bytes = u32::MAX.to_le_bytes();
        let limit = 1000;
        match read_request(&mut &bytes[..], limit) {
            Err(FrameError::TooManyPoints { limit: 1000, .. })
            | Err(FrameError::Misaligned { .. }) => {}
            other => panic!("expected a refused length, got {other:?}"),
        }
        let len = (312 + 1001 * 200) as u32;
        match read_request(&mut &len.to_le_bytes()[..], limit) {
            Err(FrameError::TooManyPoints {
                points: 1001,
                limit: 1000,
            }) => {}
            other => panic!("expected TooManyPoints, got {other:?}"),
        }
    }

    #[test]
    fn request_length_must_be_header_plus_whole_points() {
        assert!(matches!(
            request_points(100, 10),
            Err(FrameError::Short { len: 100, min: 312 })
        ));
        assert!(matches!(
            request_points(312 + 199, 10),
            Err(FrameError::Misaligned { len: 511 })
        ));
        assert_eq!(request_points(312, 10).unwrap(), 0);
        assert_eq!(request_points(312 + 2000, 10).unwrap(), 10);
    }

    #[test]
    fn response_round_trips_and_respects_its_limit() {
        let h = ControlResponseHeader::accepted(7);
        let mut bytes = Vec::new();
        write_response(&mut bytes, &h, b"holding").unwrap();
        let (got, text) = read_response(&mut bytes.as_slice(), 1024).unwrap();
        assert_eq!((got, text.as_slice()), (h, &b"holding"[..]));
        assert!(matches!(
            read_response(&mut bytes.as_slice(), 20),
            Err(FrameError::Oversized { len: 47, limit: 20 })
        ));
    }

    #[test]
    fn status_round_trips_through_its_bytes() {
        let mut s = Status::zeroed();
        s.cycles = 12345;
        s.q[3] = 0.5;
        let bytes = status_bytes(&s).to_vec();
        assert_eq!(bytes.len(), 544);
        // (Compared as bytes: a zeroed status holds NaN margins, never equal to themselves.)
        let back = status_from_bytes(&bytes).unwrap();
        assert_eq!(status_bytes(&back), &bytes[..]);
        assert_eq!((back.cycles, back.q[3]), (12345, 0.5));
        assert_eq!(status_from_bytes(&bytes[..543]), None);
    }
}
