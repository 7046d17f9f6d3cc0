/*
 * fmi2_abi_check.c -- C-side ABI check of an FMI 2.0 FMU binary (Co-Simulation
 * and Model Exchange).
 *
 * Loads the shared library with dlopen, resolves all 44 FMI 2.0 functions (the
 * 34 a Co-Simulation importer uses and the 10 of Model Exchange) through the
 * function types of "fmi2Functions.h", and calls every one of them, checking
 * the results against the behaviour expected from our FMU.
 *
 * Build (against our headers or the official ones, both must work):
 *     gcc -std=c99 -Wall -Wextra -Werror -I<headers> tests/c/fmi2_abi_check.c -ldl
 *
 * Usage:
 *     fmi2_abi_check <lib.so> <GUID> <resourceURI>
 *                   <realInputVR> <realOutputVR> <integerParamVR> <booleanParamVR>
 *                   [<nx> <ni>]
 *
 * <nx> and <ni> are the model's numbers of continuous states and event
 * indicators (default 7 and 14, the plant's); realOutputVR must be the first
 * continuous state (phi[1] of the plant).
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

#include "fmi2Functions.h"
#include "check.h"
#include "fmi2_api.h"

/* ------------------------------------------------------------------------
 * Check bookkeeping
 * --------------------------------------------------------------------- */

static const char *status_name(fmi2Status s)
{
    switch (s) {
    case fmi2OK:      return "fmi2OK";
    case fmi2Warning: return "fmi2Warning";
    case fmi2Discard: return "fmi2Discard";
    case fmi2Error:   return "fmi2Error";
    case fmi2Fatal:   return "fmi2Fatal";
    case fmi2Pending: return "fmi2Pending";
    default:          return "<invalid fmi2Status>";
    }
}

/* Checks that a call returned the expected status; `what` names the call. */
static int check_status(fmi2Status got, fmi2Status expected, const char *what)
{
    return check(got == expected, "%s -> %s (expected %s)", what,
                 status_name(got), status_name(expected));
}

/* ------------------------------------------------------------------------
 * Importer callbacks
 * --------------------------------------------------------------------- */

/* Object whose address is passed as componentEnvironment; the logger checks
 * that the FMU hands exactly this pointer back. */
static int g_environment_token = 42;

static int g_log_calls = 0;       /* number of logger invocations */
static int g_log_bad_env = 0;     /* invocations with a wrong componentEnvironment */

/* printf-style logger: formats the message with its variadic arguments and
 * prints it prefixed by instance name, status and category. */
static void logger(fmi2ComponentEnvironment componentEnvironment,
                   fmi2String instanceName, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    char buffer[2048];
    va_list args;

    g_log_calls++;
    if (componentEnvironment != (fmi2ComponentEnvironment)&g_environment_token) {
        g_log_bad_env++;
    }

    buffer[0] = '\0';
    if (message != NULL) {
        va_start(args, message);
        vsnprintf(buffer, sizeof buffer, message, args);
        va_end(args);
    }

    printf("  [log] %s %s %s: %s\n",
           instanceName != NULL ? instanceName : "<null>",
           status_name(status),
           category != NULL ? category : "<null>",
           buffer);
    fflush(stdout);
}

/* The FMU may keep a pointer to this table until fmi2FreeInstance, so it has
 * static storage. The members are const, hence the initializer. */
static const fmi2CallbackFunctions g_callbacks = {
    logger,                                        /* logger               */
    calloc,                                        /* allocateMemory       */
    free,                                          /* freeMemory           */
    NULL,                                          /* stepFinished (sync)  */
    (fmi2ComponentEnvironment)&g_environment_token /* componentEnvironment */
};

/* ------------------------------------------------------------------------
 * Helpers
 * --------------------------------------------------------------------- */

/* Parses a non-negative decimal value reference; returns 0 on failure. */
static int parse_vr(const char *text, fmi2ValueReference *vr)
{
    char *end = NULL;
    unsigned long value;

    errno = 0;
    value = strtoul(text, &end, 10);
    if (errno != 0 || end == text || *end != '\0' || text[0] == '-' ||
        value > (unsigned long)(fmi2ValueReference)-1) {
        return 0;
    }
    *vr = (fmi2ValueReference)value;
    return 1;
}

/* Step-mode setup used at start and after every Reset: SetupExperiment
 * (no tolerance, start 0, stop 1), Enter- and ExitInitializationMode. */
static void initialize(const Fmi2Api *f, fmi2Component c)
{
    check_status(f->SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 1.0), fmi2OK,
                 "fmi2SetupExperiment(tol=no, start=0, stop=1)");
    check_status(f->EnterInitializationMode(c), fmi2OK, "fmi2EnterInitializationMode");
    check_status(f->ExitInitializationMode(c), fmi2OK, "fmi2ExitInitializationMode");
}

/* After a call that is expected to fail with fmi2Error the instance is in
 * the error state: fmi2Reset returns it to "instantiated", then it is set
 * up again so that the following checks start from step mode. */
static void reset_and_reinitialize(const Fmi2Api *f, fmi2Component c, const char *after)
{
    char what[160];

    snprintf(what, sizeof what, "fmi2Reset (after %s)", after);
    check_status(f->Reset(c), fmi2OK, what);
    initialize(f, c);
}

/* Compares two strings, treating NULL as a mismatch. */
static int same_string(const char *got, const char *expected)
{
    return got != NULL && strcmp(got, expected) == 0;
}

/* Largest nx or ni this check handles (the FMU's own limit is 32). */
#define ME_MAX 32

/* The event iteration of FMI 2.0 section 3.2.3 (the instance is in event
 * mode), then continuous-time mode. Returns the next time event or -1. */
static double event_iteration(const Fmi2Api *f, fmi2Component c, const char *when)
{
    fmi2EventInfo info;
    char what[160];
    int iterations = 0;

    memset(&info, 0xFF, sizeof info);
    do {
        snprintf(what, sizeof what, "fmi2NewDiscreteStates (%s)", when);
        if (!check_status(f->NewDiscreteStates(c, &info), fmi2OK, what)) {
            return -1.0;
        }
        iterations++;
    } while (info.newDiscreteStatesNeeded != fmi2False && iterations < 10);
    check(info.newDiscreteStatesNeeded == fmi2False && info.terminateSimulation == fmi2False &&
              info.valuesOfContinuousStatesChanged == fmi2False &&
              info.nominalsOfContinuousStatesChanged == fmi2False,
          "event iteration (%s) settles in %d iteration(s), no state or nominal change", when,
          iterations);
    snprintf(what, sizeof what, "fmi2EnterContinuousTimeMode (%s)", when);
    check_status(f->EnterContinuousTimeMode(c), fmi2OK, what);
    return info.nextEventTimeDefined != fmi2False ? info.nextEventTime : -1.0;
}

/* Model Exchange: one instance through initialisation, the first event
 * iteration, explicit Euler steps over fmi2SetTime / fmi2SetContinuousStates /
 * fmi2GetDerivatives with the time events it announces, the inquiries, the
 * refusals (wrong nx, a co-simulation function), an FMU state, and shutdown. */
static void model_exchange(const Fmi2Api *f, const char *guid, const char *resource_uri,
                           fmi2ValueReference vr_state, size_t nx, size_t ni)
{
    fmi2Component c;
    fmi2Real x[ME_MAX], dx[ME_MAX], z[ME_MAX], nominal[ME_MAX], x_saved[ME_MAX];
    const double h = 1e-5;
    double t = 0.0, next_event;
    size_t i;
    int k, ok, events = 0;
    fmi2Boolean enter = fmi2True, terminate = fmi2True;
    fmi2FMUstate state = NULL;
    fmi2Real y = NAN;

    if (!check(nx <= ME_MAX && ni <= ME_MAX, "nx = %lu and ni = %lu fit the check's buffers",
               (unsigned long)nx, (unsigned long)ni)) {
        return;
    }
    c = f->Instantiate("abi_check_me", fmi2ModelExchange, guid, resource_uri, &g_callbacks,
                       fmi2False, fmi2True);
    if (!check(c != NULL, "fmi2Instantiate(fmi2ModelExchange) returns an instance")) {
        return;
    }
    check_status(f->GetNominalsOfContinuousStates(c, nominal, nx), fmi2OK,
                 "fmi2GetNominalsOfContinuousStates (instantiated)");
    for (ok = 1, i = 0; i < nx; i++) ok = ok && nominal[i] > 0.0 && isfinite(nominal[i]);
    check(ok, "the nominals are positive and finite");
    check_status(f->SetupExperiment(c, fmi2True, 1e-6, 0.0, fmi2False, 0.0), fmi2OK,
                 "ME fmi2SetupExperiment");
    check_status(f->EnterInitializationMode(c), fmi2OK, "ME fmi2EnterInitializationMode");
    check_status(f->GetContinuousStates(c, x, nx), fmi2OK,
                 "fmi2GetContinuousStates (initialization mode)");
    check_status(f->ExitInitializationMode(c), fmi2OK, "ME fmi2ExitInitializationMode");
    next_event = event_iteration(f, c, "after initialisation");
    check(next_event > 0.0, "a time event is announced after t = 0 (%g)", next_event);

    check_status(f->GetContinuousStates(c, x, nx), fmi2OK, "fmi2GetContinuousStates");
    check_status(f->GetEventIndicators(c, z, ni), fmi2OK, "fmi2GetEventIndicators");
    for (ok = 1, i = 0; i < ni; i++) ok = ok && isfinite(z[i]);
    check(ok, "the %lu event indicators are finite", (unsigned long)ni);

    ok = 1;
    for (k = 0; k < 100 && ok; k++) {
        ok = f->SetTime(c, t) == fmi2OK && f->SetContinuousStates(c, x, nx) == fmi2OK &&
             f->GetDerivatives(c, dx, nx) == fmi2OK;
        for (i = 0; i < nx && ok; i++) {
            ok = isfinite(dx[i]);
            x[i] += h * dx[i];
        }
        t += h;
        ok = ok && f->SetTime(c, t) == fmi2OK && f->SetContinuousStates(c, x, nx) == fmi2OK &&
             f->GetEventIndicators(c, z, ni) == fmi2OK &&
             f->CompletedIntegratorStep(c, fmi2True, &enter, &terminate) == fmi2OK &&
             enter == fmi2False && terminate == fmi2False;
        if (ok && next_event > 0.0 && t >= next_event - 1e-12) {
            ok = f->EnterEventMode(c) == fmi2OK;
            next_event = event_iteration(f, c, "time event");
            events++;
        }
    }
    check(ok, "100 Euler steps of %g s with SetTime/SetContinuousStates/GetDerivatives/"
              "GetEventIndicators/CompletedIntegratorStep and %d time events", h, events);
    check_status(f->GetReal(c, &vr_state, 1, &y), fmi2OK, "ME fmi2GetReal(first state)");
    check(y == x[0], "the output of the first state is the state set (%.17g, %.17g)", y, x[0]);

    /* An FMU state in continuous-time mode: restored, the derivatives agree. */
    check_status(f->GetFMUstate(c, &state), fmi2OK, "ME fmi2GetFMUstate (continuous-time mode)");
    check_status(f->GetDerivatives(c, dx, nx), fmi2OK, "ME fmi2GetDerivatives");
    for (i = 0; i < nx; i++) x_saved[i] = x[i] + 1e-3 * nominal[i];
    check_status(f->SetContinuousStates(c, x_saved, nx), fmi2OK, "ME fmi2SetContinuousStates (moved)");
    check_status(f->SetFMUstate(c, state), fmi2OK, "ME fmi2SetFMUstate");
    check_status(f->GetContinuousStates(c, x_saved, nx), fmi2OK, "ME fmi2GetContinuousStates (restored)");
    for (ok = 1, i = 0; i < nx; i++) ok = ok && x_saved[i] == x[i];
    check(ok, "the restored states are those saved");
    check_status(f->FreeFMUstate(c, &state), fmi2OK, "ME fmi2FreeFMUstate");

    /* Refusals: a wrong nx, a co-simulation function. */
    if (nx > 0) {
        check_status(f->GetDerivatives(c, dx, nx - 1), fmi2Error, "fmi2GetDerivatives(nx - 1)");
        check_status(f->Reset(c), fmi2OK, "ME fmi2Reset");
        check_status(f->SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK,
                     "ME fmi2SetupExperiment (after reset)");
        check_status(f->EnterInitializationMode(c), fmi2OK, "ME fmi2EnterInitializationMode");
        check_status(f->ExitInitializationMode(c), fmi2OK, "ME fmi2ExitInitializationMode");
        event_iteration(f, c, "after reset");
    }
    check_status(f->DoStep(c, t, 1e-3, fmi2True), fmi2Error, "fmi2DoStep in an ME instance");
    check_status(f->Reset(c), fmi2OK, "ME fmi2Reset (after fmi2DoStep)");
    check_status(f->SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), fmi2OK,
                 "ME fmi2SetupExperiment (again)");
    check_status(f->EnterInitializationMode(c), fmi2OK, "ME fmi2EnterInitializationMode (again)");
    check_status(f->ExitInitializationMode(c), fmi2OK, "ME fmi2ExitInitializationMode (again)");
    check_status(f->EnterEventMode(c), fmi2OK, "fmi2EnterEventMode (in event mode)");
    check_status(f->Terminate(c), fmi2OK, "ME fmi2Terminate (event mode)");
    check_status(f->GetDerivatives(c, dx, nx), fmi2OK, "fmi2GetDerivatives (terminated)");
    f->FreeInstance(c);
    check(1, "ME fmi2FreeInstance returned");
}

/* ------------------------------------------------------------------------
 * Main test sequence
 * --------------------------------------------------------------------- */

int main(int argc, char **argv)
{
    const char *lib_path, *guid, *resource_uri;
    fmi2ValueReference vr_in, vr_out, vr_int, vr_bool;
    const fmi2ValueReference vr_unknown = 999999;
    const double h = 1e-3;       /* communication step size */
    int steps = 0;               /* steps taken: current time = steps * h */
    void *lib;
    Fmi2Api f;
    fmi2Component c;
    int log_calls_before, i;
    size_t nx = 7, ni = 14;

    if (argc != 8 && argc != 10) {
        fprintf(stderr,
                "usage: %s <lib.so> <GUID> <resourceURI> <realInputVR> "
                "<realOutputVR> <integerParamVR> <booleanParamVR> [<nx> <ni>]\n",
                argc > 0 ? argv[0] : "fmi2_abi_check");
        return 2;
    }
    if (argc == 10) {
        nx = (size_t)strtoul(argv[8], NULL, 10);
        ni = (size_t)strtoul(argv[9], NULL, 10);
    }
    lib_path = argv[1];
    guid = argv[2];
    resource_uri = argv[3];
    if (!parse_vr(argv[4], &vr_in) || !parse_vr(argv[5], &vr_out) ||
        !parse_vr(argv[6], &vr_int) || !parse_vr(argv[7], &vr_bool)) {
        fprintf(stderr, "value references must be non-negative integers\n");
        return 2;
    }

    /* --- Load the library and resolve all 44 functions --------------- */
    lib = dlopen(lib_path, RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "dlopen(%s) failed: %s\n", lib_path, dlerror());
        return 2;
    }
    memset(&f, 0, sizeof f);
    {
        int missing = fmi2_load(lib, &f);
        if (missing > 0) {
            fprintf(stderr, "%d of 44 FMI 2.0 symbols missing in %s\n", missing, lib_path);
            dlclose(lib);
            return 2;
        }
    }
    check(FMI2_FUNCTION_COUNT == 44, "all 44 FMI 2.0 symbols (Co-Simulation and Model Exchange) resolved");

    /* --- Inquiry functions ------------------------------------------- */
    {
        const char *platform = f.GetTypesPlatform();
        const char *version = f.GetVersion();
        check(same_string(platform, "default") && same_string(platform, fmi2TypesPlatform),
              "fmi2GetTypesPlatform() == \"default\" (got \"%s\")",
              platform != NULL ? platform : "<null>");
        check(same_string(version, "2.0") && same_string(version, fmi2Version),
              "fmi2GetVersion() == \"2.0\" (got \"%s\")",
              version != NULL ? version : "<null>");
    }

    /* --- Instantiation must be refused for a wrong GUID / fmuType ---- */
    log_calls_before = g_log_calls;
    c = f.Instantiate("abi_check_bad_guid", fmi2CoSimulation,
                      "{00000000-0000-0000-0000-000000000000}", resource_uri,
                      &g_callbacks, fmi2False, fmi2True);
    check(c == NULL, "fmi2Instantiate with wrong GUID returns NULL");
    check(g_log_calls > log_calls_before, "fmi2Instantiate with wrong GUID logs a message");
    if (c != NULL) {
        f.FreeInstance(c);
    }

    c = f.Instantiate("abi_check_bad_type", (fmi2Type)2, guid, resource_uri,
                      &g_callbacks, fmi2False, fmi2True);
    check(c == NULL, "fmi2Instantiate with fmuType 2 returns NULL");
    if (c != NULL) {
        f.FreeInstance(c);
    }

    /* --- Model Exchange ---------------------------------------------- */
    model_exchange(&f, guid, resource_uri, vr_out, nx, ni);

    /* --- The real instance ------------------------------------------- */
    c = f.Instantiate("abi_check", fmi2CoSimulation, guid, resource_uri,
                      &g_callbacks, fmi2False, fmi2True);
    if (!check(c != NULL, "fmi2Instantiate(fmi2CoSimulation, GUID %s) returns an instance",
               guid)) {
        /* Nothing else can be tested without an instance. */
        printf("%d passed, %d failed\n", g_passed, g_failed);
        dlclose(lib);
        return 1;
    }

    check_status(f.SetDebugLogging(c, fmi2True, 0, NULL), fmi2OK,
                 "fmi2SetDebugLogging(on, 0 categories)");

    initialize(&f, c);

    /* --- Real variables ---------------------------------------------- */
    {
        const fmi2Real u = 0.0;
        fmi2Real y = NAN;
        fmi2Real dummy = 0.0;

        check_status(f.SetReal(c, &vr_in, 1, &u), fmi2OK, "fmi2SetReal(realInputVR, 0.0)");
        check_status(f.GetReal(c, &vr_out, 1, &y), fmi2OK, "fmi2GetReal(realOutputVR)");
        check(isfinite(y), "fmi2GetReal(realOutputVR) value is finite (got %g)", y);

        check_status(f.GetReal(c, &vr_unknown, 1, &dummy), fmi2Error,
                     "fmi2GetReal(vr 999999)");
        reset_and_reinitialize(&f, c, "fmi2GetReal with unknown vr");
    }

    /* --- Integer, Boolean, String variables -------------------------- */
    {
        fmi2Integer iv = 0;
        fmi2Boolean bv = fmi2False;
        fmi2String sv = NULL;
        const fmi2Integer iv_in = 0;
        const fmi2Boolean bv_in = fmi2False;
        const fmi2String sv_in = "";
        const fmi2ValueReference no_vr = 0; /* valid array, never read (nvr = 0) */

        check_status(f.GetInteger(c, &vr_int, 1, &iv), fmi2OK, "fmi2GetInteger(integerParamVR)");
        check_status(f.GetBoolean(c, &vr_bool, 1, &bv), fmi2OK, "fmi2GetBoolean(booleanParamVR)");
        check_status(f.GetString(c, &no_vr, 0, &sv), fmi2OK, "fmi2GetString(nvr = 0)");
        check_status(f.SetInteger(c, &no_vr, 0, &iv_in), fmi2OK, "fmi2SetInteger(nvr = 0)");
        check_status(f.SetBoolean(c, &no_vr, 0, &bv_in), fmi2OK, "fmi2SetBoolean(nvr = 0)");
        check_status(f.SetString(c, &no_vr, 0, &sv_in), fmi2OK, "fmi2SetString(nvr = 0)");
    }

    /* --- Stepping and status inquiry --------------------------------- */
    for (i = 0; i < 10; i++) {
        char what[96];
        snprintf(what, sizeof what, "fmi2DoStep(t = %.3f, h = %g) #%d", steps * h, h, i + 1);
        if (check_status(f.DoStep(c, steps * h, h, fmi2True), fmi2OK, what)) {
            steps++;
        }
    }
    {
        fmi2Real t = -1.0;
        fmi2Status s = fmi2Fatal;
        fmi2Boolean terminated = fmi2True;
        fmi2Integer iv = 0;
        fmi2String sv = NULL;
        double diff;

        check_status(f.GetRealStatus(c, fmi2LastSuccessfulTime, &t), fmi2OK,
                     "fmi2GetRealStatus(fmi2LastSuccessfulTime)");
        diff = t - 0.01;
        check(diff < 1e-9 && diff > -1e-9, "fmi2LastSuccessfulTime == 0.01 (got %.17g)", t);

        check_status(f.GetStatus(c, fmi2DoStepStatus, &s), fmi2OK,
                     "fmi2GetStatus(fmi2DoStepStatus)");
        check(s == fmi2OK, "fmi2DoStepStatus value == fmi2OK (got %s)", status_name(s));

        check_status(f.GetBooleanStatus(c, fmi2Terminated, &terminated), fmi2OK,
                     "fmi2GetBooleanStatus(fmi2Terminated)");
        check(terminated == fmi2False, "fmi2Terminated value == fmi2False (got %d)", terminated);

        check_status(f.GetIntegerStatus(c, fmi2DoStepStatus, &iv), fmi2Discard,
                     "fmi2GetIntegerStatus (no integer status defined)");
        check_status(f.GetStringStatus(c, fmi2PendingStatus, &sv), fmi2Discard,
                     "fmi2GetStringStatus(fmi2PendingStatus) (no asynchronous step)");
    }

    /* --- FMU state: get, serialize, deserialize, restore ------------- */
    {
        fmi2FMUstate s1 = NULL, s2 = NULL, s3 = NULL;
        size_t size = 0;
        fmi2Byte *buffer = NULL;
        fmi2Real y1 = NAN, y2 = NAN;
        const double t_saved = steps * h;

        check_status(f.GetFMUstate(c, &s1), fmi2OK, "fmi2GetFMUstate");
        check(s1 != NULL, "fmi2GetFMUstate returns a non-NULL state");

        check_status(f.SerializedFMUstateSize(c, s1, &size), fmi2OK, "fmi2SerializedFMUstateSize");
        check(size > 0, "serialized FMU state size > 0 (got %lu)", (unsigned long)size);

        if (size > 0) {
            buffer = (fmi2Byte *)malloc(size);
        }
        if (check(buffer != NULL, "allocate %lu-byte serialization buffer", (unsigned long)size)) {
            check_status(f.SerializeFMUstate(c, s1, buffer, size), fmi2OK, "fmi2SerializeFMUstate");

            /* One step from the saved point, remember the output. */
            check_status(f.DoStep(c, t_saved, h, fmi2False), fmi2OK,
                         "fmi2DoStep from saved point (first time)");
            check_status(f.GetReal(c, &vr_out, 1, &y1), fmi2OK, "fmi2GetReal y1");

            /* Rebuild the state from bytes, restore it, redo the step. */
            check_status(f.DeSerializeFMUstate(c, buffer, size, &s2), fmi2OK,
                         "fmi2DeSerializeFMUstate(valid bytes)");
            check_status(f.SetFMUstate(c, s2), fmi2OK, "fmi2SetFMUstate(deserialized state)");
            check_status(f.DoStep(c, t_saved, h, fmi2False), fmi2OK,
                         "fmi2DoStep from saved point (after restore)");
            check_status(f.GetReal(c, &vr_out, 1, &y2), fmi2OK, "fmi2GetReal y2");
            check(y1 == y2, "output after restore is identical (y1 = %.17g, y2 = %.17g)", y1, y2);

            /* A corrupted byte must be detected. */
            buffer[size / 2] = (fmi2Byte)(buffer[size / 2] ^ 0x5A);
            check_status(f.DeSerializeFMUstate(c, buffer, size, &s3), fmi2Error,
                         "fmi2DeSerializeFMUstate(corrupted bytes)");
            reset_and_reinitialize(&f, c, "fmi2DeSerializeFMUstate with corrupted bytes");
            if (s3 != NULL) {
                printf("note: failed fmi2DeSerializeFMUstate still returned a state; freeing it\n");
                f.FreeFMUstate(c, &s3);
            }
        }
        free(buffer);

        check_status(f.FreeFMUstate(c, &s1), fmi2OK, "fmi2FreeFMUstate(saved state)");
        check_status(f.FreeFMUstate(c, &s2), fmi2OK, "fmi2FreeFMUstate(deserialized state)");
    }

    /* --- Directional derivatives (provided) and capabilities this FMU does not provide --- */
    {
        const fmi2Real dv_known = 1.0;
        fmi2Real dv_unknown = 0.0;
        const fmi2Integer order = 1;
        const fmi2Real derivative_in = 0.0;
        fmi2Real derivative_out = 0.0;

        /* The plant provides directional derivatives: the output phi[1] has no direct
           dependency on the input mdot[1] (it is a state), so its derivative is exactly 0. */
        dv_unknown = -1.0;
        check_status(f.GetDirectionalDerivative(c, &vr_out, 1, &vr_in, 1, &dv_known, &dv_unknown),
                     fmi2OK, "fmi2GetDirectionalDerivative(d phi[1] / d mdot[1])");
        check(dv_unknown == 0.0, "fmi2GetDirectionalDerivative(d phi[1] / d mdot[1]) = %g (expected 0)",
              dv_unknown);
        check_status(f.GetDirectionalDerivative(c, &vr_out, 1, &vr_int, 1, &dv_known, &dv_unknown),
                     fmi2Error, "fmi2GetDirectionalDerivative(known = a parameter)");
        reset_and_reinitialize(&f, c, "fmi2GetDirectionalDerivative");

        check_status(f.SetRealInputDerivatives(c, &vr_in, 1, &order, &derivative_in),
                     fmi2Error, "fmi2SetRealInputDerivatives (not provided)");
        reset_and_reinitialize(&f, c, "fmi2SetRealInputDerivatives");

        check_status(f.GetRealOutputDerivatives(c, &vr_out, 1, &order, &derivative_out),
                     fmi2Error, "fmi2GetRealOutputDerivatives (not provided)");
        reset_and_reinitialize(&f, c, "fmi2GetRealOutputDerivatives");

        check_status(f.CancelStep(c), fmi2Error, "fmi2CancelStep (not provided)");
        reset_and_reinitialize(&f, c, "fmi2CancelStep");
    }

    /* --- Model Exchange functions in a Co-Simulation instance: refused */
    {
        fmi2Real x[ME_MAX];
        check_status(f.EnterEventMode(c), fmi2Error, "fmi2EnterEventMode in a CS instance");
        reset_and_reinitialize(&f, c, "fmi2EnterEventMode");
        check_status(f.GetContinuousStates(c, x, nx), fmi2Error,
                     "fmi2GetContinuousStates in a CS instance");
        reset_and_reinitialize(&f, c, "fmi2GetContinuousStates");
    }

    /* --- Shutdown ----------------------------------------------------- */
    check_status(f.Terminate(c), fmi2OK, "fmi2Terminate");
    f.FreeInstance(c);
    check(1, "fmi2FreeInstance returned");

    check(g_log_calls > 0, "logger was called (%d calls)", g_log_calls);
    check(g_log_bad_env == 0,
          "logger always received our componentEnvironment (%d mismatches)", g_log_bad_env);

    dlclose(lib);

    printf("%d passed, %d failed\n", g_passed, g_failed);
    return g_failed == 0 ? 0 : 1;
}
