//! The FMU-state functions at the C boundary, the same in both standards: the importer's
//! pointers checked and written, the work done by the instance's state pool. Each boundary
//! names its functions and their pointer arguments (FMI 2.0 `FMUstate`, FMI 3.0 `FMUState`).

use super::c_boundary::{check_array, slice};
use super::instance::FmuInstance;
use std::ffi::c_void;

/// Get: `*state` on entry is NULL for a new state or a state of this instance to overwrite;
/// on return, the saved state.
///
/// # Safety
/// `state` is NULL or points to a readable and writable state pointer.
pub unsafe fn get(inst: &mut dyn FmuInstance, state: *mut *mut c_void, name: &str) -> Result<(), String> {
    let existing = *non_null(state, name)?;
    *state = inst.get_fmu_state(existing)?;
    Ok(())
}

/// Free: `*state` is freed and set to NULL; freeing NULL is allowed and does nothing.
///
/// # Safety
/// As for [`get`].
pub unsafe fn free(inst: &mut dyn FmuInstance, state: *mut *mut c_void, name: &str) -> Result<(), String> {
    let existing = *non_null(state, name)?;
    if !existing.is_null() {
        inst.free_fmu_state(existing)?;
        *state = std::ptr::null_mut();
    }
    Ok(())
}

/// The size of `state` serialised, written to `*size`.
///
/// # Safety
/// `size` is NULL or points to a writable `usize`.
pub unsafe fn serialized_size(inst: &mut dyn FmuInstance, state: *mut c_void, size: *mut usize) -> Result<(), String> {
    let size = non_null(size, "size")?;
    *size = inst.serialize_fmu_state(state)?.len();
    Ok(())
}

/// `state` serialised into the importer's `buffer` of `size` bytes.
///
/// # Safety
/// `buffer` is NULL or points to `size` writable bytes.
pub unsafe fn serialize(
    inst: &mut dyn FmuInstance,
    state: *mut c_void,
    buffer: *mut u8,
    size: usize,
) -> Result<(), String> {
    let bytes = inst.serialize_fmu_state(state)?;
    if size < bytes.len() {
        return Err(format!(
            "the buffer holds {size} bytes but the state needs {}",
            bytes.len()
        ));
    }
    check_array(buffer.cast_const(), bytes.len(), "serializedState")?;
    // SAFETY: the importer's buffer holds `size >= bytes.len()` bytes; our Vec cannot overlap it.
    std::ptr::copy_nonoverlapping(bytes.as_ptr(), buffer, bytes.len());
    Ok(())
}

/// A new state of this instance from the importer's `size` bytes, written to `*state` (an
/// output only: it may be uninitialised on entry).
///
/// # Safety
/// `bytes` is NULL or points to `size` readable bytes; `state` is NULL or writable.
pub unsafe fn deserialize(
    inst: &mut dyn FmuInstance,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
    name: &str,
) -> Result<(), String> {
    let state = non_null(state, name)?;
    let bytes = slice(bytes, size, "serializedState")?;
    state.write(inst.deserialize_fmu_state(bytes)?);
    Ok(())
}

/// `p`, or an error naming it when it is NULL.
fn non_null<T>(p: *mut T, name: &str) -> Result<*mut T, String> {
    if p.is_null() {
        Err(format!("{name} is NULL"))
    } else {
        Ok(p)
    }
}
