//! The serialised form of an FMU state:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `PNEUROB\0` |
//! | 4 | format version, little endian |
//! | 2 + n | length and bytes of the model's fingerprint (one for both standards) |
//! | 8 | payload length |
//! | 4 | CRC-32 of the payload |
//! | … | payload: the snapshot in postcard 1.x (its wire format is documented and stable) |
//!
//! Truncated, corrupted or foreign data fails one of the checks and is refused with a message.

use super::xml::hash_id;
use crate::declaration::variables::ModelDeclaration;
use serde::{de::DeserializeOwned, Serialize};

const MAGIC: &[u8; 8] = b"PNEUROB\0";
/// Version 3: the payload is postcard (versions 1 and 2 were bincode 1.x, which is no longer
/// maintained); version 4 adds the interface (Model Exchange) and its states; version 5 the
/// fixed-step integrator of the closed loop and the steady Kalman gain; version 6 the rotation
/// of the plant's kept evaluation; version 7 the earliest time a Model Exchange importer may set,
/// and the model fingerprint of both standards where the FMI 2.0 GUID was.
/// States of older versions are refused with a message naming both versions.
pub const FORMAT_VERSION: u32 = 7;

/// The model a state belongs to, the same in both standards (a state saved through FMI 2.0
/// restores through FMI 3.0): the hash of the model's declaration (identifier, every
/// variable's name, type, causality, variability, start and bounds).
pub fn fingerprint(decl: &ModelDeclaration) -> String {
    hash_id(&format!("{}\n{:?}", decl.info.model_identifier, decl.variables))
}

pub fn serialize<T: Serialize>(decl: &ModelDeclaration, value: &T) -> Result<Vec<u8>, String> {
    let payload = postcard::to_allocvec(value).map_err(|e| format!("cannot serialise the FMU state: {e}"))?;
    let g = fingerprint(decl);
    let mut out = Vec::with_capacity(payload.len() + 64);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(g.len() as u16).to_le_bytes());
    out.extend_from_slice(g.as_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    Ok(out)
}

struct Reader<'a> {
    bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        if self.bytes.len() < n {
            return Err(format!("serialised FMU state is truncated (in the {what})"));
        }
        let (head, tail) = self.bytes.split_at(n);
        self.bytes = tail;
        Ok(head)
    }
}

pub fn deserialize<T: DeserializeOwned>(decl: &ModelDeclaration, bytes: &[u8]) -> Result<T, String> {
    let mut r = Reader { bytes };
    if r.take(8, "header")? != MAGIC {
        return Err("the data is not a serialised FMU state of this library (bad magic)".into());
    }
    let version = u32::from_le_bytes(r.take(4, "header")?.try_into().unwrap_or_default());
    if version != FORMAT_VERSION {
        return Err(format!(
            "serialised FMU state has format version {version}, this FMU reads {FORMAT_VERSION}"
        ));
    }
    let glen = u16::from_le_bytes(r.take(2, "header")?.try_into().unwrap_or_default()) as usize;
    let their_guid = r.take(glen, "model fingerprint")?;
    let ours = fingerprint(decl);
    if their_guid != ours.as_bytes() {
        return Err(format!(
            "serialised FMU state belongs to model {} but this instance is {} ({})",
            String::from_utf8_lossy(their_guid),
            decl.info.model_identifier,
            ours
        ));
    }
    let len = u64::from_le_bytes(r.take(8, "header")?.try_into().unwrap_or_default());
    let crc = u32::from_le_bytes(r.take(4, "header")?.try_into().unwrap_or_default());
    if len != r.bytes.len() as u64 {
        return Err(format!(
            "serialised FMU state should carry {len} payload bytes but has {}",
            r.bytes.len()
        ));
    }
    let payload = r.bytes;
    if crc32fast::hash(payload) != crc {
        return Err("serialised FMU state is corrupted (checksum mismatch)".into());
    }
    let (value, rest) =
        postcard::take_from_bytes(payload).map_err(|e| format!("serialised FMU state cannot be decoded: {e}"))?;
    if !rest.is_empty() {
        return Err(format!("serialised FMU state has {} bytes after its end", rest.len()));
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, serde::Deserialize)]
    struct Payload {
        time: f64,
        flags: Vec<bool>,
    }

    fn sample() -> Payload {
        Payload {
            time: 0.125,
            flags: vec![true, false],
        }
    }

    #[test]
    fn round_trips_and_refuses_states_of_the_bincode_formats() {
        let decl = crate::exported_models()[0].declaration;
        let bytes = serialize(decl, &sample()).unwrap();
        assert_eq!(deserialize::<Payload>(decl, &bytes).unwrap(), sample());
        // A state written by an FMU of an older format version (1, 2: bincode payload; 3: no
        // interface; 4: no fixed-step integrator or steady Kalman gain; 5: no rotation in the
        // plant's kept evaluation; 6: no earliest settable time): same header, older version
        // number. It must be refused by its version, before its payload is looked at.
        for old in [1u32, 2, 3, 4, 5, 6] {
            let mut legacy = bytes.clone();
            legacy[8..12].copy_from_slice(&old.to_le_bytes());
            let e = deserialize::<Payload>(decl, &legacy).unwrap_err();
            assert_eq!(
                e,
                format!("serialised FMU state has format version {old}, this FMU reads 7")
            );
        }
    }

    #[test]
    fn trailing_bytes_inside_a_checksummed_payload_are_refused() {
        let decl = crate::exported_models()[0].declaration;
        let mut bytes = serialize(decl, &sample()).unwrap();
        // Append a byte to the payload and fix up its length and checksum: only the decoder
        // can notice.
        bytes.push(0);
        let header = 8 + 4 + 2 + fingerprint(decl).len();
        let payload_len = (bytes.len() - header - 12) as u64;
        bytes[header..header + 8].copy_from_slice(&payload_len.to_le_bytes());
        let crc = crc32fast::hash(&bytes[header + 12..]);
        bytes[header + 8..header + 12].copy_from_slice(&crc.to_le_bytes());
        let e = deserialize::<Payload>(decl, &bytes).unwrap_err();
        assert_eq!(e, "serialised FMU state has 1 bytes after its end");
    }
}
