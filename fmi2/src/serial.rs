//! The versioned byte format of a serialized FMU state.
//!
//! ```text
//! offset  size  field
//! 0       8     magic  b"SBFMUST\0"
//! 8       4     format version (u32 LE) = FORMAT_VERSION
//! 12      4     GUID length g (u32 LE)
//! 16      g     model GUID (UTF-8)
//! 16+g    8     time (f64 LE bits)
//! 24+g    8     payload length p (u64 LE)
//! 32+g    p     model payload (opaque, written by the model)
//! 32+g+p  32    SHA-256 of all preceding bytes
//! ```
//! Reading checks the length, the checksum, the magic, the version and the GUID, in that
//! order of cheapness-to-certainty, so truncated, corrupted or foreign data is rejected
//! with a precise reason before the model sees it.

use sha2::{Digest, Sha256};

/// Magic number at the start of a serialized state.
pub const MAGIC: &[u8; 8] = b"SBFMUST\0";
/// Current format version.
pub const FORMAT_VERSION: u32 = 1;
const CHECKSUM_LEN: usize = 32;

/// Why serialized state bytes were refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StateFormatError {
    /// Fewer bytes than the header or the declared lengths need.
    #[error("serialized FMU state truncated: {found} bytes, need at least {needed}")]
    Truncated {
        /// Bytes given.
        found: usize,
        /// Bytes needed.
        needed: usize,
    },
    /// More bytes than the declared lengths.
    #[error("serialized FMU state has {found} bytes, its header says {expected}")]
    LengthMismatch {
        /// Bytes given.
        found: usize,
        /// Bytes the header implies.
        expected: usize,
    },
    /// The checksum does not match the content.
    #[error("serialized FMU state is corrupted (checksum mismatch)")]
    Checksum,
    /// Not a smartbeam FMU state at all.
    #[error("serialized FMU state has a bad magic number (not a smartbeam FMU state)")]
    BadMagic,
    /// Written by an incompatible version of this format.
    #[error(
        "serialized FMU state format version {found} is not supported (this FMU reads {supported})"
    )]
    Version {
        /// Version in the data.
        found: u32,
        /// Version this code reads.
        supported: u32,
    },
    /// Written by another model.
    #[error("serialized FMU state belongs to model GUID {found}, this instance is {expected}")]
    WrongModel {
        /// GUID in the data.
        found: String,
        /// GUID of this instance.
        expected: String,
    },
}

/// Encodes a state into the format above.
pub fn encode(guid: &str, time: f64, payload: &[u8]) -> Vec<u8> {
    let mut v = Vec::with_capacity(32 + guid.len() + payload.len() + CHECKSUM_LEN);
    v.extend_from_slice(MAGIC);
    v.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    v.extend_from_slice(&(guid.len() as u32).to_le_bytes());
    v.extend_from_slice(guid.as_bytes());
    v.extend_from_slice(&time.to_bits().to_le_bytes());
    v.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    v.extend_from_slice(payload);
    let sum = Sha256::digest(&v);
    v.extend_from_slice(&sum);
    v
}

/// Decodes and checks bytes written by [`encode`]: returns (time, payload).
pub fn decode<'a>(
    bytes: &'a [u8],
    expected_guid: &str,
) -> Result<(f64, &'a [u8]), StateFormatError> {
    let need = |n: usize| {
        if bytes.len() < n {
            Err(StateFormatError::Truncated {
                found: bytes.len(),
                needed: n,
            })
        } else {
            Ok(())
        }
    };
    need(16)?;
    let g = u32::from_le_bytes(bytes[12..16].try_into().expect("4 bytes")) as usize;
    let head = 16usize.saturating_add(g).saturating_add(16);
    need(head.saturating_add(CHECKSUM_LEN))?;
    let p = u64::from_le_bytes(bytes[head - 8..head].try_into().expect("8 bytes"));
    let total = usize::try_from(p)
        .ok()
        .and_then(|p| head.checked_add(p))
        .and_then(|n| n.checked_add(CHECKSUM_LEN))
        .unwrap_or(usize::MAX);
    need(total)?;
    if bytes.len() != total {
        return Err(StateFormatError::LengthMismatch {
            found: bytes.len(),
            expected: total,
        });
    }
    let body = &bytes[..total - CHECKSUM_LEN];
    if Sha256::digest(body).as_slice() != &bytes[total - CHECKSUM_LEN..] {
        return Err(StateFormatError::Checksum);
    }
    if &bytes[..8] != MAGIC {
        return Err(StateFormatError::BadMagic);
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(StateFormatError::Version {
            found: version,
            supported: FORMAT_VERSION,
        });
    }
    let guid = String::from_utf8_lossy(&bytes[16..16 + g]);
    if guid != expected_guid {
        return Err(StateFormatError::WrongModel {
            found: guid.into_owned(),
            expected: expected_guid.to_string(),
        });
    }
    let time = f64::from_bits(u64::from_le_bytes(
        bytes[16 + g..24 + g].try_into().expect("8 bytes"),
    ));
    Ok((time, &bytes[head..total - CHECKSUM_LEN]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact() {
        let payload: Vec<u8> = (0..200u8).collect();
        let t = 0.1 + 0.2;
        let b = encode("{abc}", t, &payload);
        let (t2, p2) = decode(&b, "{abc}").unwrap();
        assert_eq!(t2.to_bits(), t.to_bits());
        assert_eq!(p2, &payload[..]);
    }

    #[test]
    fn every_truncation_and_every_bit_flip_is_refused() {
        let b = encode("{abc}", 1.5, &[1, 2, 3, 4, 5]);
        for n in 0..b.len() {
            assert!(decode(&b[..n], "{abc}").is_err(), "truncated to {n}");
        }
        for i in 0..b.len() {
            for bit in 0..8 {
                let mut c = b.clone();
                c[i] ^= 1 << bit;
                assert!(decode(&c, "{abc}").is_err(), "flip byte {i} bit {bit}");
            }
        }
        let mut longer = b.clone();
        longer.push(0);
        assert!(matches!(
            decode(&longer, "{abc}"),
            Err(StateFormatError::LengthMismatch { .. })
        ));
    }

    #[test]
    fn foreign_model_is_refused() {
        let b = encode("{abc}", 0.0, &[]);
        assert!(matches!(
            decode(&b, "{xyz}"),
            Err(StateFormatError::WrongModel { .. })
        ));
    }
}
