//! After initialisation, fmi2DoStep, fmi2GetReal and fmi2SetReal allocate no heap memory, nor
//! do the Model Exchange calls of a solver's step (fmi2SetTime, fmi2SetContinuousStates,
//! fmi2GetDerivatives, fmi2GetEventIndicators, fmi2CompletedIntegratorStep) and of an event
//! (fmi2EnterEventMode, fmi2NewDiscreteStates, fmi2EnterContinuousTimeMode): counted by a
//! global allocator that wraps the system one.

mod fmi2_common;

use fmi2_common::Fmu;
use pneumatic_robot::declaration::variables::Causality;
use pneumatic_robot::fmi::FmuModel;
use pneumatic_robot::fmi2::types::fmi2Status::fmi2OK;
use pneumatic_robot::models::closed_loop::ClosedLoopModel;
use pneumatic_robot::models::controller::ControllerModel;
use pneumatic_robot::models::plant::PlantModel;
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

/// Allocations in `counted` calls of `cycle` (with the call index) after `warm_up` uncounted
/// ones: past the start, where conditions (saturation, force floor) start and end and are
/// logged.
fn allocations_after_warm_up(cycle: impl Fn(usize), warm_up: usize, counted: usize) -> usize {
    for k in 0..warm_up {
        cycle(k);
    }
    allocations_in(|| {
        for k in warm_up..warm_up + counted {
            cycle(k);
        }
    })
}

fn steady_state_calls(fmu: &Fmu, inputs: &[u32], step: f64, warm_up: usize, counted: usize) -> usize {
    let outputs = fmu.vrs_where(|v| v.causality == Causality::Output);
    let values = std::cell::RefCell::new(vec![0.0; outputs.len()]);
    let input_values = vec![1e-4; inputs.len()];
    let cycle = |k: usize| {
        assert_eq!(fmu.set_reals(inputs, &input_values), fmi2OK);
        assert_eq!(fmu.step(k as f64 * step, step), fmi2OK);
        assert_eq!(fmu.get_reals(&outputs, &mut values.borrow_mut()), fmi2OK);
    };
    allocations_after_warm_up(cycle, warm_up, counted)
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

/// A Model Exchange instance driven like a solver with explicit Euler steps of `h` (time events
/// every step for the sampled parts), with the inputs set in event mode: allocations in
/// `counted` steps after `warm_up`.
fn me_steady_state_calls(fmu: &Fmu, inputs: &[u32], h: f64, warm_up: usize, counted: usize) -> usize {
    let (nx, ni) = (fmu.nx(), fmu.ni());
    let x = std::cell::RefCell::new(vec![0.0; nx]);
    let dx = std::cell::RefCell::new(vec![0.0; nx]);
    let z = std::cell::RefCell::new(vec![0.0; ni]);
    let outputs = fmu.vrs_where(|v| v.causality == Causality::Output);
    let values = std::cell::RefCell::new(vec![0.0; outputs.len()]);
    let input_values = vec![1e-4; inputs.len()];
    assert_eq!(fmu.get_continuous_states(&mut x.borrow_mut()), fmi2OK);
    let cycle = |k: usize| {
        let (mut x, mut dx, mut z) = (x.borrow_mut(), dx.borrow_mut(), z.borrow_mut());
        // continuous-time mode: one Euler step to t_(k+1)
        assert_eq!(fmu.set_time(k as f64 * h), fmi2OK);
        assert_eq!(fmu.set_continuous_states(&x), fmi2OK);
        assert_eq!(fmu.get_derivatives(&mut dx), fmi2OK);
        for i in 0..nx {
            x[i] += h * dx[i];
        }
        assert_eq!(fmu.set_time((k + 1) as f64 * h), fmi2OK);
        assert_eq!(fmu.set_continuous_states(&x), fmi2OK);
        assert_eq!(fmu.get_event_indicators(&mut z), fmi2OK);
        assert_eq!(fmu.completed_integrator_step().0, fmi2OK);
        // the time event at t_(k+1)
        assert_eq!(fmu.enter_event_mode(), fmi2OK);
        assert_eq!(fmu.set_reals(inputs, &input_values), fmi2OK);
        let (status, info) = fmu.new_discrete_states();
        assert_eq!(status, fmi2OK);
        assert_eq!(info.newDiscreteStatesNeeded, 0);
        assert_eq!(fmu.enter_continuous_time_mode(), fmi2OK);
        assert_eq!(fmu.get_reals(&outputs, &mut values.borrow_mut()), fmi2OK);
    };
    allocations_after_warm_up(cycle, warm_up, counted)
}

fn me_instance(decl: &'static pneumatic_robot::declaration::variables::ModelDeclaration) -> Fmu {
    let fmu = Fmu::new_me(decl);
    fmu.init(&[]);
    let (status, _) = fmu.new_discrete_states();
    assert_eq!(status, fmi2OK);
    assert_eq!(fmu.enter_continuous_time_mode(), fmi2OK);
    fmu
}

#[test]
fn the_model_exchange_calls_allocate_nothing() {
    // Steps of the sample periods (1e-4 s: plant.sensor.Ts and ctrl.Ts), so every step ends
    // at a time event.
    let plant = me_instance(PlantModel::declaration());
    let inputs = [plant.vr("mdot[1]"), plant.vr("mdot[2]"), plant.vr("mdot[3]")];
    assert_eq!(me_steady_state_calls(&plant, &inputs, 1e-4, 50, 500), 0, "plant");
    let closed_loop = me_instance(ClosedLoopModel::declaration());
    let inputs = [closed_loop.vr("phi_ref[1]"), closed_loop.vr("phi_ref[2]")];
    assert_eq!(
        me_steady_state_calls(&closed_loop, &inputs, 1e-4, 1000, 500),
        0,
        "closed loop"
    );
    let controller = me_instance(ControllerModel::declaration());
    let p = [
        controller.vr("p_meas[1]"),
        controller.vr("p_meas[2]"),
        controller.vr("p_meas[3]"),
    ];
    assert_eq!(controller.enter_event_mode(), fmi2OK);
    assert_eq!(controller.set_reals(&p, &[4.45e5; 3]), fmi2OK);
    assert_eq!(controller.new_discrete_states().0, fmi2OK);
    assert_eq!(controller.enter_continuous_time_mode(), fmi2OK);
    let inputs = [controller.vr("dX10_meas"), controller.vr("dX11_meas")];
    assert_eq!(
        me_steady_state_calls(&controller, &inputs, 1e-4, 2000, 500),
        0,
        "controller"
    );
}

#[test]
fn the_counter_sees_allocations() {
    assert_eq!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))), 1);
}
