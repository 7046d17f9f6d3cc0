/*
 * fmi3_abi_check.c -- C-side ABI check of an FMI 3.0 FMU binary
 * (Co-Simulation and Model Exchange).
 *
 * Loads the shared library with dlopen, resolves all 75 FMI 3.0 functions
 * (fmi3GetVersion ... fmi3ActivateModelPartition) through the function types
 * of "fmi3Functions.h", and runs a Co-Simulation and a Model Exchange life
 * cycle, an FMU state round trip and the refusals expected from our FMU.
 *
 * Build (against our headers or the official ones, both must work):
 *     gcc -std=c99 -Wall -Wextra -Werror -I<headers> tests/c/fmi3_abi_check.c -ldl
 *
 * Usage:
 *     fmi3_abi_check <lib.so> <instantiationToken>
 *                    <inputArrayVR> <inputArrayLength>
 *                    <outputArrayVR> <outputArrayLength> <nx> <ni>
 *
 * For the plant: the FMI 3 value references of mdot (3 values) and phi (2
 * values); phi must be the first continuous state. <nx> and <ni> are the
 * numbers of continuous states and event indicators.
 *
 * Prints one line per check and finally "N passed, M failed"; the exit
 * status is 0 only if every check passed (2 for usage / loading problems).
 */
#define _POSIX_C_SOURCE 200809L

#include <dlfcn.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "check.h"
#include "fmi3_api.h"

/* ------------------------------------------------------------------------
 * Check bookkeeping
 * --------------------------------------------------------------------- */

static const char *status_name(fmi3Status s)
{
    switch (s) {
    case fmi3OK:      return "fmi3OK";
    case fmi3Warning: return "fmi3Warning";
    case fmi3Discard: return "fmi3Discard";
    case fmi3Error:   return "fmi3Error";
    case fmi3Fatal:   return "fmi3Fatal";
    default:          return "<invalid fmi3Status>";
    }
}

/* Checks that a call returned the expected status; `what` names the call. */
static int check_status(fmi3Status got, fmi3Status expected, const char *what)
{
    return check(got == expected, "%s -> %s (expected %s)", what, status_name(got),
                 status_name(expected));
}

/* ------------------------------------------------------------------------
 * Importer callback
 * --------------------------------------------------------------------- */

/* Object whose address is passed as instanceEnvironment; the logger checks
 * that the FMU hands exactly this pointer back. */
static int g_environment_token = 42;

static int g_log_calls = 0;   /* logger invocations */
static int g_log_errors = 0;  /* of which with status fmi3Error or worse */
static int g_log_bad_env = 0; /* invocations with a wrong instanceEnvironment */

/* FMI 3 logger: the message is final text, not a format string. */
static void log_message(fmi3InstanceEnvironment instanceEnvironment, fmi3Status status,
                        fmi3String category, fmi3String message)
{
    g_log_calls++;
    if (status >= fmi3Error) {
        g_log_errors++;
    }
    if (instanceEnvironment != (fmi3InstanceEnvironment)&g_environment_token) {
        g_log_bad_env++;
    }
    printf("  [log] %s %s: %s\n", status_name(status), category != NULL ? category : "<null>",
           message != NULL ? message : "<null>");
    fflush(stdout);
}

/* ------------------------------------------------------------------------
 * Helpers
 * --------------------------------------------------------------------- */

/* Parses a non-negative decimal number; returns 0 on failure. */
static int parse_size(const char *text, unsigned long *out)
{
    char *end = NULL;
    unsigned long value;

    errno = 0;
    value = strtoul(text, &end, 10);
    if (errno != 0 || end == text || *end != '\0' || text[0] == '-' || value > 0xFFFFFFFFul) {
        return 0;
    }
    *out = value;
    return 1;
}

/* Largest array, nx or ni this check handles. */
#define MAX_N 64

static const char *g_token;
static fmi3ValueReference g_in_vr, g_out_vr;
static size_t g_in_n, g_out_n, g_nx, g_ni;

static fmi3Instance instantiate_cs(const Fmi3Api *f, const char *token, fmi3Boolean event_mode_used)
{
    return f->InstantiateCoSimulation("abi3 cs", token, NULL, fmi3False, fmi3False,
                                      event_mode_used, fmi3False, NULL, 0,
                                      (fmi3InstanceEnvironment)&g_environment_token,
                                      log_message, NULL);
}

static fmi3Instance instantiate_me(const Fmi3Api *f, const char *token)
{
    return f->InstantiateModelExchange("abi3 me", token, NULL, fmi3False, fmi3False,
                                       (fmi3InstanceEnvironment)&g_environment_token,
                                       log_message);
}

/* Inputs used in the life cycles: small mass flows into every muscle. */
static void input_values(fmi3Float64 *u)
{
    size_t i;
    for (i = 0; i < g_in_n; i++) {
        u[i] = 1e-4 * (double)(i + 1);
    }
}

/* ------------------------------------------------------------------------
 * Co-Simulation life cycle
 * --------------------------------------------------------------------- */

/* Ten steps of h from t0, writing the outputs after each into y (g_out_n
 * values per step). Returns 1 if every step was fmi3OK. */
static int ten_steps(const Fmi3Api *f, fmi3Instance c, double t0, double h, fmi3Float64 *y)
{
    int k, ok = 1;
    fmi3Boolean event_needed, terminate, early;
    fmi3Float64 last;

    for (k = 0; k < 10; k++) {
        fmi3Status s = f->DoStep(c, t0 + k * h, h, fmi3False, &event_needed, &terminate, &early,
                                 &last);
        ok = ok && s == fmi3OK && !event_needed && !terminate && !early &&
             last == t0 + k * h + h;
        ok = ok && f->GetFloat64(c, &g_out_vr, 1, y + (size_t)k * g_out_n, g_out_n) == fmi3OK;
    }
    return ok;
}

static void co_simulation(const Fmi3Api *f)
{
    fmi3Instance c;
    fmi3Float64 u[MAX_N], u_back[MAX_N], y_first[10 * MAX_N], y_again[10 * MAX_N];
    fmi3FMUState state = NULL, restored = NULL;
    fmi3Byte *bytes;
    size_t size = 0, i;
    const double h = 1e-3;
    int same;

    c = instantiate_cs(f, g_token, fmi3False);
    if (!check(c != NULL, "fmi3InstantiateCoSimulation with the instantiation token")) {
        return;
    }
    check_status(f->SetDebugLogging(c, fmi3False, 0, NULL), fmi3OK, "fmi3SetDebugLogging(off)");
    check_status(f->EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3True, 1.0), fmi3OK,
                 "fmi3EnterInitializationMode(start 0, stop 1)");
    input_values(u);
    check_status(f->SetFloat64(c, &g_in_vr, 1, u, g_in_n), fmi3OK,
                 "fmi3SetFloat64(input array, all values)");
    check_status(f->GetFloat64(c, &g_in_vr, 1, u_back, g_in_n), fmi3OK,
                 "fmi3GetFloat64(input array)");
    same = 1;
    for (i = 0; i < g_in_n; i++) {
        same = same && u_back[i] == u[i];
    }
    check(same, "the input array reads back the %lu values set", (unsigned long)g_in_n);
    check_status(f->ExitInitializationMode(c), fmi3OK, "fmi3ExitInitializationMode (-> Step Mode)");

    check(ten_steps(f, c, 0.0, h, y_first), "fmi3DoStep x10 -> fmi3OK, no event, no early return");
    same = 1;
    for (i = 0; i < 10 * g_out_n; i++) {
        same = same && isfinite(y_first[i]);
    }
    check(same, "the output array is finite after every step");

    /* FMU state: get, serialize, deserialize, set; the continuation repeats. */
    check_status(f->GetFMUState(c, &state), fmi3OK, "fmi3GetFMUState");
    check_status(f->SerializedFMUStateSize(c, state, &size), fmi3OK, "fmi3SerializedFMUStateSize");
    check(size > 0, "serialized size %lu > 0", (unsigned long)size);
    bytes = (fmi3Byte *)malloc(size > 0 ? size : 1);
    if (bytes == NULL) {
        check(0, "malloc");
        return;
    }
    check_status(f->SerializeFMUState(c, state, bytes, size), fmi3OK, "fmi3SerializeFMUState");
    check_status(f->DeserializeFMUState(c, bytes, size, &restored), fmi3OK,
                 "fmi3DeserializeFMUState");
    check(ten_steps(f, c, 10 * h, h, y_first), "fmi3DoStep x10 after the snapshot");
    check_status(f->SetFMUState(c, restored), fmi3OK, "fmi3SetFMUState(deserialized)");
    check(ten_steps(f, c, 10 * h, h, y_again), "fmi3DoStep x10 after restoring");
    check(memcmp(y_first, y_again, 10 * g_out_n * sizeof(fmi3Float64)) == 0,
          "the continuation after fmi3SetFMUState is bit-identical");
    bytes[0] ^= 0x5A;
    bytes[size / 2] ^= 0x5A;
    {
        fmi3FMUState bad = NULL;
        check_status(f->DeserializeFMUState(c, bytes, size, &bad), fmi3Error,
                     "fmi3DeserializeFMUState(corrupted bytes)");
        check(bad == NULL, "no FMU state from corrupted bytes");
    }
    free(bytes);
    check_status(f->Reset(c), fmi3OK, "fmi3Reset (after the refused deserialization)");
    check_status(f->EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3OK,
                 "fmi3EnterInitializationMode (after reset)");
    check_status(f->ExitInitializationMode(c), fmi3OK, "fmi3ExitInitializationMode (after reset)");
    check_status(f->FreeFMUState(c, &state), fmi3OK, "fmi3FreeFMUState(saved)");
    check_status(f->FreeFMUState(c, &restored), fmi3OK, "fmi3FreeFMUState(deserialized)");
    check(state == NULL && restored == NULL, "fmi3FreeFMUState sets the pointers to NULL");

    /* Event mode is never needed in CS with eventModeUsed = false. */
    check_status(f->EnterEventMode(c), fmi3Error, "fmi3EnterEventMode (CS, eventModeUsed false)");
    check_status(f->Terminate(c), fmi3Error, "fmi3Terminate in the error state");
    check_status(f->Reset(c), fmi3OK, "fmi3Reset (from the error state)");
    check_status(f->EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3OK,
                 "fmi3EnterInitializationMode (again)");
    check_status(f->ExitInitializationMode(c), fmi3OK, "fmi3ExitInitializationMode (again)");
    check_status(f->Terminate(c), fmi3OK, "fmi3Terminate");
    check_status(f->GetFloat64(c, &g_out_vr, 1, y_again, g_out_n), fmi3OK,
                 "fmi3GetFloat64 after terminate");
    f->FreeInstance(c);
    check(1, "fmi3FreeInstance (CS)");

    /* eventModeUsed = true: after initialisation in Event Mode, then Step Mode. */
    c = instantiate_cs(f, g_token, fmi3True);
    if (check(c != NULL, "fmi3InstantiateCoSimulation(eventModeUsed = true)")) {
        fmi3Boolean need, term, nom, val, defined;
        fmi3Float64 next = -1.0;
        check_status(f->EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3OK,
                     "fmi3EnterInitializationMode (eventModeUsed)");
        check_status(f->ExitInitializationMode(c), fmi3OK,
                     "fmi3ExitInitializationMode (-> Event Mode)");
        check_status(f->UpdateDiscreteStates(c, &need, &term, &nom, &val, &defined, &next),
                     fmi3OK, "fmi3UpdateDiscreteStates (CS Event Mode)");
        check_status(f->EvaluateDiscreteStates(c), fmi3OK, "fmi3EvaluateDiscreteStates");
        check_status(f->EnterStepMode(c), fmi3OK, "fmi3EnterStepMode");
        check(ten_steps(f, c, 0.0, h, y_first), "fmi3DoStep x10 (eventModeUsed)");
        check_status(f->EnterEventMode(c), fmi3OK, "fmi3EnterEventMode (from Step Mode)");
        check_status(f->EnterStepMode(c), fmi3OK, "fmi3EnterStepMode (again)");
        check_status(f->Terminate(c), fmi3OK, "fmi3Terminate (eventModeUsed)");
        f->FreeInstance(c);
    }
}

/* ------------------------------------------------------------------------
 * Model Exchange life cycle
 * --------------------------------------------------------------------- */

/* The event iteration (the instance is in Event Mode), then Continuous-Time
 * Mode. Returns the next time event or -1. */
static double event_iteration(const Fmi3Api *f, fmi3Instance c, const char *when)
{
    fmi3Boolean need = fmi3True, term = fmi3True, nom = fmi3True, val = fmi3True;
    fmi3Boolean defined = fmi3False;
    fmi3Float64 next = -1.0;
    char what[160];
    int iterations = 0;

    do {
        snprintf(what, sizeof what, "fmi3UpdateDiscreteStates (%s)", when);
        if (!check_status(f->UpdateDiscreteStates(c, &need, &term, &nom, &val, &defined, &next),
                          fmi3OK, what)) {
            return -1.0;
        }
        iterations++;
    } while (need && iterations < 10);
    check(!need && !term && !nom && !val,
          "event iteration (%s) settles in %d iteration(s), no state or nominal change", when,
          iterations);
    snprintf(what, sizeof what, "fmi3EnterContinuousTimeMode (%s)", when);
    check_status(f->EnterContinuousTimeMode(c), fmi3OK, what);
    return defined ? next : -1.0;
}

static void model_exchange(const Fmi3Api *f)
{
    fmi3Instance c;
    fmi3Float64 u[MAX_N], x[MAX_N], dx[MAX_N], z[MAX_N], nominal[MAX_N], y[MAX_N];
    size_t n = 0, i;
    const double h = 1e-5;
    double t = 0.0, next_event;
    int k, ok = 1, events = 0;
    fmi3Boolean enter_event = fmi3True, terminate = fmi3True;
    fmi3Boolean event_needed, term, early;
    fmi3Float64 last;

    c = instantiate_me(f, g_token);
    if (!check(c != NULL, "fmi3InstantiateModelExchange with the instantiation token")) {
        return;
    }
    check_status(f->EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3OK,
                 "fmi3EnterInitializationMode (ME)");
    input_values(u);
    check_status(f->SetFloat64(c, &g_in_vr, 1, u, g_in_n), fmi3OK, "fmi3SetFloat64(input, ME)");
    check_status(f->ExitInitializationMode(c), fmi3OK, "fmi3ExitInitializationMode (-> Event Mode)");
    check_status(f->GetNumberOfContinuousStates(c, &n), fmi3OK, "fmi3GetNumberOfContinuousStates");
    check(n == g_nx, "nContinuousStates = %lu (expected %lu)", (unsigned long)n,
          (unsigned long)g_nx);
    check_status(f->GetNumberOfEventIndicators(c, &n), fmi3OK, "fmi3GetNumberOfEventIndicators");
    check(n == g_ni, "nEventIndicators = %lu (expected %lu)", (unsigned long)n,
          (unsigned long)g_ni);
    next_event = event_iteration(f, c, "initial");

    check_status(f->GetContinuousStates(c, x, g_nx), fmi3OK, "fmi3GetContinuousStates");
    check_status(f->GetNominalsOfContinuousStates(c, nominal, g_nx), fmi3OK,
                 "fmi3GetNominalsOfContinuousStates");
    for (i = 0; i < g_nx; i++) {
        ok = ok && isfinite(x[i]) && nominal[i] > 0.0;
    }
    check(ok, "initial states finite, nominals positive");
    check_status(f->GetFloat64(c, &g_out_vr, 1, y, g_out_n), fmi3OK, "fmi3GetFloat64(output, ME)");
    check(g_nx < g_out_n || memcmp(x, y, g_out_n * sizeof(fmi3Float64)) == 0,
          "the output array is the first continuous state");

    /* Explicit Euler over 2,000 steps with the time events. */
    ok = 1;
    for (k = 0; k < 2000 && ok; k++) {
        ok = ok && f->GetContinuousStateDerivatives(c, dx, g_nx) == fmi3OK;
        for (i = 0; i < g_nx; i++) {
            x[i] += h * dx[i];
        }
        t = (k + 1) * h;
        ok = ok && f->SetTime(c, t) == fmi3OK;
        ok = ok && f->SetContinuousStates(c, x, g_nx) == fmi3OK;
        ok = ok && f->GetEventIndicators(c, z, g_ni) == fmi3OK;
        ok = ok && f->CompletedIntegratorStep(c, fmi3True, &enter_event, &terminate) == fmi3OK;
        ok = ok && !terminate;
        if (ok && (enter_event || (next_event >= 0.0 && t >= next_event - 1e-12))) {
            ok = f->EnterEventMode(c) == fmi3OK;
            next_event = event_iteration(f, c, "time event");
            events++;
        }
    }
    check(ok, "2000 Euler steps over SetTime / SetContinuousStates / "
              "GetContinuousStateDerivatives / GetEventIndicators / CompletedIntegratorStep");
    check(events > 0, "%d time events handled", events);
    ok = 1;
    for (i = 0; i < g_nx; i++) {
        ok = ok && isfinite(x[i]) && isfinite(dx[i]);
    }
    check(ok, "states and derivatives finite at t = %g", t);

    /* Refusals on a model-exchange instance. */
    check_status(f->GetContinuousStates(c, x, g_nx + 1), fmi3Error,
                 "fmi3GetContinuousStates(nx + 1)");
    check_status(f->Reset(c), fmi3OK, "fmi3Reset (ME, after the refusal)");
    check_status(f->EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3OK,
                 "fmi3EnterInitializationMode (ME, after reset)");
    check_status(f->ExitInitializationMode(c), fmi3OK, "fmi3ExitInitializationMode (ME, again)");
    check_status(f->DoStep(c, 0.0, 1e-3, fmi3False, &event_needed, &term, &early, &last),
                 fmi3Error, "fmi3DoStep on a Model Exchange instance");
    check_status(f->Reset(c), fmi3OK, "fmi3Reset (after fmi3DoStep on ME)");
    check_status(f->EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3OK,
                 "fmi3EnterInitializationMode (ME, third time)");
    check_status(f->ExitInitializationMode(c), fmi3OK, "fmi3ExitInitializationMode (ME, third)");
    check_status(f->Terminate(c), fmi3OK, "fmi3Terminate (ME)");
    f->FreeInstance(c);
    check(1, "fmi3FreeInstance (ME)");
}

/* ------------------------------------------------------------------------
 * Refusals: instantiation and what these models do not provide
 * --------------------------------------------------------------------- */

static void refusals(const Fmi3Api *f)
{
    fmi3Instance c;
    fmi3Float32 f32 = 0.0f;
    fmi3Float64 f64 = 0.0, y[MAX_N];
    fmi3UInt64 u64a = 0, u64b = 0;
    fmi3IntervalQualifier q = fmi3IntervalNotYetKnown;
    size_t sizes[1] = {0};
    fmi3Binary bin[1] = {NULL};
    fmi3Clock clk = fmi3ClockInactive;
    int before;
    char what[160];

    check(f->InstantiateCoSimulation("abi3", "not-the-token", NULL, fmi3False, fmi3False,
                                     fmi3False, fmi3False, NULL, 0,
                                     (fmi3InstanceEnvironment)&g_environment_token, log_message,
                                     NULL) == NULL,
          "fmi3InstantiateCoSimulation(wrong token) -> NULL");
    check(instantiate_me(f, "not-the-token") == NULL,
          "fmi3InstantiateModelExchange(wrong token) -> NULL");
    check(f->InstantiateScheduledExecution("abi3", g_token, NULL, fmi3False, fmi3False,
                                           (fmi3InstanceEnvironment)&g_environment_token,
                                           log_message, NULL, NULL, NULL) == NULL,
          "fmi3InstantiateScheduledExecution -> NULL (not provided)");

    c = instantiate_cs(f, g_token, fmi3False);
    if (!check(c != NULL, "fmi3InstantiateCoSimulation (refusals)")) {
        return;
    }
    check_status(f->EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), fmi3OK,
                 "fmi3EnterInitializationMode (refusals)");
    check_status(f->ExitInitializationMode(c), fmi3OK, "fmi3ExitInitializationMode (refusals)");

    /* Each refusal gives fmi3Error with a logged message (loggingOn is false);
     * fmi3Reset and initialisation bring the instance back to Step Mode. */
#define REFUSED(call, name)                                                    \
    do {                                                                       \
        before = g_log_errors;                                                 \
        check_status((call), fmi3Error, name);                                 \
        check(g_log_errors > before, "%s: the error reached the logger", name); \
        snprintf(what, sizeof what, "fmi3Reset (after %s)", name);             \
        check_status(f->Reset(c), fmi3OK, what);                               \
        f->EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0);    \
        f->ExitInitializationMode(c);                                          \
    } while (0)

    REFUSED(f->GetFloat32(c, &g_out_vr, 1, &f32, 1), "fmi3GetFloat32(vr)");
    REFUSED(f->SetFloat32(c, &g_in_vr, 1, &f32, 1), "fmi3SetFloat32(vr)");
    {
        fmi3Int8 v8 = 0; fmi3UInt8 vu8 = 0; fmi3Int16 v16 = 0; fmi3UInt16 vu16 = 0;
        fmi3UInt32 vu32 = 0; fmi3Int64 v64 = 0; fmi3UInt64 vu64 = 0;
        fmi3String s = "x";
        REFUSED(f->GetInt8(c, &g_out_vr, 1, &v8, 1), "fmi3GetInt8(vr)");
        REFUSED(f->SetInt8(c, &g_in_vr, 1, &v8, 1), "fmi3SetInt8(vr)");
        REFUSED(f->GetUInt8(c, &g_out_vr, 1, &vu8, 1), "fmi3GetUInt8(vr)");
        REFUSED(f->SetUInt8(c, &g_in_vr, 1, &vu8, 1), "fmi3SetUInt8(vr)");
        REFUSED(f->GetInt16(c, &g_out_vr, 1, &v16, 1), "fmi3GetInt16(vr)");
        REFUSED(f->SetInt16(c, &g_in_vr, 1, &v16, 1), "fmi3SetInt16(vr)");
        REFUSED(f->GetUInt16(c, &g_out_vr, 1, &vu16, 1), "fmi3GetUInt16(vr)");
        REFUSED(f->SetUInt16(c, &g_in_vr, 1, &vu16, 1), "fmi3SetUInt16(vr)");
        REFUSED(f->GetUInt32(c, &g_out_vr, 1, &vu32, 1), "fmi3GetUInt32(vr)");
        REFUSED(f->SetUInt32(c, &g_in_vr, 1, &vu32, 1), "fmi3SetUInt32(vr)");
        REFUSED(f->GetInt64(c, &g_out_vr, 1, &v64, 1), "fmi3GetInt64(vr)");
        REFUSED(f->SetInt64(c, &g_in_vr, 1, &v64, 1), "fmi3SetInt64(vr)");
        REFUSED(f->GetUInt64(c, &g_out_vr, 1, &vu64, 1), "fmi3GetUInt64(vr)");
        REFUSED(f->SetUInt64(c, &g_in_vr, 1, &vu64, 1), "fmi3SetUInt64(vr)");
        REFUSED(f->GetString(c, &g_out_vr, 1, &s, 1), "fmi3GetString(vr)");
        REFUSED(f->SetString(c, &g_in_vr, 1, &s, 1), "fmi3SetString(vr)");
    }
    REFUSED(f->GetBinary(c, &g_out_vr, 1, sizes, bin, 1), "fmi3GetBinary(vr)");
    REFUSED(f->SetBinary(c, &g_in_vr, 1, sizes, bin, 1), "fmi3SetBinary(vr)");
    REFUSED(f->GetClock(c, &g_out_vr, 1, &clk), "fmi3GetClock(vr)");
    REFUSED(f->SetClock(c, &g_in_vr, 1, &clk), "fmi3SetClock(vr)");
    REFUSED(f->GetFloat64(c, &g_out_vr, 1, y, g_out_n + 1), "fmi3GetFloat64(nValues too large)");
    REFUSED(f->SetFloat64(c, &g_in_vr, 1, y, g_in_n - 1), "fmi3SetFloat64(nValues too small)");
    {
        fmi3Int32 i32 = 0;
        fmi3Boolean b = fmi3False;
        REFUSED(f->GetInt32(c, &g_out_vr, 1, &i32, 1), "fmi3GetInt32(a Float64 vr)");
        REFUSED(f->GetBoolean(c, &g_out_vr, 1, &b, 1), "fmi3GetBoolean(a Float64 vr)");
        REFUSED(f->SetInt32(c, &g_in_vr, 1, &i32, 1), "fmi3SetInt32(a Float64 vr)");
        REFUSED(f->SetBoolean(c, &g_in_vr, 1, &b, 1), "fmi3SetBoolean(a Float64 vr)");
    }
    REFUSED(f->GetAdjointDerivative(c, &g_out_vr, 1, &g_in_vr, 1, &f64, 1, &f64, 1),
            "fmi3GetAdjointDerivative");
    REFUSED(f->EnterConfigurationMode(c), "fmi3EnterConfigurationMode");
    REFUSED(f->ExitConfigurationMode(c), "fmi3ExitConfigurationMode");
    REFUSED(f->GetIntervalDecimal(c, &g_out_vr, 1, &f64, &q), "fmi3GetIntervalDecimal");
    REFUSED(f->GetIntervalFraction(c, &g_out_vr, 1, &u64a, &u64b, &q), "fmi3GetIntervalFraction");
    REFUSED(f->GetShiftDecimal(c, &g_out_vr, 1, &f64), "fmi3GetShiftDecimal");
    REFUSED(f->GetShiftFraction(c, &g_out_vr, 1, &u64a, &u64b), "fmi3GetShiftFraction");
    REFUSED(f->SetIntervalDecimal(c, &g_out_vr, 1, &f64), "fmi3SetIntervalDecimal");
    REFUSED(f->SetIntervalFraction(c, &g_out_vr, 1, &u64a, &u64b), "fmi3SetIntervalFraction");
    REFUSED(f->SetShiftDecimal(c, &g_out_vr, 1, &f64), "fmi3SetShiftDecimal");
    REFUSED(f->SetShiftFraction(c, &g_out_vr, 1, &u64a, &u64b), "fmi3SetShiftFraction");
    REFUSED(f->ActivateModelPartition(c, g_out_vr, 0.0), "fmi3ActivateModelPartition");
    {
        fmi3Float64 d[MAX_N];
        fmi3Boolean e, t;
        REFUSED(f->GetContinuousStateDerivatives(c, d, g_nx), "fmi3GetContinuousStateDerivatives on CS");
        REFUSED(f->SetTime(c, 0.0), "fmi3SetTime on CS");
        REFUSED(f->CompletedIntegratorStep(c, fmi3True, &e, &t), "fmi3CompletedIntegratorStep on CS");
        REFUSED(f->DoStep(c, 0.0, -1e-3, fmi3False, &e, &t, &e, &f64), "fmi3DoStep(h < 0)");
        REFUSED(f->DoStep(c, 0.0, 1e-3, fmi3False, NULL, &t, &e, &f64),
                "fmi3DoStep(eventHandlingNeeded = NULL)");
    }

    /* Not provided: dependencies (they are in the model description's
     * ModelStructure) and output derivatives (maxOutputDerivativeOrder 0). */
    {
        size_t nd = 0, ed[MAX_N], ei[MAX_N];
        fmi3ValueReference ind[MAX_N];
        fmi3DependencyKind kinds[MAX_N];
        fmi3Float64 sens[MAX_N];
        const fmi3Int32 orders[1] = {1};
        REFUSED(f->GetNumberOfVariableDependencies(c, g_out_vr, &nd),
                "fmi3GetNumberOfVariableDependencies");
        REFUSED(f->GetVariableDependencies(c, g_out_vr, ed, ind, ei, kinds, 1),
                "fmi3GetVariableDependencies");
        REFUSED(f->GetOutputDerivatives(c, &g_out_vr, 1, orders, sens, g_out_n),
                "fmi3GetOutputDerivatives");
    }
#undef REFUSED

    /* Provided: the directional derivative of the output by the input. */
    {
        fmi3Float64 seeds[MAX_N], sens[MAX_N];
        size_t i;
        for (i = 0; i < g_in_n; i++) {
            seeds[i] = i == 0 ? 1.0 : 0.0;
        }
        check_status(f->GetDirectionalDerivative(c, &g_out_vr, 1, &g_in_vr, 1, seeds, g_in_n, sens,
                                                 g_out_n),
                     fmi3OK, "fmi3GetDirectionalDerivative(output, input)");
        check(isfinite(sens[0]), "the sensitivity is finite");
    }
    f->FreeInstance(c);
    f->FreeInstance(NULL);
    check(1, "fmi3FreeInstance (refusals) and fmi3FreeInstance(NULL)");
}

int main(int argc, char **argv)
{
    void *lib;
    Fmi3Api f;
    int missing, found;
    unsigned long v[6];
    int i;

    if (argc != 9) {
        fprintf(stderr,
                "usage: %s <lib.so> <instantiationToken> <inputArrayVR> <inputArrayLength> "
                "<outputArrayVR> <outputArrayLength> <nx> <ni>\n",
                argv[0]);
        return 2;
    }
    for (i = 0; i < 6; i++) {
        if (!parse_size(argv[3 + i], &v[i])) {
            fprintf(stderr, "not a number: %s\n", argv[3 + i]);
            return 2;
        }
    }
    g_token = argv[2];
    g_in_vr = (fmi3ValueReference)v[0];
    g_in_n = v[1];
    g_out_vr = (fmi3ValueReference)v[2];
    g_out_n = v[3];
    g_nx = v[4];
    g_ni = v[5];
    if (g_in_n < 2 || g_in_n > MAX_N || g_out_n == 0 || g_out_n > MAX_N || g_nx > MAX_N ||
        g_ni > MAX_N) {
        fprintf(stderr, "array lengths / counts out of range\n");
        return 2;
    }

    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "dlopen(%s): %s\n", argv[1], dlerror());
        return 2;
    }
    missing = fmi3_load(lib, &f);
    found = FMI3_FUNCTION_COUNT - missing;
    if (!check(missing == 0 && found == 75, "all 75 FMI 3.0 functions resolved (%d found)",
               found)) {
        return 2;
    }
    check(f.GetVersion() != NULL && strcmp(f.GetVersion(), fmi3Version) == 0,
          "fmi3GetVersion() = \"%s\"", f.GetVersion() != NULL ? f.GetVersion() : "<null>");

    co_simulation(&f);
    model_exchange(&f);
    refusals(&f);

    check(g_log_bad_env == 0, "every log message carried the instance environment (%d messages)",
          g_log_calls);
    dlclose(lib);
    printf("%d passed, %d failed\n", g_passed, g_failed);
    return g_failed == 0 ? 0 : 1;
}
