//! Content-derived GUID.
//!
//! The GUID is the SHA-256 of the canonical form of the description — the exact bytes
//! [`ModelDescription::to_xml_bytes`] writes once `guid` is blanked and
//! `generationDateAndTime` removed — truncated to 128 bits and formatted as an RFC 9562
//! UUID of version 8 ("custom"): `{xxxxxxxx-xxxx-8xxx-yxxx-xxxxxxxxxxxx}` with `y` in
//! `8..=b`. The writer is deterministic (fixed element and attribute order, shortest
//! round-trip reals), so the canonical form — and the GUID — depends on every variable and
//! its attributes, the model identifier and the capabilities, and on nothing else; an FMU
//! whose binary was built from a different variable table is caught at `fmi2Instantiate`.

use sha2::{Digest, Sha256};

use crate::error::MdError;
use crate::types::ModelDescription;

impl ModelDescription {
    /// The GUID this description's content implies (see the module docs).
    pub fn compute_guid(&self) -> String {
        let mut canonical = self.clone();
        canonical.guid.clear();
        canonical.generation_date_and_time = None;
        format_digest(&canonical.to_xml_bytes())
    }

    /// Sets `guid` to [`Self::compute_guid`].
    pub fn update_guid(&mut self) {
        self.guid = self.compute_guid();
    }

    /// Checks that `guid` equals the content-derived GUID, i.e. that nothing was edited
    /// after the GUID was computed.
    pub fn check_guid(&self) -> Result<(), MdError> {
        let expected = self.compute_guid();
        if self.guid == expected {
            Ok(())
        } else {
            Err(MdError::GuidMismatch {
                found: self.guid.clone(),
                expected,
            })
        }
    }
}

/// The SHA-256 of `bytes`, truncated to 128 bits and formatted as an RFC 9562 version-8
/// UUID in braces: the GUID of FMI 2.0 and the instantiation token of FMI 3.0.
pub(crate) fn format_digest(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    let mut b = [0u8; 16];

    b.copy_from_slice(&digest[..16]);
    b[6] = (b[6] & 0x0f) | 0x80; // version 8
    b[8] = (b[8] & 0x3f) | 0x80; // RFC 4122/9562 variant
    let h: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}
