//! The versioned byte format of a serialized FMU state, and the one codec of the model
//! part that both FMUs use.
//!
//! ```text
//! offset  size  field
//! 0       8     magic  b"SBFMUST\0"
//! 8       4     format version (u32 LE) = FORMAT_VERSION
//! 12      4     GUID length g (u32 LE)
//! 16      g     model GUID (UTF-8)
//! 16+g    4     lifecycle state (u32 LE: the State bit, a state fmi2GetFMUstate may be
//!               called in)
//! 20+g    8     time (f64 LE bits, finite)
//! 28+g    8     start time (f64 LE bits, finite)
//! 36+g    8     payload length p (u64 LE)
//! 44+g    p     model payload (below)
//! 44+g+p  32    SHA-256 of all preceding bytes
//! ```
//! Reading checks the length, the checksum, the magic, the version, the GUID, the
//! lifecycle state and the times, in that order of cheapness-to-certainty, so truncated,
//! corrupted or foreign data is rejected with a precise reason before the model sees it.
//!
//! The model payload is the model's [`StateField`]s in order, each as
//!
//! ```text
//! 1      name length k (u8)
//! k      name (UTF-8)
//! 1      kind: 0 = Reals, 1 = Count
//! 8      number of values m (u64 LE)
//! 8·m    the values (f64 LE bits, or u64 LE)
//! ```
//! **Writer and reader agree by construction.** Both walk the same
//! [`crate::Model::state_fields`] list, and both apply the same rule to a value
//! ([`field_value_error`]): a Real must be finite. The writer refuses to write a state the
//! reader would refuse (it cannot happen: the layer refuses non-finite inputs and the
//! models refuse steps that leave double range, but if it did, fmi2SerializeFMUstate
//! would say so instead of writing bytes that fmi2DeSerializeFMUstate refuses).

use sha2::{Digest, Sha256};

use crate::model::{FieldValue, StateField};
use crate::state::{Func, State};

/// Magic number at the start of a serialized state.
pub const MAGIC: &[u8; 8] = b"SBFMUST\0";
/// Current format version (2: lifecycle state and start time added).
pub const FORMAT_VERSION: u32 = 2;
const CHECKSUM_LEN: usize = 32;

/// Why serialized state bytes were refused (or a state could not be written).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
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
    /// The lifecycle state is not one an FMU state can be taken in.
    #[error("serialized FMU state has lifecycle state code {code}, not one fmi2GetFMUstate can be called in")]
    BadLifecycle {
        /// The code found.
        code: u32,
    },
    /// The time or start time is NaN or infinite.
    #[error("serialized FMU state has {field} = {value}, which is not finite")]
    BadTime {
        /// `time` or `start time`.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// The model payload does not match this model's fields.
    #[error("serialized FMU state payload: {0}")]
    Payload(String),
}

/// The layer's part of a snapshot: where the instance was in its life and in time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// The lifecycle state when the snapshot was taken.
    pub state: State,
    /// The FMU time.
    pub time: f64,
    /// The start time given to fmi2SetupExperiment.
    pub start_time: f64,
}

/// The one rule a value must satisfy to be written or read (None if it does).
pub fn field_value_error(field: &str, index: usize, value: f64) -> Option<String> {
    (!value.is_finite()).then(|| format!("field `{field}` value {index} is {value}, not finite"))
}

fn header_error(h: &Header) -> Option<StateFormatError> {
    for (field, value) in [("time", h.time), ("start time", h.start_time)] {
        if !value.is_finite() {
            return Some(StateFormatError::BadTime { field, value });
        }
    }
    None
}

/// Writes the model payload of `fields` (see the module doc).
pub fn encode_payload(fields: &[StateField<'_>]) -> Result<Vec<u8>, StateFormatError> {
    let mut v = Vec::new();
    for f in fields {
        let name = f.name.as_bytes();
        let len = u8::try_from(name.len())
            .map_err(|_| StateFormatError::Payload(format!("field name `{}` too long", f.name)))?;
        v.push(len);
        v.extend_from_slice(name);
        match &f.value {
            FieldValue::Reals(x) => {
                v.push(0);
                v.extend_from_slice(&(x.len() as u64).to_le_bytes());
                for (i, &r) in x.iter().enumerate() {
                    if let Some(e) = field_value_error(f.name, i, r) {
                        return Err(StateFormatError::Payload(e));
                    }
                    v.extend_from_slice(&r.to_bits().to_le_bytes());
                }
            }
            FieldValue::Count(c) => {
                v.push(1);
                v.extend_from_slice(&1u64.to_le_bytes());
                v.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    Ok(v)
}

/// Reads a payload written by [`encode_payload`] into `fields` (the same list, of a copy
/// of the model): names, kinds and lengths must match exactly, every Real must pass
/// [`field_value_error`], and nothing may follow the last field.
pub fn decode_payload(bytes: &[u8], fields: &mut [StateField<'_>]) -> Result<(), StateFormatError> {
    let bad = |m: String| StateFormatError::Payload(m);
    let mut at = 0usize;
    let mut take = |n: usize, what: &str| -> Result<&[u8], StateFormatError> {
        let s = bytes
            .get(at..at.saturating_add(n))
            .ok_or_else(|| bad(format!("truncated in {what}")))?;
        at += n;
        Ok(s)
    };
    for f in fields.iter_mut() {
        let k = take(1, f.name)?[0] as usize;
        let name = take(k, f.name)?;
        if name != f.name.as_bytes() {
            return Err(bad(format!(
                "field `{}` expected, found `{}`",
                f.name,
                String::from_utf8_lossy(name)
            )));
        }
        let kind = take(1, f.name)?[0];
        let m = u64::from_le_bytes(take(8, f.name)?.try_into().expect("8 bytes"));
        let (want_kind, want_len) = match &f.value {
            FieldValue::Reals(x) => (0u8, x.len() as u64),
            FieldValue::Count(_) => (1u8, 1),
        };
        if kind != want_kind || m != want_len {
            return Err(bad(format!(
                "field `{}` has kind {kind} and {m} values, this model's has kind {want_kind} and {want_len}",
                f.name
            )));
        }
        match &mut f.value {
            FieldValue::Reals(x) => {
                for (i, r) in x.iter_mut().enumerate() {
                    let v = f64::from_bits(u64::from_le_bytes(
                        take(8, f.name)?.try_into().expect("8 bytes"),
                    ));
                    if let Some(e) = field_value_error(f.name, i, v) {
                        return Err(bad(e));
                    }
                    *r = v;
                }
            }
            FieldValue::Count(c) => {
                **c = u64::from_le_bytes(take(8, f.name)?.try_into().expect("8 bytes"));
            }
        }
    }
    if at != bytes.len() {
        return Err(bad(format!(
            "{} bytes after the last field",
            bytes.len() - at
        )));
    }
    Ok(())
}

/// The lifecycle states an FMI 2.0 FMU state can be taken in (those of
/// fmi2GetFMUstate): what [`encode`] and [`decode`] accept.
pub fn fmi2_snapshot_state(state: State) -> bool {
    Func::GetFMUstate.allowed_in(state)
}

/// Encodes a state into the format above; refuses a header [`decode`] would refuse.
pub fn encode(guid: &str, header: &Header, payload: &[u8]) -> Result<Vec<u8>, StateFormatError> {
    encode_with(guid, header, payload, fmi2_snapshot_state)
}

/// [`encode`] for an ABI whose FMU states can be taken in the states `allowed` accepts
/// (FMI 3.0 has StepMode).
pub fn encode_with(
    guid: &str,
    header: &Header,
    payload: &[u8],
    allowed: fn(State) -> bool,
) -> Result<Vec<u8>, StateFormatError> {
    if let Some(e) = header_error(header) {
        return Err(e);
    }
    if !allowed(header.state) {
        return Err(StateFormatError::BadLifecycle {
            code: header.state.bit(),
        });
    }
    let mut v = Vec::with_capacity(44 + guid.len() + payload.len() + CHECKSUM_LEN);
    v.extend_from_slice(MAGIC);
    v.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    v.extend_from_slice(&(guid.len() as u32).to_le_bytes());
    v.extend_from_slice(guid.as_bytes());
    v.extend_from_slice(&header.state.bit().to_le_bytes());
    v.extend_from_slice(&header.time.to_bits().to_le_bytes());
    v.extend_from_slice(&header.start_time.to_bits().to_le_bytes());
    v.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    v.extend_from_slice(payload);
    let sum = Sha256::digest(&v);
    v.extend_from_slice(&sum);
    Ok(v)
}

/// Decodes and checks bytes written by [`encode`]: returns the header and the payload.
pub fn decode<'a>(
    bytes: &'a [u8],
    expected_guid: &str,
) -> Result<(Header, &'a [u8]), StateFormatError> {
    decode_with(bytes, expected_guid, fmi2_snapshot_state)
}

/// [`decode`] accepting the lifecycle states `allowed` accepts (see [`encode_with`]).
pub fn decode_with<'a>(
    bytes: &'a [u8],
    expected_guid: &str,
    allowed: fn(State) -> bool,
) -> Result<(Header, &'a [u8]), StateFormatError> {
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
    let u32_at = |k: usize| u32::from_le_bytes(bytes[k..k + 4].try_into().expect("4 bytes"));
    let u64_at = |k: usize| u64::from_le_bytes(bytes[k..k + 8].try_into().expect("8 bytes"));
    need(16)?;
    let g = u32_at(12) as usize;
    let head = 16usize.saturating_add(g).saturating_add(28);
    need(head.saturating_add(CHECKSUM_LEN))?;
    let p = u64_at(head - 8);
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
    let version = u32_at(8);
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
    let code = u32_at(16 + g);
    let state = State::from_bit(code)
        .filter(|&s| allowed(s))
        .ok_or(StateFormatError::BadLifecycle { code })?;
    let header = Header {
        state,
        time: f64::from_bits(u64_at(20 + g)),
        start_time: f64::from_bits(u64_at(28 + g)),
    };
    if let Some(e) = header_error(&header) {
        return Err(e);
    }
    Ok((header, &bytes[head..total - CHECKSUM_LEN]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(time: f64) -> Header {
        Header {
            state: State::StepComplete,
            time,
            start_time: -0.5,
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let payload: Vec<u8> = (0..200u8).collect();
        let t = 0.1 + 0.2;
        let b = encode("{abc}", &header(t), &payload).unwrap();
        let (h, p2) = decode(&b, "{abc}").unwrap();
        assert_eq!(h.time.to_bits(), t.to_bits());
        assert_eq!(h, header(t));
        assert_eq!(p2, &payload[..]);
    }

    #[test]
    fn every_truncation_and_every_bit_flip_is_refused() {
        let b = encode("{abc}", &header(1.5), &[1, 2, 3, 4, 5]).unwrap();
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
        let b = encode("{abc}", &header(0.0), &[]).unwrap();
        assert!(matches!(
            decode(&b, "{xyz}"),
            Err(StateFormatError::WrongModel { .. })
        ));
    }

    /// A header neither side accepts is refused by both: the writer cannot produce what
    /// the reader would refuse.
    #[test]
    fn non_finite_times_and_impossible_states_are_refused_both_ways() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(matches!(
                encode("{g}", &header(bad), &[]),
                Err(StateFormatError::BadTime { field: "time", .. })
            ));
            let h = Header {
                start_time: bad,
                ..header(0.0)
            };
            assert!(matches!(
                encode("{g}", &h, &[]),
                Err(StateFormatError::BadTime {
                    field: "start time",
                    ..
                })
            ));
        }
        let h = Header {
            state: State::Fatal,
            ..header(0.0)
        };
        assert!(matches!(
            encode("{g}", &h, &[]),
            Err(StateFormatError::BadLifecycle { .. })
        ));
        // Forged bytes with a valid checksum: the reader refuses them just as well.
        let mut b = encode("{g}", &header(1.0), &[]).unwrap();
        let g = 3;
        b[20 + g..28 + g].copy_from_slice(&f64::NAN.to_bits().to_le_bytes());
        b[16 + g..20 + g].copy_from_slice(&State::Fatal.bit().to_le_bytes());
        let n = b.len() - CHECKSUM_LEN;
        let sum = Sha256::digest(&b[..n]);
        b[n..].copy_from_slice(&sum);
        assert!(matches!(
            decode(&b, "{g}"),
            Err(StateFormatError::BadLifecycle { .. })
        ));
    }

    /// Payload: what the writer writes the reader restores bit for bit; a non-finite
    /// value is refused on both sides; names, kinds, lengths and trailing bytes checked.
    #[test]
    fn payload_codec_round_trips_and_checks_every_field() {
        let (mut x, mut c) = (vec![0.1, -0.0, f64::MIN_POSITIVE, 1e308], 7u64);
        let bytes = encode_payload(&[
            StateField::reals("x", &mut x),
            StateField::count("c", &mut c),
        ])
        .unwrap();
        let (mut x2, mut c2) = (vec![0.0; 4], 0u64);
        decode_payload(
            &bytes,
            &mut [
                StateField::reals("x", &mut x2),
                StateField::count("c", &mut c2),
            ],
        )
        .unwrap();
        assert_eq!(
            x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            x2.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(c2, 7);
        let mut y = vec![0.0; 3];
        let e = decode_payload(
            &bytes,
            &mut [
                StateField::reals("x", &mut y),
                StateField::count("c", &mut c2),
            ],
        );
        assert!(matches!(e, Err(StateFormatError::Payload(m)) if m.contains("4 values")));
        let mut z = vec![0.0; 4];
        let e = decode_payload(
            &bytes,
            &mut [
                StateField::reals("z", &mut z),
                StateField::count("c", &mut c2),
            ],
        );
        assert!(
            matches!(e, Err(StateFormatError::Payload(m)) if m.contains("`z` expected, found `x`"))
        );
        let e = decode_payload(&bytes, &mut [StateField::reals("x", &mut z)]);
        assert!(
            matches!(e, Err(StateFormatError::Payload(m)) if m.contains("after the last field"))
        );
        let mut nan = vec![f64::NAN];
        assert!(encode_payload(&[StateField::reals("x", &mut nan)]).is_err());
        let mut one = vec![1.0];
        let mut forged = encode_payload(&[StateField::reals("x", &mut one)]).unwrap();
        let n = forged.len();
        forged[n - 8..].copy_from_slice(&f64::INFINITY.to_bits().to_le_bytes());
        assert!(decode_payload(&forged, &mut [StateField::reals("x", &mut one)]).is_err());
        assert_eq!(one, [1.0]);
        for k in 0..bytes.len() {
            assert!(
                decode_payload(
                    &bytes[..k],
                    &mut [
                        StateField::reals("x", &mut z),
                        StateField::count("c", &mut c2)
                    ]
                )
                .is_err(),
                "truncated to {k}"
            );
        }
    }
}
