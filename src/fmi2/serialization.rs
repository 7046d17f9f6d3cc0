//! The serialised form of an FMU state:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `PNEUROB\0` |
//! | 4 | format version, little endian |
//! | 2 + n | length and bytes of the model's GUID |
//! | 8 | payload length |
//! | 4 | CRC-32 of the payload |
//! | … | payload: the snapshot, bincode with fixed-width integers |
//!
//! Truncated, corrupted or foreign data fails one of the checks and is refused with a message.

use crate::models::model_description::guid;
use crate::models::variables::ModelDeclaration;
use bincode::Options;
use serde::{de::DeserializeOwned, Serialize};

const MAGIC: &[u8; 8] = b"PNEUROB\0";
/// Version 2: the instance no longer keeps a pending-tunables flag (tunables apply when set).
pub const FORMAT_VERSION: u32 = 2;

fn options() -> impl Options {
    bincode::DefaultOptions::new()
        .with_fixint_encoding()
        .with_little_endian()
}

pub fn serialize<T: Serialize>(decl: &ModelDeclaration, value: &T) -> Result<Vec<u8>, String> {
    let payload = options()
        .serialize(value)
        .map_err(|e| format!("cannot serialise the FMU state: {e}"))?;
    let g = guid(decl);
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
    let their_guid = r.take(glen, "GUID")?;
    let ours = guid(decl);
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
    options()
        .with_limit(len)
        .deserialize(payload)
        .map_err(|e| format!("serialised FMU state cannot be decoded: {e}"))
}
