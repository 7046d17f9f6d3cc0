//! After initialisation, fmi2DoStep, fmi2GetReal and fmi2SetReal allocate no heap memory:
//! counted by a global allocator that wraps the system one.

mod common;

use common::Fmu;
use pneumatic_robot::fmi2::types::fmi2Status::fmi2OK;
use pneumatic_robot::models::closed_loop::ClosedLoopModel;
use pneumatic_robot::models::controller::ControllerModel;
use pneumatic_robot::models::plant::PlantModel;
use pneumatic_robot::models::variables::Causality;
use pneumatic_robot::models::CoSimModel;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// Allocations made by this thread while counting is on (tests run in parallel threads).
    static ALLOCATIONS: Cell<Option<usize>> = const { Cell::new(None) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|a| a.set(a.get().map(|n| n + 1)));
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|a| a.set(a.get().map(|n| n + 1)));
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations_in(f: impl FnOnce()) -> usize {
    ALLOCATIONS.with(|a| a.set(Some(0)));
    f();
    ALLOCATIONS.with(|a| a.replace(None)).unwrap_or(0)
}

fn steady_state_calls(fmu: &Fmu, inputs: &[u32], step: f64, warm_up: usize, counted: usize) -> usize {
    let outputs: Vec<u32> = fmu
        .decl
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.value_reference)
        .collect();
    let values = std::cell::RefCell::new(vec![0.0; outputs.len()]);
    let input_values = vec![1e-4; inputs.len()];
    let cycle = |k: usize| {
        assert_eq!(fmu.set_reals(inputs, &input_values), fmi2OK);
        assert_eq!(fmu.step(k as f64 * step, step), fmi2OK);
        assert_eq!(fmu.get_reals(&outputs, &mut values.borrow_mut()), fmi2OK);
    };
    // Past the start, where conditions (saturation, force floor) start and end and are logged.
    for k in 0..warm_up {
        cycle(k);
    }
    allocations_in(|| {
        for k in warm_up..warm_up + counted {
            cycle(k);
        }
    })
}

#[test]
fn the_plant_step_get_and_set_allocate_nothing() {
    let fmu = Fmu::new(PlantModel::declaration());
    fmu.init(&[]);
    let inputs = [fmu.vr("mdot[1]"), fmu.vr("mdot[2]"), fmu.vr("mdot[3]")];
    assert_eq!(steady_state_calls(&fmu, &inputs, 1e-3, 10, 500), 0);
}

#[test]
fn the_closed_loop_step_get_and_set_allocate_nothing() {
    let fmu = Fmu::new(ClosedLoopModel::declaration());
    fmu.init(&[]);
    let inputs = [fmu.vr("phi_ref[1]"), fmu.vr("phi_ref[2]")];
    assert_eq!(steady_state_calls(&fmu, &inputs, 1e-3, 1000, 500), 0);
}

#[test]
fn the_controller_step_get_and_set_allocate_nothing() {
    let fmu = Fmu::new(ControllerModel::declaration());
    fmu.init(&[]);
    let inputs = [
        fmu.vr("dX10_meas"),
        fmu.vr("dX11_meas"),
        fmu.vr("p_meas[1]"),
        fmu.vr("p_meas[2]"),
        fmu.vr("p_meas[3]"),
    ];
    // Sensor inputs held at a plausible operating point: 4.45 bar in every muscle.
    let p = [4.45e5; 3];
    assert_eq!(fmu.set_reals(&inputs[2..], &p), fmi2OK);
    assert_eq!(steady_state_calls(&fmu, &inputs[..2], 1e-4, 2000, 500), 0);
}

#[test]
fn the_counter_sees_allocations() {
    assert_eq!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))), 1);
}
