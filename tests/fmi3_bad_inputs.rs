//! Bad inputs to the FMI 3.0 functions (docs/model.md §7, §10): NULL arrays with counts, nValues that do
//! not match the value references, unknown value references, the wrong type, NaN and infinite
//! values, non-finite time and states, wrong nContinuousStates / nEventIndicators and NULL out
//! pointers of fmi3DoStep, fmi3UpdateDiscreteStates and fmi3CompletedIntegratorStep. Each is
//! answered with fmi3Error and a message "<function>: …" through the FMI 3 logger although
//! loggingOn is false, never a crash or a silent NaN; fmi3Reset recovers the instance.
//!
//! And: FMI 3 instances in four threads give bit-identical results to the same runs one
//! after the other.

mod fmi3_common;

use fmi3_common::{Fmu3, Kind};
use pneumatic_robot::declaration::variables::{Causality, ModelDeclaration, VarType, Variability};
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi3::exports::*;
use pneumatic_robot::fmi3::types::fmi3Status::*;
use pneumatic_robot::fmi3::types::*;
use pneumatic_robot::fmi3::variables::view;
use pneumatic_robot::models::all_declarations;
use std::ptr::{null, null_mut};

const H: f64 = 1e-3;

/// A fresh instance of `kind` ready for the call: Step Mode (CS) or Continuous-Time Mode (ME),
/// after one step.
fn ready(decl: &'static ModelDeclaration, kind: Kind) -> (Fmu3, f64) {
    let fmu = Fmu3::new(decl, kind);
    fmu.init();
    let t = if kind == Kind::ModelExchange {
        fmu.settle_events();
        0.0
    } else {
        let (status, (_, _, _, last)) = fmu.do_step(0.0, H);
        assert_eq!(status, fmi3OK);
        last
    };
    fmu.clear_log();
    (fmu, t)
}

/// The call was refused with fmi3Error and a message naming the function and containing `why`,
/// logged although loggingOn is false; the instance is in the error state and fmi3Reset
/// recovers it.
fn refused(fmu: &Fmu3, status: fmi3Status, name: &str, why: &str, ctx: &str) {
    assert_eq!(
        status,
        fmi3Error,
        "{ctx}: {name} must be refused ({:?})",
        fmu.messages()
    );
    let last = fmu.last_error();
    assert!(
        last.starts_with(&format!("{name}: ")) && last.contains(why),
        "{ctx}: {name}: message {last:?} (expected it to contain {why:?})"
    );
    assert!(
        fmu.messages().iter().any(|(s, m)| *s == fmi3Error && m == &last),
        "{ctx}: the error reached the logger with status fmi3Error"
    );
    assert_eq!(fmu.state(), Some(FmiState::Error), "{ctx}: {name}");
    assert_eq!(fmu.reset(), fmi3OK, "{ctx}: reset after {name}");
    fmu.init();
}

/// FMI 3 refuses start pressures the valves cannot reach as FMI 2 does (tests/fmi2_bad_inputs.rs):
/// fmi3ExitInitializationMode names the parameter, its value and the limit, in Co-Simulation
/// and Model Exchange, for the plant and the closed loop.
#[test]
fn start_pressures_outside_atmosphere_to_supply_are_refused() {
    let mut n = 0;
    for decl in all_declarations() {
        if view(decl).by_name("plant.p_start").is_none() {
            continue;
        }
        for kind in [Kind::CoSimulation, Kind::ModelExchange] {
            // [p_start = (2e6, 1e5, 1e5), equilibrium off]: above the supply; [F_mean = 1e6]:
            // an equilibrium at about 14,000 bar.
            for case in 0..2 {
                let fmu = Fmu3::new(decl, kind);
                assert_eq!(fmu.enter_init(), fmi3OK);
                if case == 0 {
                    let vr = fmu.vr("plant.init.equilibrium");
                    // SAFETY: one Boolean for one scalar variable.
                    assert_eq!(
                        unsafe { fmi3SetBoolean(fmu.c, &vr, 1, [fmi3False].as_ptr(), 1) },
                        fmi3OK
                    );
                    assert_eq!(fmu.set_f64(&[fmu.vr("plant.p_start")], &[2e6, 1e5, 1e5]), fmi3OK);
                } else {
                    assert_eq!(fmu.set_f64(&[fmu.vr("plant.init.F_mean")], &[1e6]), fmi3OK);
                }
                let why = ["plant.p_start[1] = 2000000 Pa", "plant.init.F_mean = 1000000 N"][case];
                let m = (fmu.exit_init(), fmu.last_error());
                assert_eq!(m.0, fmi3Error, "{why}");
                assert!(
                    m.1.starts_with("fmi3ExitInitializationMode: ")
                        && m.1.contains(why)
                        && m.1.contains("above the supply pressure plant.p_max = 800000 Pa"),
                    "{}",
                    m.1
                );
                n += 1;
            }
        }
    }
    assert_eq!(n, 8, "plant and closed loop, CS and ME, two cases");
}

/// A continuous Float64 input array and a Float64 output of the model, with their lengths; an
/// Int32 variable.
struct Vars {
    input: u32,
    n_in: usize,
    output: u32,
    n_out: usize,
    int: u32,
}

fn vars(decl: &'static ModelDeclaration) -> Vars {
    let v = view(decl);
    let input = v
        .variables
        .iter()
        .find(|a| a.causality == Causality::Input && a.variability == Variability::Continuous)
        .expect("an input");
    let output = v
        .variables
        .iter()
        .find(|a| a.causality == Causality::Output && a.var_type == VarType::Real)
        .expect("an output");
    let int = v
        .variables
        .iter()
        .find(|a| a.var_type == VarType::Integer)
        .expect("an Int32");
    Vars {
        input: input.value_reference,
        n_in: input.len(),
        output: output.value_reference,
        n_out: output.len(),
        int: int.value_reference,
    }
}

#[test]
fn value_access_errors_are_refused_and_logged() {
    for decl in all_declarations() {
        let v = vars(decl);
        for kind in [Kind::CoSimulation, Kind::ModelExchange] {
            let ctx = format!("{} {kind:?}", decl.info.model_identifier);
            let (fmu, _) = ready(decl, kind);
            let mut out = vec![0.0; v.n_out + 1];
            let good_in = vec![0.0; v.n_in];
            // SAFETY (all blocks below): a live instance; every non-NULL pointer is valid for the
            // count announced, NULL ones are what is being tested.
            unsafe {
                // NULL arrays with counts
                let s = fmi3GetFloat64(fmu.c, null(), 1, out.as_mut_ptr(), v.n_out);
                refused(&fmu, s, "fmi3GetFloat64", "valueReferences", &ctx);
                let s = fmi3GetFloat64(fmu.c, &v.output, 1, null_mut(), v.n_out);
                refused(&fmu, s, "fmi3GetFloat64", "values", &ctx);
                let s = fmi3SetFloat64(fmu.c, null(), 1, good_in.as_ptr(), v.n_in);
                refused(&fmu, s, "fmi3SetFloat64", "valueReferences", &ctx);
                let s = fmi3SetFloat64(fmu.c, &v.input, 1, null(), v.n_in);
                refused(&fmu, s, "fmi3SetFloat64", "values", &ctx);
                let s = fmi3GetInt32(fmu.c, &v.int, 1, null_mut(), 1);
                refused(&fmu, s, "fmi3GetInt32", "values", &ctx);
                let s = fmi3SetDebugLogging(fmu.c, fmi3True, 2, null());
                refused(&fmu, s, "fmi3SetDebugLogging", "categories", &ctx);
                // nValues that does not match
                let s = fmi3GetFloat64(fmu.c, &v.output, 1, out.as_mut_ptr(), v.n_out + 1);
                refused(&fmu, s, "fmi3GetFloat64", "nValues", &ctx);
                let s = fmi3SetFloat64(fmu.c, &v.input, 1, good_in.as_ptr(), v.n_in - 1);
                refused(&fmu, s, "fmi3SetFloat64", "nValues", &ctx);
                let s = fmi3GetFloat64(fmu.c, [v.output, v.output].as_ptr(), 2, out.as_mut_ptr(), v.n_out);
                refused(&fmu, s, "fmi3GetFloat64", "nValues", &ctx);
                // unknown value references
                let s = fmi3GetFloat64(fmu.c, &999_999, 1, out.as_mut_ptr(), 1);
                refused(&fmu, s, "fmi3GetFloat64", "unknown value reference 999999", &ctx);
                let s = fmi3SetFloat64(fmu.c, &u32::MAX, 1, good_in.as_ptr(), 1);
                refused(&fmu, s, "fmi3SetFloat64", "unknown value reference", &ctx);
                let mut b = [0u8; 1];
                let s = fmi3GetBoolean(fmu.c, &999_999, 1, b.as_mut_ptr(), 1);
                refused(&fmu, s, "fmi3GetBoolean", "unknown value reference", &ctx);
                let mut f32s = [0f32; 1];
                let s = fmi3GetFloat32(fmu.c, &v.output, 1, f32s.as_mut_ptr(), 1);
                refused(&fmu, s, "fmi3GetFloat32", "unknown value reference", &ctx);
                // the wrong type
                let s = fmi3GetFloat64(fmu.c, &v.int, 1, out.as_mut_ptr(), 1);
                refused(&fmu, s, "fmi3GetFloat64", "is not a Float64 variable", &ctx);
                let mut i = [0i32; 8];
                let s = fmi3GetInt32(fmu.c, &v.output, 1, i.as_mut_ptr(), v.n_out);
                refused(&fmu, s, "fmi3GetInt32", "is not a Int32 variable", &ctx);
                let s = fmi3SetBoolean(fmu.c, &v.input, 1, [0u8; 8].as_ptr(), v.n_in);
                refused(&fmu, s, "fmi3SetBoolean", "is not a Boolean variable", &ctx);
            }
            // NaN and infinite values: refused, and no NaN reaches an output
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut u = good_in.clone();
                u[v.n_in - 1] = bad;
                let s = fmu.set_f64(&[v.input], &u);
                refused(&fmu, s, "fmi3SetFloat64", "", &ctx);
                assert!(!fmu.last_error().is_empty());
                let mut y = vec![0.0; v.n_out];
                assert_eq!(fmu.get_f64(&[v.output], &mut y), fmi3OK);
                assert!(y.iter().all(|x| x.is_finite()), "{ctx}: {y:?}");
            }
        }
    }
}

#[test]
fn co_simulation_step_errors_are_refused_and_logged() {
    for decl in all_declarations() {
        for kind in [Kind::CoSimulation, Kind::CoSimulationEvents] {
            let ctx = format!("{} {kind:?}", decl.info.model_identifier);
            let fmu = Fmu3::new(decl, kind);
            let step_mode = |fmu: &Fmu3| {
                fmu.clear_log();
                if kind == Kind::CoSimulationEvents {
                    // SAFETY: a live instance.
                    assert_eq!(unsafe { fmi3EnterStepMode(fmu.c) }, fmi3OK);
                }
            };
            fmu.init();
            step_mode(&fmu);
            for (t, h, why) in [
                (0.0, f64::NAN, "step size"),
                (0.0, f64::INFINITY, "step size"),
                (0.0, -H, "step size"),
                (0.0, 0.0, "step size"),
                (f64::NAN, H, ""),
                (f64::INFINITY, H, ""),
                (0.5, H, ""),
            ] {
                let s = fmu.do_step(t, h).0;
                refused(&fmu, s, "fmi3DoStep", why, &format!("{ctx} t={t} h={h}"));
                step_mode(&fmu);
            }
            // NULL out pointers, one at a time
            for k in 0..4 {
                let (mut e, mut term, mut early, mut last) = (0u8, 0u8, 0u8, 0.0);
                let p = |i: usize, x: *mut u8| if i == k { null_mut() } else { x };
                let pl = if k == 3 { null_mut() } else { &mut last as *mut f64 };
                // SAFETY: a live instance; pointers to locals or NULL.
                let s = unsafe {
                    fmi3DoStep(
                        fmu.c,
                        0.0,
                        H,
                        fmi3False,
                        p(0, &mut e),
                        p(1, &mut term),
                        p(2, &mut early),
                        pl,
                    )
                };
                refused(&fmu, s, "fmi3DoStep", "is NULL", &format!("{ctx} out pointer {k}"));
                step_mode(&fmu);
            }
            // a good step still works after all that
            assert_eq!(fmu.do_step(0.0, H).0, fmi3OK, "{ctx}: {:?}", fmu.errors());
        }
    }
}

/// A refused ME call: the function, what its message names, the call (given nx and ni).
type Case = (&'static str, &'static str, fn(&Fmu3, usize, usize) -> fmi3Status);

#[test]
fn model_exchange_errors_are_refused_and_logged() {
    for decl in all_declarations() {
        let ctx = decl.info.model_identifier.to_string();
        let (fmu, _) = ready(decl, Kind::ModelExchange);
        let back_to_ct = |fmu: &Fmu3| {
            fmu.settle_events();
            fmu.clear_log();
        };
        let (nx, ni) = (fmu.nx(), fmu.ni());
        let mut x = vec![0.0; nx + 1];
        assert_eq!(fmu.get_states(&mut x[..nx]), fmi3OK);
        // non-finite time
        for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let s = fmu.set_time(t);
            refused(&fmu, s, "fmi3SetTime", "", &format!("{ctx} t={t}"));
            back_to_ct(&fmu);
        }
        // non-finite states
        for bad in [f64::NAN, f64::INFINITY] {
            let mut xb = x[..nx].to_vec();
            if nx > 0 {
                xb[nx - 1] = bad;
                let s = fmu.set_states(&xb);
                refused(&fmu, s, "fmi3SetContinuousStates", "", &format!("{ctx} x={bad}"));
                back_to_ct(&fmu);
            }
        }
        // wrong nContinuousStates / nEventIndicators
        let cases: [Case; 8] = [
            ("fmi3SetContinuousStates", "nContinuousStates", |f, nx, _| {
                f.set_states(&vec![0.0; nx + 1])
            }),
            ("fmi3GetContinuousStates", "nContinuousStates", |f, nx, _| {
                f.get_states(&mut vec![0.0; nx + 1])
            }),
            ("fmi3GetContinuousStateDerivatives", "nContinuousStates", |f, nx, _| {
                f.derivatives(&mut vec![0.0; nx + 1])
            }),
            ("fmi3GetEventIndicators", "nEventIndicators", |f, _, ni| {
                f.event_indicators(&mut vec![0.0; ni + 1])
            }),
            ("fmi3GetNominalsOfContinuousStates", "nContinuousStates", |f, nx, _| {
                let mut v = vec![0.0; nx + 1];
                // SAFETY: a live instance, an array of the announced length.
                unsafe { fmi3GetNominalsOfContinuousStates(f.c, v.as_mut_ptr(), v.len()) }
            }),
            // NULL arrays with counts
            ("fmi3SetContinuousStates", "", |f, nx, _| {
                // SAFETY: a live instance; NULL is being tested.
                unsafe { fmi3SetContinuousStates(f.c, null(), nx.max(1)) }
            }),
            ("fmi3GetContinuousStateDerivatives", "", |f, nx, _| {
                // SAFETY: as above.
                unsafe { fmi3GetContinuousStateDerivatives(f.c, null_mut(), nx.max(1)) }
            }),
            ("fmi3GetEventIndicators", "", |f, _, ni| {
                // SAFETY: as above.
                unsafe { fmi3GetEventIndicators(f.c, null_mut(), ni.max(1)) }
            }),
        ];
        for (name, why, call) in cases {
            let s = call(&fmu, nx, ni);
            refused(&fmu, s, name, why, &ctx);
            back_to_ct(&fmu);
        }
        // NULL out pointers of fmi3CompletedIntegratorStep
        for k in 0..2 {
            let (mut e, mut t) = (0u8, 0u8);
            let pe = if k == 0 { null_mut() } else { &mut e as *mut u8 };
            let pt = if k == 1 { null_mut() } else { &mut t as *mut u8 };
            // SAFETY: a live instance; pointers to locals or NULL.
            let s = unsafe { fmi3CompletedIntegratorStep(fmu.c, fmi3True, pe, pt) };
            refused(
                &fmu,
                s,
                "fmi3CompletedIntegratorStep",
                "is NULL",
                &format!("{ctx} pointer {k}"),
            );
            back_to_ct(&fmu);
        }
        // NULL out pointers of fmi3UpdateDiscreteStates (in Event Mode)
        for k in 0..6 {
            assert_eq!(fmu.enter_event_mode(), fmi3OK, "{ctx}");
            let mut b = [0u8; 5];
            let mut next = 0.0;
            let bp = b.as_mut_ptr();
            // SAFETY: pointers into the local array (or NULL).
            let p = |i: usize| if i == k { null_mut() } else { unsafe { bp.add(i) } };
            let pn = if k == 5 { null_mut() } else { &mut next as *mut f64 };
            // SAFETY: a live instance; pointers to locals or NULL.
            let s = unsafe { fmi3UpdateDiscreteStates(fmu.c, p(0), p(1), p(2), p(3), p(4), pn) };
            refused(
                &fmu,
                s,
                "fmi3UpdateDiscreteStates",
                "is NULL",
                &format!("{ctx} pointer {k}"),
            );
            back_to_ct(&fmu);
        }
        // and the instance still integrates
        let mut dx = vec![0.0; nx];
        assert_eq!(fmu.derivatives(&mut dx), fmi3OK);
        assert!(dx.iter().all(|d| d.is_finite()));
    }
}

/// Corrupted or truncated serialized FMU states are rejected with an error.
#[test]
fn corrupted_fmu_states_are_rejected() {
    for decl in all_declarations() {
        let ctx = decl.info.model_identifier;
        let (fmu, _) = ready(decl, Kind::CoSimulation);
        let mut st: fmi3FMUState = null_mut();
        let mut size = 0;
        // SAFETY: a live instance, pointers to locals, buffers of the announced sizes.
        unsafe {
            assert_eq!(fmi3GetFMUState(fmu.c, &mut st), fmi3OK);
            assert_eq!(fmi3SerializedFMUStateSize(fmu.c, st, &mut size), fmi3OK);
            let mut bytes = vec![0u8; size];
            let s = fmi3SerializeFMUState(fmu.c, st, bytes.as_mut_ptr(), size - 1);
            refused(&fmu, s, "fmi3SerializeFMUState", "", ctx);
            assert_eq!(fmi3SerializeFMUState(fmu.c, st, bytes.as_mut_ptr(), size), fmi3OK);
            let mut out: fmi3FMUState = null_mut();
            let s = fmi3DeserializeFMUState(fmu.c, bytes.as_ptr(), size / 2, &mut out);
            refused(&fmu, s, "fmi3DeserializeFMUState", "", ctx);
            assert!(out.is_null());
            let mut bad = bytes.clone();
            bad[size / 2] ^= 0xA5;
            bad[size - 1] ^= 0x5A;
            let s = fmi3DeserializeFMUState(fmu.c, bad.as_ptr(), size, &mut out);
            refused(&fmu, s, "fmi3DeserializeFMUState", "", ctx);
            assert!(out.is_null());
            let s = fmi3DeserializeFMUState(fmu.c, null(), size, &mut out);
            refused(&fmu, s, "fmi3DeserializeFMUState", "", ctx);
            let s = fmi3GetFMUState(fmu.c, null_mut());
            refused(&fmu, s, "fmi3GetFMUState", "FMUState is NULL", ctx);
            assert_eq!(fmi3FreeFMUState(fmu.c, &mut st), fmi3OK);
        }
    }
}

/// Errors reach the logger whatever loggingOn says; with loggingOn = true and no categories
/// the same error is logged once, with status fmi3Error.
#[test]
fn errors_are_logged_with_logging_on_and_off() {
    for decl in all_declarations() {
        for on in [false, true] {
            let fmu = Fmu3::with_logging(decl, Kind::CoSimulation, on);
            fmu.init();
            fmu.clear_log();
            assert_eq!(fmu.get_f64(&[999_999], &mut [0.0]), fmi3Error);
            let errors: Vec<_> = fmu.messages().into_iter().filter(|(s, _)| *s == fmi3Error).collect();
            assert_eq!(errors.len(), 1, "loggingOn={on}: {errors:?}");
            assert!(errors[0]
                .1
                .starts_with("fmi3GetFloat64: unknown value reference 999999"));
            if !on {
                assert_eq!(fmu.messages().len(), 1, "only the error with loggingOn = false");
            }
        }
    }
}

/// One closed-loop (or plant) run: the outputs after each of `steps` CS steps, or the states
/// after each Euler step of an ME plant.
fn run(decl: &'static ModelDeclaration, kind: Kind, steps: usize) -> Vec<u64> {
    let fmu = Fmu3::new(decl, kind);
    let v = vars(decl);
    let mut out = Vec::new();
    fmu.init();
    let u: Vec<f64> = (0..v.n_in).map(|k| 1e-4 * (k + 1) as f64).collect();
    if kind == Kind::ModelExchange {
        let mut next = fmu.settle_events();
        let nx = fmu.nx();
        let (mut x, mut dx) = (vec![0.0; nx], vec![0.0; nx]);
        assert_eq!(fmu.set_f64(&[v.input], &u), fmi3OK);
        assert_eq!(fmu.get_states(&mut x), fmi3OK);
        let h = 1e-5;
        for k in 0..steps {
            assert_eq!(fmu.derivatives(&mut dx), fmi3OK);
            for (xi, di) in x.iter_mut().zip(&dx) {
                *xi += h * di;
            }
            let t = (k + 1) as f64 * h;
            assert_eq!(fmu.set_time(t), fmi3OK);
            assert_eq!(fmu.set_states(&x), fmi3OK);
            let (s, enter) = fmu.completed_integrator_step();
            assert_eq!(s, fmi3OK);
            if enter || next.is_some_and(|te| t >= te) {
                assert_eq!(fmu.enter_event_mode(), fmi3OK);
                next = fmu.settle_events();
                assert_eq!(fmu.get_states(&mut x), fmi3OK);
            }
            out.extend(x.iter().map(|xi| xi.to_bits()));
        }
    } else {
        if decl.variables.iter().any(|d| d.causality == Causality::Input) {
            assert_eq!(fmu.set_f64(&[v.input], &u), fmi3OK);
        }
        let mut y = vec![0.0; v.n_out];
        for k in 0..steps {
            assert_eq!(fmu.do_step(k as f64 * H, H).0, fmi3OK);
            assert_eq!(fmu.get_f64(&[v.output], &mut y), fmi3OK);
            out.extend(y.iter().map(|yi| yi.to_bits()));
        }
    }
    out
}

#[test]
fn four_threads_give_bit_identical_results_to_sequential_runs() {
    let jobs: Vec<(&'static ModelDeclaration, Kind)> = all_declarations()
        .into_iter()
        .flat_map(|d| [(d, Kind::CoSimulation), (d, Kind::ModelExchange)])
        .collect();
    let steps = 300;
    let sequential: Vec<Vec<u64>> = jobs.iter().map(|&(d, k)| run(d, k, steps)).collect();
    // every job in each of four threads at once, twice over
    for _ in 0..2 {
        let handles: Vec<_> = (0..4)
            .map(|t| {
                let jobs = jobs.clone();
                std::thread::spawn(move || {
                    // each thread starts at a different job, so different models overlap
                    (0..jobs.len())
                        .map(|i| {
                            let j = (i + t) % jobs.len();
                            (j, run(jobs[j].0, jobs[j].1, steps))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (j, result) in h.join().expect("thread") {
                assert!(
                    result == sequential[j],
                    "{} {:?}: a threaded run differs from the sequential one",
                    jobs[j].0.info.model_identifier,
                    jobs[j].1
                );
            }
        }
    }
}
