//! FMU states of all three FMUs, with sensor noise on (the default): get/set/free and
//! serialize/deserialize continue bit-identically (every Real, Integer and Boolean over several
//! steps, including the noise generator and the delay line); the serialized form carries the
//! format version, the model's fingerprint (the same in both standards) and a CRC-32; truncated, corrupted, random or foreign data
//! is refused with fmi2Error and a message; fmi2Reset gives exactly a fresh instance.

mod fmi2_common;

use fmi2_common::{drive_inputs, Fmu, Rng};
use pneumatic_robot::declaration::variables::ModelDeclaration;
use pneumatic_robot::fmi::serialization::{fingerprint, FORMAT_VERSION};
use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi2::model_description::guid;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::all_declarations;

const H: f64 = 1e-3;

/// Runs `n` steps from step index `k0`, recording all values (as bits) after each.
fn record(fmu: &Fmu, k0: usize, n: usize) -> Vec<Vec<u64>> {
    (k0..k0 + n)
        .map(|k| {
            drive_inputs(fmu, k);
            assert_eq!(fmu.step(k as f64 * H, H), fmi2OK, "{:?}", fmu.errors());
            fmu.try_all_values()
                .expect("values")
                .iter()
                .map(|x| x.to_bits())
                .collect()
        })
        .collect()
}

fn prepared(decl: &'static ModelDeclaration) -> Fmu {
    let fmu = Fmu::new(decl);
    fmu.init_default();
    fmi2_common::assert_noise_on_by_default(decl);
    record(&fmu, 0, 30);
    fmu
}

#[test]
fn restored_and_deserialized_states_continue_bit_identically() {
    for decl in all_declarations() {
        let id = decl.info.model_identifier;
        let fmu = prepared(decl);
        let mut state = fmu.get_state();
        let bytes = fmu.serialize(state);
        let reference = record(&fmu, 30, 40);

        assert_eq!(fmu.set_state(state), fmi2OK);
        assert_eq!(record(&fmu, 30, 40), reference, "{id}: restored state");

        // a second fmi2GetFMUstate into the same variable overwrites it in place
        let mut scratch = fmu.get_state();
        let first = scratch;
        assert_eq!(fmu.get_state_into(&mut scratch), fmi2OK);
        assert_eq!(scratch, first);
        assert_eq!(fmu.free_state(&mut scratch), fmi2OK);

        // deserialized into a fresh instance that was never initialised
        let other = Fmu::new(decl);
        let restored = other.restore(&bytes);
        assert_eq!(
            record(&other, 30, 40),
            reference,
            "{id}: deserialized into another instance"
        );

        // deserialized with *FMUstate holding one of our states: *FMUstate is an output of
        // fmi2DeSerializeFMUstate and may be uninitialised, so it is not read; the result is a
        // new state and the one it held stays valid (and must still be freed by the importer)
        let mut reused = fmu.get_state();
        let before = reused;
        assert_eq!(fmu.deserialize_into(&bytes, &mut reused), fmi2OK);
        assert_ne!(reused, before, "{id}: a new state is returned");
        assert_eq!(fmu.set_state(reused), fmi2OK);
        assert_eq!(
            record(&fmu, 30, 40),
            reference,
            "{id}: deserialized next to an existing state"
        );
        let mut held = before;
        assert_eq!(
            fmu.free_state(&mut held),
            fmi2OK,
            "{id}: the state *FMUstate held stays ours"
        );

        // serializing the deserialized state gives the same bytes
        assert_eq!(other.serialize(restored), bytes, "{id}: serialization is canonical");

        // states survive fmi2Reset
        assert_eq!(fmu.reset(), fmi2OK);
        assert_eq!(fmu.set_state(state), fmi2OK);
        assert_eq!(record(&fmu, 30, 40), reference, "{id}: state restored after fmi2Reset");

        // freeing: *FMUstate becomes NULL, freeing NULL does nothing, a stale pointer is refused
        let stale = state;
        assert_eq!(fmu.free_state(&mut state), fmi2OK);
        assert!(state.is_null());
        assert_eq!(fmu.free_state(&mut state), fmi2OK);
        assert_eq!(fmu.set_state(stale), fmi2Error);
        assert!(
            fmu.last_error().contains("not a state of this instance"),
            "{}",
            fmu.last_error()
        );
        // and another instance's state is not ours
        let mut s = reused;
        assert_eq!(other.free_state(&mut s), fmi2Error);
        println!(
            "{id}: {} serialized bytes, 40 steps x {} values bit-identical",
            bytes.len(),
            reference[0].len()
        );
    }
}

#[test]
fn the_serialized_form_carries_version_fingerprint_and_checksum() {
    for decl in all_declarations() {
        let fmu = prepared(decl);
        let bytes = fmu.serialize(fmu.get_state());
        assert_eq!(&bytes[0..8], b"PNEUROB\0");
        assert_eq!(u32::from_le_bytes(bytes[8..12].try_into().unwrap()), FORMAT_VERSION);
        let glen = u16::from_le_bytes(bytes[12..14].try_into().unwrap()) as usize;
        // The model's fingerprint, the same for both standards (not the FMI 2 GUID).
        let g = fingerprint(decl);
        assert_eq!(&bytes[14..14 + glen], g.as_bytes());
        assert_ne!(g, guid(decl));
        let at = 14 + glen;
        let len = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
        let crc = u32::from_le_bytes(bytes[at + 8..at + 12].try_into().unwrap());
        let payload = &bytes[at + 12..];
        assert_eq!(payload.len(), len);
        assert_eq!(crc32fast::hash(payload), crc);
    }
}

/// Deserializing `data` must fail with fmi2Error and a new message; returns the message.
fn refused(fmu: &Fmu, data: &[u8], ctx: &str) -> String {
    let before = fmu.errors().len();
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    let status = fmu.deserialize_into(data, &mut s);
    assert_eq!(status, fmi2Error, "{ctx}");
    assert!(s.is_null(), "{ctx}: no state handed out");
    let errors = fmu.errors();
    assert_eq!(errors.len(), before + 1, "{ctx}: one message");
    let m = errors.last().unwrap().clone();
    assert!(m.starts_with("fmi2DeSerializeFMUstate: "), "{ctx}: {m}");
    m
}

#[test]
fn truncated_corrupted_random_and_foreign_data_is_refused() {
    let mut rng = Rng::new(17);
    let mut cases = 0;
    let serialized: Vec<(&ModelDeclaration, Vec<u8>)> = all_declarations()
        .into_iter()
        .map(|d| {
            let f = prepared(d);
            let b = f.serialize(f.get_state());
            (d, b)
        })
        .collect();
    for (decl, bytes) in &serialized {
        let id = decl.info.model_identifier;
        // The refusals happen in the error state too (deserialising is allowed there).
        let fmu = prepared(decl);
        let size = bytes.len();
        let step = (size / 150).max(1);
        let lengths = (0..64.min(size))
            .chain((64..size).step_by(step))
            .chain(size.saturating_sub(16)..size);
        for len in lengths {
            let m = refused(&fmu, &bytes[..len], &format!("{id} truncated to {len} of {size}"));
            assert!(
                m.contains("truncated") || m.contains("should carry") || m.contains("bad magic"),
                "{id} truncated to {len}: {m}"
            );
            cases += 1;
        }
        // one extra byte is refused as well
        let mut longer = bytes.clone();
        longer.push(0);
        refused(&fmu, &longer, &format!("{id} one byte too long"));
        // every header byte, and many payload positions, flipped
        let header = 14 + u16::from_le_bytes(bytes[12..14].try_into().unwrap()) as usize + 12;
        let positions = (0..header).chain((header..size).step_by((size / 300).max(1)));
        for k in positions {
            for mask in [0x01u8, 0xFF] {
                let mut corrupted = bytes.clone();
                corrupted[k] ^= mask;
                refused(&fmu, &corrupted, &format!("{id} byte {k} ^ {mask:#x}"));
                cases += 1;
            }
        }
        // random data, also behind a valid header prefix
        for _ in 0..100 {
            let n = rng.below(2 * size);
            let mut junk: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
            if rng.chance(0.5) && n > header {
                junk[..header].copy_from_slice(&bytes[..header]);
            }
            refused(&fmu, &junk, &format!("{id} {n} random bytes"));
            cases += 1;
        }
        // a well-formed state (valid checksum) claiming an instance state that no saved state can
        // have: the snapshot's first field is the state-machine state (bincode: u32 variant index)
        for variant in [3u32, 4, 5, 8, 200] {
            let mut crafted = bytes.clone();
            crafted[header..header + 4].copy_from_slice(&variant.to_le_bytes());
            let crc = crc32fast::hash(&crafted[header..]);
            crafted[header - 4..header].copy_from_slice(&crc.to_le_bytes());
            let m = refused(&fmu, &crafted, &format!("{id} crafted state variant {variant}"));
            assert!(
                m.contains("no saved state can have") || m.contains("cannot be decoded"),
                "{m}"
            );
            cases += 1;
        }
        // a NULL buffer with a size, and a NULL FMUstate pointer
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: a live instance; the NULL pointers are what is tested (the FMU checks them
        // before any access), the other pointers are valid (`size` is the length of `bytes`).
        unsafe {
            assert_eq!(
                fmi2DeSerializeFMUstate(fmu.c(), std::ptr::null(), 10, &mut s),
                fmi2Error
            );
            assert_eq!(
                fmi2DeSerializeFMUstate(fmu.c(), bytes.as_ptr() as *const fmi2Byte, size, std::ptr::null_mut()),
                fmi2Error
            );
        }
        // the instance still works after all this: the valid bytes are accepted and run
        let (status, s) = fmu.deserialize(bytes);
        assert_eq!(status, fmi2OK);
        assert_eq!(fmu.set_state(s), fmi2OK);
        record(&fmu, 30, 3);
    }
    // foreign: every FMU's state into every other FMU
    for (decl, _) in &serialized {
        let fmu = Fmu::new(decl);
        for (other, bytes) in &serialized {
            if other.info.model_identifier == decl.info.model_identifier {
                continue;
            }
            let ctx = format!(
                "{} state into {}",
                other.info.model_identifier, decl.info.model_identifier
            );
            let m = refused(&fmu, bytes, &ctx);
            assert!(m.contains("belongs to model"), "{ctx}: {m}");
            cases += 1;
        }
    }
    println!("serialized-state refusals: {cases} cases, all fmi2Error with a message");
}

#[test]
fn reset_gives_exactly_a_fresh_instance() {
    for decl in all_declarations() {
        let id = decl.info.model_identifier;
        let fresh = {
            let f = Fmu::new(decl);
            f.init_default();
            record(&f, 0, 30)
        };
        let fmu = Fmu::new(decl);
        // change a fixed parameter, run, terminate, reset: everything is back at its start value
        if decl.by_name("plant.noise.seed").is_some() {
            fmu.set_any("plant.noise.seed", 7.0);
        }
        fmu.init_default();
        let changed = record(&fmu, 0, 30);
        assert_eq!(fmu.terminate(), fmi2OK);
        assert_eq!(fmu.reset(), fmi2OK);
        fmu.init_default();
        assert_eq!(record(&fmu, 0, 30), fresh, "{id}: reset after terminate");
        if decl.by_name("plant.noise.seed").is_some() {
            assert_ne!(changed, fresh, "{id}: the seed mattered");
        }
        // reset from the error state, and from initialisation mode
        assert_eq!(fmu.step(99.0, H), fmi2Error);
        assert_eq!(fmu.reset(), fmi2OK);
        assert_eq!(fmu.setup_experiment(None, 0.0, None), fmi2OK);
        assert_eq!(fmu.enter_initialization_mode(), fmi2OK);
        assert_eq!(fmu.reset(), fmi2OK);
        fmu.init_default();
        assert_eq!(record(&fmu, 0, 30), fresh, "{id}: reset after an error");
    }
}
