//! FMU state: a full copy of an instance's simulation state, and its serialized form.
//!
//! Serialized layout (little endian):
//! `b"PNFS"` | format version (u16) | GUID length (u16) | GUID bytes | payload length (u64)
//! | payload (postcard) | CRC-32 of everything before it (u32).
//! A buffer is only decoded after its magic, version, GUID, length and checksum match,
//! so a truncated, corrupted or foreign buffer is refused rather than read.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::state_machine::State;
use crate::values::Values;

const MAGIC: &[u8; 4] = b"PNFS";
/// Versions the whole buffer, the model's payload included: raise it whenever the layout
/// of a snapshot or of a model's serialized state changes, so an older buffer is refused
/// by its version rather than misread. 2: the plant no longer stores its constants, and
/// keys its derivative cache on its discrete state. 3: the controller remembers whether it
/// warned about a communication step longer than its largest safe one. 4: the plant's
/// friction state and derivative-cache key hold the time of the latest reversal (the
/// relaxing C_FV). 5: the controller's scheme-4 planner holds its state by phase
/// (tracking, identification, landing, corrections, balancer). 6: the planner holds its
/// measured command latency (estimate, readings, expected kinks). 7: scheme 4's actuator model
/// is stored as its parameters (no derived constants) and its valve account as the
/// plant's delay lines (the `pneumatics` crate).
pub const FORMAT_VERSION: u16 = 7;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Snapshot<M> {
    pub state: State,
    pub values: Values,
    pub model: Option<M>,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub outputs_fresh: bool,
}

/// A snapshot handed out to the importer as an opaque `fmi2FMUstate`.
pub struct StoredState<M> {
    pub snapshot: Snapshot<M>,
    /// Bytes computed by `fmi2SerializedFMUstateSize`, reused by `fmi2SerializeFMUstate`.
    pub serialized: Option<Vec<u8>>,
}

pub fn serialize<M: Serialize>(snapshot: &Snapshot<M>, guid: &str) -> Result<Vec<u8>, String> {
    let payload = postcard::to_stdvec(snapshot).map_err(|e| format!("cannot serialize the FMU state: {e}"))?;
    let guid = guid.as_bytes();
    let mut out = Vec::with_capacity(4 + 2 + 2 + guid.len() + 8 + payload.len() + 4);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(guid.len() as u16).to_le_bytes());
    out.extend_from_slice(guid);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    Ok(out)
}

fn take<'a>(bytes: &mut &'a [u8], n: usize, what: &str) -> Result<&'a [u8], String> {
    if bytes.len() < n {
        return Err(format!("serialized FMU state is truncated (missing {what})"));
    }
    let (head, tail) = bytes.split_at(n);
    *bytes = tail;
    Ok(head)
}

pub fn deserialize<M: DeserializeOwned>(buffer: &[u8], guid: &str) -> Result<Snapshot<M>, String> {
    let mut rest = buffer;
    if take(&mut rest, 4, "magic")? != MAGIC {
        return Err("buffer is not a serialized FMU state of this project (bad magic)".into());
    }
    let version = u16::from_le_bytes(take(&mut rest, 2, "version")?.try_into().unwrap());
    if version != FORMAT_VERSION {
        return Err(format!("serialized FMU state has format version {version}, this FMU reads {FORMAT_VERSION}"));
    }
    let guid_len = u16::from_le_bytes(take(&mut rest, 2, "GUID length")?.try_into().unwrap()) as usize;
    let their_guid = take(&mut rest, guid_len, "GUID")?;
    if their_guid != guid.as_bytes() {
        return Err(format!(
            "serialized FMU state belongs to another FMU (GUID {}, expected {guid})",
            String::from_utf8_lossy(their_guid)
        ));
    }
    let payload_len = u64::from_le_bytes(take(&mut rest, 8, "payload length")?.try_into().unwrap());
    if payload_len > rest.len() as u64 {
        return Err("serialized FMU state is truncated (payload)".into());
    }
    let payload = take(&mut rest, payload_len as usize, "payload")?;
    let checked_len = buffer.len() - rest.len();
    let crc = u32::from_le_bytes(take(&mut rest, 4, "checksum")?.try_into().unwrap());
    if !rest.is_empty() {
        return Err(format!("serialized FMU state has {} trailing bytes", rest.len()));
    }
    if crc32fast::hash(&buffer[..checked_len]) != crc {
        return Err("serialized FMU state is corrupted (checksum mismatch)".into());
    }
    postcard::from_bytes(payload).map_err(|e| format!("serialized FMU state cannot be decoded: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_description::Value;

    fn sample() -> Snapshot<(f64, u32)> {
        let info = model_description::ModelInfo {
            model_name: "S".into(),
            model_identifier: "S".into(),
            description: "s".into(),
            version: "1".into(),
            publisher: model_description::PROJECT,
            variables: vec![model_description::Variable::real(0, "x", "x").parameter().start_real(1.5)],
            default_experiment: model_description::DefaultExperiment {
                start_time: 0.0,
                stop_time: 1.0,
                step_size: 1e-3,
            },
            documentation: vec![],
            generation_date_and_time: None,
        };
        let mut values = Values::from_start(&info);
        values.put(0, Value::Real(0.1 + 0.2));
        Snapshot {
            state: State::StepComplete,
            values,
            model: Some((f64::MIN_POSITIVE, 7)),
            time: 0.123,
            start_time: 0.0,
            stop_time: None,
            outputs_fresh: true,
        }
    }

    #[test]
    fn round_trip_is_bitwise() {
        let bytes = serialize(&sample(), "{g}").unwrap();
        let back: Snapshot<(f64, u32)> = deserialize(&bytes, "{g}").unwrap();
        assert_eq!(back.values, sample().values);
        assert_eq!(back.model.unwrap().0.to_bits(), f64::MIN_POSITIVE.to_bits());
        assert_eq!(back.time.to_bits(), 0.123f64.to_bits());
    }

    #[test]
    fn refuses_truncated_corrupted_and_foreign() {
        let bytes = serialize(&sample(), "{g}").unwrap();
        for n in 0..bytes.len() {
            assert!(deserialize::<(f64, u32)>(&bytes[..n], "{g}").is_err(), "truncated to {n} accepted");
        }
        for i in 0..bytes.len() {
            let mut bad = bytes.clone();
            bad[i] ^= 0x40;
            assert!(deserialize::<(f64, u32)>(&bad, "{g}").is_err(), "flipped byte {i} accepted");
        }
        assert!(deserialize::<(f64, u32)>(&bytes, "{other}").unwrap_err().contains("another FMU"));
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(deserialize::<(f64, u32)>(&longer, "{g}").is_err());
    }
}
