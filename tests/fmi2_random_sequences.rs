//! Random call sequences against all three FMUs (a seeded fuzz test): random FMI calls with
//! random arguments — value references in and out of range, values including NaN, ±inf and
//! ±1e300, step sizes including 0, negative, NaN, huge and tiny, wrong communication points,
//! FMU states got, set, freed (also twice and stale), serialized and deserialized from real,
//! truncated, corrupted, foreign and random bytes, reset, terminate, logging settings, status
//! queries, the unsupported functions.
//!
//! Checked: no crash and no escaped panic (either would end the test process), no fmi2Fatal
//! (an internal panic: a bug), no fmi2Pending, every Real read with fmi2OK is finite, every
//! fmi2Error of an instance whose error logging is on comes with a message. Every call made
//! reaches the FMU: with logCalls on (switched on for every sequence; a random
//! fmi2SetDebugLogging may switch it off) the FMU's own trace lists exactly the calls made.
//!
//! Bounded for CI (300 sequences of 40 calls, a few seconds); a longer run with
//! `FUZZ_SEQUENCES=N` (and `FUZZ_CALLS=M` calls per sequence, `FUZZ_SEED=S`):
//!     FUZZ_SEQUENCES=20000 cargo test --release --test fmi2_random_sequences -- --nocapture
//! (30 000 sequences of 80 calls, 2.4 million calls, take about a minute). `FUZZ_DEBUG=1` adds a
//! tally of the fmi2DoStep error messages to the printed statistics.
//!
//! Values are never tiny positive numbers (like 1e-300): `ctrl.Ts = 1e-300` passes the model's
//! validation and makes every step run h / ctrl.Ts samples, i.e. never return (reported; the
//! check belongs in the controller's parameter validation).

mod fmi2_common;

use fmi2_common::{Fmu, Rng};
use pneumatic_robot::declaration::variables::{ModelDeclaration, VarType, Variable};
use pneumatic_robot::fmi::FmiState;
use pneumatic_robot::fmi2::exports::*;
use pneumatic_robot::fmi2::types::fmi2Status::*;
use pneumatic_robot::fmi2::types::*;
use pneumatic_robot::models::all_declarations;
use std::collections::BTreeMap;
use std::ffi::CString;

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn random_real(rng: &mut Rng, v: Option<&Variable>) -> f64 {
    let start = v.and_then(|v| v.start).unwrap_or(0.0);
    match rng.below(16) {
        0 => f64::NAN,
        1 => *rng.pick(&[f64::INFINITY, f64::NEG_INFINITY]),
        2 => *rng.pick(&[1e300, -1e300]),
        3 => *rng.pick(&[0.0, -1.0, 1.0]),
        4 => 2.0 * rng.unit() - 1.0,
        _ => start * (0.5 + 1.5 * rng.unit()) + if start == 0.0 { 0.01 * (rng.unit() - 0.5) } else { 0.0 },
    }
}

fn random_int(rng: &mut Rng, v: Option<&Variable>) -> i32 {
    match rng.below(6) {
        0 => *rng.pick(&[i32::MIN, i32::MAX, -1]),
        1 => rng.below(12) as i32 - 2,
        _ => v.and_then(|v| v.start).unwrap_or(0.0) as i32 + rng.below(3) as i32 - 1,
    }
}

fn random_vrs(rng: &mut Rng, decl: &ModelDeclaration, ty: Option<VarType>) -> Vec<u32> {
    let n = 1 + rng.below(4);
    (0..n)
        .map(|_| {
            if rng.chance(0.08) {
                *rng.pick(&[decl.variables.len() as u32, 100_000, u32::MAX])
            } else {
                let candidates: Vec<u32> = decl
                    .variables
                    .iter()
                    .filter(|v| ty.is_none_or(|t| v.var_type == t) || rng.chance(0.05))
                    .map(|v| v.value_reference)
                    .collect();
                *rng.pick(&candidates)
            }
        })
        .collect()
}

fn random_step(rng: &mut Rng) -> f64 {
    match rng.below(20) {
        0 => 0.0,
        1 => -1e-3,
        2 => f64::NAN,
        3 => *rng.pick(&[f64::INFINITY, f64::NEG_INFINITY, 1e300, 1e-300, 2e3]),
        4 => 5e-5, // half a controller sample
        5 => 0.02 * rng.unit(),
        6 => *rng.pick(&[0.1, 0.5]),
        _ => *rng.pick(&[1e-4, 1e-3, 1e-3, 2e-3, 0.01]),
    }
}

/// Mutates serialized bytes: truncate, flip, extend, or leave.
fn mutate(rng: &mut Rng, mut bytes: Vec<u8>) -> Vec<u8> {
    match rng.below(5) {
        0 => {
            let n = rng.below(bytes.len() + 1);
            bytes.truncate(n);
        }
        1 if !bytes.is_empty() => {
            let k = rng.below(bytes.len());
            bytes[k] ^= 1 << rng.below(8);
        }
        2 => bytes.push(rng.next_u64() as u8),
        _ => {}
    }
    bytes
}

#[derive(Default)]
struct Stats {
    sequences: u64,
    /// Random cases run (one per loop iteration; a case makes one or two FMI calls).
    cases: u64,
    /// FMI calls that the FMU itself reported through logCalls.
    calls_traced: u64,
    /// FMI calls made while a random fmi2SetDebugLogging had switched logCalls off.
    calls_untraced: u64,
    by_status: BTreeMap<String, u64>,
    by_function: BTreeMap<&'static str, u64>,
    finite_reads: u64,
    steps_ok: u64,
}

struct Run<'a> {
    rng: Rng,
    fmu: Fmu,
    decl: &'static ModelDeclaration,
    states: Vec<fmi2FMUstate>,
    blobs: &'a mut Vec<Vec<u8>>,
    error_logging: bool,
    /// Whether logCalls is on (the FMU then logs every call it receives).
    call_trace: bool,
    stats: &'a mut Stats,
    trace: Vec<String>,
}

impl Run<'_> {
    fn time(&self) -> f64 {
        self.fmu.last_successful_time().unwrap_or(0.0)
    }

    fn log_len(&self) -> usize {
        self.fmu.sink.messages.lock().unwrap().len()
    }

    /// The function names the FMU logged under logCalls since the log had `len` entries.
    fn calls_logged_since(&self, len: usize) -> Vec<String> {
        self.fmu.sink.messages.lock().unwrap()[len..]
            .iter()
            .filter(|m| m.1 == "logCalls")
            .map(|m| m.2.clone())
            .collect()
    }

    fn check(&mut self, name: &'static str, status: fmi2Status, errors_before: usize) {
        self.stats.cases += 1;
        *self.stats.by_function.entry(name).or_default() += 1;
        *self.stats.by_status.entry(format!("{status:?}")).or_default() += 1;
        let ctx = || format!("{}: {}", self.decl.info.model_identifier, self.trace.join(" -> "));
        assert!(
            status != fmi2Fatal,
            "internal panic: {}\n{:?}",
            ctx(),
            self.fmu.messages().last()
        );
        assert!(status != fmi2Pending, "{}", ctx());
        if status == fmi2Error && self.error_logging {
            assert!(
                self.fmu.errors().len() > errors_before,
                "fmi2Error without a message: {}",
                ctx()
            );
        }
    }

    fn one_call(&mut self) {
        let c = self.fmu.c();
        let decl = self.decl;
        let errors_before = self.fmu.errors().len();
        let state = self.fmu.fmi_state();
        let log_before = self.log_len();
        let traced_before = self.call_trace;
        let rng = &mut self.rng;
        // The raw calls below (each in its own `unsafe` block) pass c, the live instance of this
        // run, and vectors or locals whose lengths are the counts announced; the state handles
        // may be NULL, stale, freed or made up, which the FMU checks before use (that is tested).
        // Like a master, mostly recover from an error (reset, or go back to a saved state), and
        // mostly initialise a fresh instance, so that the sequences get deep.
        let choice = match state {
            Some(FmiState::Error) if rng.chance(0.7) => {
                if self.states.is_empty() || rng.chance(0.4) {
                    24 // fmi2Reset
                } else {
                    20 // fmi2SetFMUstate
                }
            }
            Some(FmiState::Instantiated) if rng.chance(0.5) => 1,
            Some(FmiState::InitializationMode) if rng.chance(0.5) => 3,
            Some(FmiState::StepMode) if rng.chance(0.3) => 100, // a plain step
            _ => rng.below(30),
        };
        let (name, status): (&'static str, fmi2Status) = match choice {
            0 => {
                let start = *rng.pick(&[0.0, 0.0, 0.0, 1.5, -1.0, f64::NAN, 1e300]);
                let stop_defined = rng.chance(0.3) as i32;
                let stop = start + *rng.pick(&[0.05, 1.0, -1.0, f64::INFINITY]);
                ("fmi2SetupExperiment", unsafe {
                    fmi2SetupExperiment(c, 1, 1e-6, start, stop_defined, stop)
                })
            }
            1 | 2 => ("fmi2EnterInitializationMode", unsafe { fmi2EnterInitializationMode(c) }),
            3 | 4 => ("fmi2ExitInitializationMode", unsafe { fmi2ExitInitializationMode(c) }),
            5..=10 => {
                let now = self.time();
                let rng = &mut self.rng;
                let t = match rng.below(20) {
                    0 => now + 1e-12,
                    1 => now + 0.01,
                    2 => f64::NAN,
                    3 => 0.0,
                    _ => now,
                };
                let h = random_step(rng);
                ("fmi2DoStep", unsafe { fmi2DoStep(c, t, h, rng.below(2) as i32) })
            }
            11 | 12 => {
                let vrs = random_vrs(rng, decl, Some(VarType::Real));
                let values: Vec<f64> = vrs.iter().map(|&vr| random_real(rng, decl.variable(vr))).collect();
                ("fmi2SetReal", unsafe {
                    fmi2SetReal(c, vrs.as_ptr(), vrs.len(), values.as_ptr())
                })
            }
            13 => {
                let vrs = random_vrs(rng, decl, Some(VarType::Integer));
                let values: Vec<i32> = vrs.iter().map(|&vr| random_int(rng, decl.variable(vr))).collect();
                ("fmi2SetInteger", unsafe {
                    fmi2SetInteger(c, vrs.as_ptr(), vrs.len(), values.as_ptr())
                })
            }
            14 => {
                let vrs = random_vrs(rng, decl, Some(VarType::Boolean));
                let values: Vec<i32> = vrs.iter().map(|_| *rng.pick(&[0, 1, 2, -1])).collect();
                ("fmi2SetBoolean", unsafe {
                    fmi2SetBoolean(c, vrs.as_ptr(), vrs.len(), values.as_ptr())
                })
            }
            15..=17 => {
                let vrs = if rng.chance(0.3) {
                    self.fmu.vrs_of(VarType::Real)
                } else {
                    random_vrs(rng, decl, Some(VarType::Real))
                };
                let mut out = vec![f64::NAN; vrs.len()];
                let status = unsafe { fmi2GetReal(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
                if status == fmi2OK {
                    for (vr, x) in vrs.iter().zip(&out) {
                        assert!(
                            x.is_finite(),
                            "{} read as {x} with fmi2OK after {}",
                            decl.variables[*vr as usize].name,
                            self.trace.join(" -> ")
                        );
                    }
                    self.stats.finite_reads += out.len() as u64;
                }
                ("fmi2GetReal", status)
            }
            18 => {
                let vrs = random_vrs(rng, decl, None);
                let mut out = vec![0i32; vrs.len()];
                // fmi2Integer and fmi2Boolean are both C ints: the two getters have one signature.
                let (name, get): (_, unsafe extern "C" fn(_, _, _, *mut i32) -> _) = if rng.chance(0.5) {
                    ("fmi2GetInteger", fmi2GetInteger)
                } else {
                    ("fmi2GetBoolean", fmi2GetBoolean)
                };
                (name, unsafe { get(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) })
            }
            19 => {
                let mut s: fmi2FMUstate = if rng.chance(0.2) && !self.states.is_empty() {
                    *rng.pick(&self.states)
                } else {
                    std::ptr::null_mut()
                };
                let status = unsafe { fmi2GetFMUstate(c, &mut s) };
                if status == fmi2OK && !self.states.contains(&s) {
                    self.states.push(s);
                }
                ("fmi2GetFMUstate", status)
            }
            20 => {
                let s = if self.states.is_empty() || rng.chance(0.1) {
                    *rng.pick(&[std::ptr::null_mut(), 0x1000 as fmi2FMUstate])
                } else {
                    *rng.pick(&self.states)
                };
                ("fmi2SetFMUstate", unsafe { fmi2SetFMUstate(c, s) })
            }
            21 => {
                // may free a state twice or a stale copy: both must be refused, not crash
                let mut s = if self.states.is_empty() {
                    std::ptr::null_mut()
                } else {
                    *rng.pick(&self.states)
                };
                ("fmi2FreeFMUstate", unsafe { fmi2FreeFMUstate(c, &mut s) })
            }
            22 => {
                let s = if self.states.is_empty() {
                    std::ptr::null_mut()
                } else {
                    *rng.pick(&self.states)
                };
                let mut size = 0usize;
                let status = unsafe { fmi2SerializedFMUstateSize(c, s, &mut size) };
                if status != fmi2OK {
                    ("fmi2SerializedFMUstateSize", status)
                } else {
                    let give = if rng.chance(0.1) { size.saturating_sub(1) } else { size };
                    let mut buffer = vec![0u8; size];
                    let status = unsafe { fmi2SerializeFMUstate(c, s, buffer.as_mut_ptr() as *mut fmi2Byte, give) };
                    if status == fmi2OK {
                        self.blobs.push(buffer);
                        if self.blobs.len() > 64 {
                            self.blobs.remove(0);
                        }
                    }
                    ("fmi2SerializeFMUstate", status)
                }
            }
            23 => {
                let bytes = if self.blobs.is_empty() || rng.chance(0.15) {
                    let n = rng.below(6000);
                    (0..n).map(|_| rng.next_u64() as u8).collect()
                } else {
                    let b = rng.pick(self.blobs).clone(); // possibly another model's
                    mutate(rng, b)
                };
                let mut s: fmi2FMUstate = std::ptr::null_mut();
                let status =
                    unsafe { fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut s) };
                if status == fmi2OK {
                    self.states.push(s);
                }
                ("fmi2DeSerializeFMUstate", status)
            }
            100 => {
                let now = self.time();
                let h = *self.rng.pick(&[1e-4, 1e-3, 1e-3, 2e-3, 0.01]);
                ("fmi2DoStep", unsafe { fmi2DoStep(c, now, h, 0) })
            }
            24 => ("fmi2Reset", unsafe { fmi2Reset(c) }),
            25 => ("fmi2Terminate", unsafe { fmi2Terminate(c) }),
            26 => {
                let names: &[&str] = &["logStatusError", "logStatusWarning", "logEvents", "logCalls", "bogus%s"];
                let chosen: Vec<CString> = (0..rng.below(3))
                    .map(|_| CString::new(*rng.pick(names)).unwrap())
                    .collect();
                let ptrs: Vec<fmi2String> = chosen.iter().map(|s| s.as_ptr()).collect();
                let on = rng.chance(0.7);
                let status = unsafe { fmi2SetDebugLogging(c, on as i32, ptrs.len(), ptrs.as_ptr()) };
                if status == fmi2OK {
                    let touches = |category: &[u8]| ptrs.is_empty() || chosen.iter().any(|s| s.to_bytes() == category);
                    if touches(b"logStatusError") {
                        self.error_logging = on;
                    }
                    if touches(b"logCalls") {
                        self.call_trace = on;
                    }
                }
                ("fmi2SetDebugLogging", status)
            }
            27 => {
                let kind = rng.below(5) as i32 - 1;
                let mut s = fmi2OK;
                let mut r = 0.0;
                let mut i = 0;
                let mut b = 0;
                let mut st: fmi2String = std::ptr::null();
                match rng.below(5) {
                    0 => ("fmi2GetStatus", unsafe { fmi2GetStatus(c, kind, &mut s) }),
                    1 => ("fmi2GetRealStatus", unsafe { fmi2GetRealStatus(c, kind, &mut r) }),
                    2 => ("fmi2GetIntegerStatus", unsafe { fmi2GetIntegerStatus(c, kind, &mut i) }),
                    3 => ("fmi2GetBooleanStatus", unsafe { fmi2GetBooleanStatus(c, kind, &mut b) }),
                    _ => ("fmi2GetStringStatus", unsafe { fmi2GetStringStatus(c, kind, &mut st) }),
                }
            }
            28 => {
                let vrs = random_vrs(rng, decl, None);
                let order = vec![1i32; vrs.len()];
                let mut v = vec![0.0; vrs.len()];
                match rng.below(4) {
                    0 => ("fmi2GetDirectionalDerivative", unsafe {
                        fmi2GetDirectionalDerivative(
                            c,
                            vrs.as_ptr(),
                            vrs.len(),
                            vrs.as_ptr(),
                            vrs.len(),
                            v.clone().as_ptr(),
                            v.as_mut_ptr(),
                        )
                    }),
                    1 => ("fmi2SetRealInputDerivatives", unsafe {
                        fmi2SetRealInputDerivatives(c, vrs.as_ptr(), vrs.len(), order.as_ptr(), v.as_ptr())
                    }),
                    2 => ("fmi2GetRealOutputDerivatives", unsafe {
                        fmi2GetRealOutputDerivatives(c, vrs.as_ptr(), vrs.len(), order.as_ptr(), v.as_mut_ptr())
                    }),
                    _ => ("fmi2CancelStep", unsafe { fmi2CancelStep(c) }),
                }
            }
            _ => {
                let vrs = random_vrs(rng, decl, None);
                let text = CString::new("x").unwrap();
                let values = vec![text.as_ptr(); vrs.len()];
                let mut out: Vec<fmi2String> = vec![std::ptr::null(); vrs.len()];
                if rng.chance(0.5) {
                    ("fmi2SetString", unsafe {
                        fmi2SetString(c, vrs.as_ptr(), vrs.len(), values.as_ptr())
                    })
                } else {
                    ("fmi2GetString", unsafe {
                        fmi2GetString(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
                    })
                }
            }
        };
        if name == "fmi2DoStep" && status == fmi2OK {
            self.stats.steps_ok += 1;
        }
        if name == "fmi2DoStep" && status == fmi2Error && std::env::var("FUZZ_DEBUG").is_ok() {
            let m = self.fmu.last_error();
            *self.stats.by_status.entry(m.chars().take(70).collect()).or_default() += 1;
        }
        self.trace.push(format!("{name}={status:?}"));
        self.check(name, status, errors_before);
        // What reached the FMU, by its own trace (logCalls names every call at its entry):
        // exactly the calls this case made, in order. A step first asks for the time.
        let made: Vec<&str> = match name {
            "fmi2DoStep" => vec!["fmi2GetRealStatus", "fmi2DoStep"],
            "fmi2SerializeFMUstate" => vec!["fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate"],
            _ => vec![name],
        };
        if traced_before {
            let traced = self.calls_logged_since(log_before);
            assert_eq!(
                traced,
                made,
                "{}: {}",
                self.decl.info.model_identifier,
                self.trace.join(" -> ")
            );
            self.stats.calls_traced += traced.len() as u64;
        } else {
            self.stats.calls_untraced += made.len() as u64;
        }
        // keep the log from growing without bound
        if self.fmu.sink.messages.lock().unwrap().len() > 200 {
            self.fmu.clear_log();
        }
    }
}

#[test]
fn random_call_sequences_never_crash_panic_or_read_nan() {
    let sequences = env("FUZZ_SEQUENCES", 300);
    let calls = env("FUZZ_CALLS", 40);
    let seed = env("FUZZ_SEED", 0x5eed);
    let decls = all_declarations();
    let mut stats = Stats::default();
    let mut blobs: Vec<Vec<u8>> = Vec::new();
    let started = std::time::Instant::now();
    for k in 0..sequences {
        let decl = decls[(k % decls.len() as u64) as usize];
        let mut rng = Rng::new(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(k));
        let logging = rng.chance(0.8);
        let fmu = Fmu::with_logging(decl, logging);
        // the FMU's own trace of the calls it receives, whatever loggingOn is
        assert_eq!(fmu.set_debug_logging(true, &["logCalls"]), fmi2OK);
        let mut run = Run {
            rng,
            fmu,
            decl,
            states: Vec::new(),
            blobs: &mut blobs,
            // errors reach the logger whatever loggingOn says (docs/model.md §7)
            error_logging: true,
            call_trace: true,
            stats: &mut stats,
            trace: Vec::new(),
        };
        // most sequences start initialised, so that the steps get somewhere
        if run.rng.chance(0.6) {
            run.fmu.init_default();
            run.trace.push("init".into());
            if run.rng.chance(0.5) {
                let s = run.fmu.get_state(); // a recovery point
                run.states.push(s);
            }
        }
        run.fmu.clear_log();
        for _ in 0..calls {
            run.one_call();
        }
        // free some states explicitly, leave the others to fmi2FreeInstance
        for mut s in std::mem::take(&mut run.states) {
            if run.rng.chance(0.5) {
                let _ = run.fmu.free_state(&mut s);
            }
        }
        drop(run);
        stats.sequences += 1;
    }
    println!(
        "fuzz: {} sequences of {calls} random cases (seed {seed:#x}) in {:.1} s: {} FMI calls reported by the FMU's logCalls trace, {} more while the trace was switched off; {} successful steps, {} finite Reals read with fmi2OK",
        stats.sequences,
        started.elapsed().as_secs_f64(),
        stats.calls_traced,
        stats.calls_untraced,
        stats.steps_ok,
        stats.finite_reads
    );
    println!("fuzz statuses: {:?}", stats.by_status);
    println!("fuzz cases per function: {:?}", stats.by_function);
    assert_eq!(stats.cases, sequences * calls);
    // The calls reached the FMU: its own trace reports every call made while the trace was on
    // (checked call by call above), and that is most of them. A random fmi2SetDebugLogging
    // switches the trace off in some sequences; every case makes one call at least.
    assert!(
        stats.calls_traced >= 9 * stats.cases / 10,
        "only {} of at least {} calls traced",
        stats.calls_traced,
        stats.cases
    );
    // the sequences got somewhere: many calls and steps succeeded
    assert!(stats.by_status.get("fmi2OK").copied().unwrap_or(0) > stats.cases / 3);
    assert!(stats.steps_ok > sequences);
}
