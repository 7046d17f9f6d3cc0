/*
 * fmi2_memory_driver.c -- memory check of the FMU binary, meant to run under valgrind.
 *
 * Loads the shared library with dlopen and, across the three models, creates and frees 1000
 * instances (by default) in a rotation of life cycles: freed right after fmi2Instantiate;
 * simulated a few steps with FMU states got, serialized, deserialized (also into an existing
 * state), restored and freed; left with unfreed states for fmi2FreeInstance to release;
 * failing calls (wrong time, NaN value, corrupted and truncated state bytes) followed by
 * fmi2Reset and a new run; instances freed in the error and terminated states; refused
 * instantiations (wrong GUID, bad resource location) that must not leak either; and Model
 * Exchange life cycles: the event iteration, explicit Euler steps over fmi2SetTime,
 * fmi2SetContinuousStates, fmi2GetDerivatives and fmi2GetEventIndicators with the time events
 * the model announces, FMU states saved in continuous-time and in event mode (serialized,
 * deserialized, restored, freed or left to fmi2FreeInstance), and failing ME calls (NaN time,
 * NaN states, wrong nx) followed by fmi2Reset, freed in the error state. The numbers of states
 * and event indicators of each model are found by asking the FMU (a wrong count is refused).
 *
 * Build (against our headers or the official ones):
 *     cc -std=c99 -Wall -Wextra -Werror -Ifmi-headers tests/c/fmi2_memory_driver.c -ldl
 *
 * Usage:
 *     fmi2_memory_driver <lib.so> <GUID plant> <GUID controller> <GUID closed loop> [instances]
 *
 * The GUIDs are those of the three modelDescription.xml files (unzip -p <fmu>
 * modelDescription.xml). Any order of the three GUIDs works. Exit status 0 if every call
 * answered as expected, 1 otherwise, 2 for usage or loading problems.
 *
 * Under valgrind:
 *     valgrind --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite,indirect \
 *         ./fmi2_memory_driver target/release/libpneumatic_robot.so <GUID> <GUID> <GUID>
 */
#define _POSIX_C_SOURCE 200809L

#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "expect.h"
#include "fmi2_api.h"

static long g_messages = 0;
static long g_steps = 0;
static long g_serialized = 0;
static int g_environment_token = 0;

/* Formats every message like a real importer (the message is a printf format with no
 * arguments here); prints nothing, counts. */
static void logger(fmi2ComponentEnvironment env, fmi2String instanceName, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    char buffer[4096];
    va_list args;
    (void)instanceName;
    (void)status;
    (void)category;
    if (env != (fmi2ComponentEnvironment)&g_environment_token) {
        g_failures++;
        fprintf(stderr, "FAIL: logger got a foreign componentEnvironment\n");
    }
    va_start(args, message);
    vsnprintf(buffer, sizeof buffer, message, args);
    va_end(args);
    g_messages++;
}

static const fmi2CallbackFunctions g_callbacks = {
    logger, calloc, free, NULL, (fmi2ComponentEnvironment)&g_environment_token
};

static const char *RESOURCES = "file:///tmp/pneumatic_robot/resources";
#define H 1e-3 /* a whole multiple of the controller's ctrl.Ts */

static fmi2Component instantiate_as(const Fmi2Api *f, const char *guid, int k, fmi2Type type)
{
    char name[32];
    snprintf(name, sizeof name, "mem%d", k);
    return f->Instantiate(name, type, guid, RESOURCES, &g_callbacks, fmi2False, fmi2True);
}


static void init(const Fmi2Api *f, fmi2Component c)
{
    EXPECT(f->SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK, "setup");
    EXPECT(f->EnterInitializationMode(c) == fmi2OK, "enter initialization mode");
    EXPECT(f->ExitInitializationMode(c) == fmi2OK, "exit initialization mode");
}

/* Steps n times from the instance's current time; reads the first 20 Reals after each. */
static void run(const Fmi2Api *f, fmi2Component c, int n)
{
    fmi2ValueReference vr[20];
    fmi2Real value[20];
    fmi2Real t = 0.0;
    int i, k;
    for (i = 0; i < 20; i++) {
        vr[i] = (fmi2ValueReference)i;
    }
    EXPECT(f->GetRealStatus(c, fmi2LastSuccessfulTime, &t) == fmi2OK, "time");
    for (k = 0; k < n; k++) {
        EXPECT(f->DoStep(c, t, H, fmi2True) == fmi2OK, "step at %g", t);
        t += H;
        g_steps++;
        EXPECT(f->GetReal(c, vr, 20, value) == fmi2OK, "get reals");
        for (i = 0; i < 20; i++) {
            EXPECT(isfinite(value[i]), "value %d finite", i);
        }
    }
}

/* Serializes s into a freshly allocated buffer (the caller frees it). */
static fmi2Byte *serialize(const Fmi2Api *f, fmi2Component c, fmi2FMUstate s, size_t *size)
{
    fmi2Byte *bytes;
    *size = 0;
    EXPECT(f->SerializedFMUstateSize(c, s, size) == fmi2OK && *size > 0, "state size");
    bytes = (fmi2Byte *)checked_malloc(*size);
    EXPECT(f->SerializeFMUstate(c, s, bytes, *size) == fmi2OK, "serialize");
    g_serialized++;
    return bytes;
}

/* Simulates with FMU states: get, serialize, deserialize (new and into an existing state),
 * restore; frees them all if free_states, else leaves them to fmi2FreeInstance. */
static void with_states(const Fmi2Api *f, fmi2Component c, int free_states)
{
    fmi2FMUstate s = NULL, d = NULL;
    fmi2Byte *bytes;
    size_t size;
    init(f, c);
    run(f, c, 3);
    EXPECT(f->GetFMUstate(c, &s) == fmi2OK && s != NULL, "get state");
    EXPECT(f->GetFMUstate(c, &s) == fmi2OK, "get state again into the same state");
    bytes = serialize(f, c, s, &size);
    EXPECT(f->DeSerializeFMUstate(c, bytes, size, &d) == fmi2OK && d != NULL, "deserialize");
    EXPECT(f->DeSerializeFMUstate(c, bytes, size, &d) == fmi2OK, "deserialize into the same state");
    run(f, c, 2);
    EXPECT(f->SetFMUstate(c, d) == fmi2OK, "set deserialized state");
    run(f, c, 2);
    EXPECT(f->SetFMUstate(c, s) == fmi2OK, "set state");
    free(bytes);
    if (free_states) {
        EXPECT(f->FreeFMUstate(c, &s) == fmi2OK && s == NULL, "free state");
        EXPECT(f->FreeFMUstate(c, &d) == fmi2OK && d == NULL, "free deserialized state");
    }
}

/* Failing calls, then recovery by fmi2Reset and a new run. */
static void with_errors(const Fmi2Api *f, fmi2Component c)
{
    fmi2FMUstate s = NULL, bad = NULL;
    fmi2Byte *bytes;
    size_t size;
    fmi2ValueReference vr = 0;
    fmi2Real nan = NAN;
    init(f, c);
    run(f, c, 2);
    EXPECT(f->GetFMUstate(c, &s) == fmi2OK, "get state");
    bytes = serialize(f, c, s, &size);
    EXPECT(f->DoStep(c, 42.0, H, fmi2True) == fmi2Error, "wrong communication point");
    EXPECT(f->SetReal(c, &vr, 1, &nan) == fmi2Error, "NaN refused");
    bytes[size / 2] ^= 0x5A;
    EXPECT(f->DeSerializeFMUstate(c, bytes, size, &bad) == fmi2Error && bad == NULL, "corrupted");
    EXPECT(f->DeSerializeFMUstate(c, bytes, size / 3, &bad) == fmi2Error && bad == NULL, "truncated");
    free(bytes);
    EXPECT(f->Reset(c) == fmi2OK, "reset");
    init(f, c);
    run(f, c, 2);
    EXPECT(f->SetFMUstate(c, s) == fmi2OK, "state survives reset");
    EXPECT(f->DoStep(c, -1.0, H, fmi2True) == fmi2Error, "left in the error state");
}

/* ------------------------------------------------------------------------
 * Model Exchange
 * --------------------------------------------------------------------- */

#define ME_MAX 32  /* the FMU's own limit for nx and ni */
#define ME_H 5e-5  /* Euler step: two per sensor and controller sample (1e-4 s) */

static long g_me_steps = 0;
static long g_me_events = 0;

/* The event iteration (in event mode), then continuous-time mode; the next time event or -1. */
static double event_iteration(const Fmi2Api *f, fmi2Component c)
{
    fmi2EventInfo info;
    int n = 0;
    do {
        EXPECT(f->NewDiscreteStates(c, &info) == fmi2OK, "new discrete states");
        n++;
    } while (info.newDiscreteStatesNeeded != fmi2False && n < 10);
    EXPECT(f->EnterContinuousTimeMode(c) == fmi2OK, "enter continuous-time mode");
    g_me_events++;
    return info.nextEventTimeDefined != fmi2False ? info.nextEventTime : -1.0;
}

/* The numbers of continuous states and event indicators of a model, by asking: a wrong count
 * is refused with fmi2Error (the instance is reset and tried with the next count). */
static void me_counts(const Fmi2Api *f, const char *guid, size_t *nx, size_t *ni)
{
    fmi2Real buffer[ME_MAX];
    fmi2Component c = instantiate_as(f, guid, -1, fmi2ModelExchange);
    size_t n;
    *nx = *ni = (size_t)-1;
    EXPECT(c != NULL, "instantiate ME %s", guid);
    if (c == NULL) {
        return;
    }
    for (n = 0; n <= ME_MAX && *nx == (size_t)-1; n++) {
        if (f->GetNominalsOfContinuousStates(c, buffer, n) == fmi2OK) {
            *nx = n;
        } else {
            EXPECT(f->Reset(c) == fmi2OK, "reset after a wrong nx");
        }
    }
    for (n = 0; n <= ME_MAX && *ni == (size_t)-1; n++) {
        init(f, c);
        if (f->GetEventIndicators(c, buffer, n) == fmi2OK) {
            *ni = n;
        }
        EXPECT(f->Reset(c) == fmi2OK, "reset after probing ni");
    }
    EXPECT(*nx <= ME_MAX && *ni <= ME_MAX, "counts of %s found", guid);
    f->FreeInstance(c);
}

/* n Euler steps from t with the time events on the way; returns the new time. */
static double me_run(const Fmi2Api *f, fmi2Component c, size_t nx, size_t ni, double t, int n,
                     double *next_event)
{
    fmi2Real x[ME_MAX], dx[ME_MAX], z[ME_MAX];
    fmi2Boolean enter = fmi2True, terminate = fmi2True;
    size_t i;
    int k;
    EXPECT(f->GetContinuousStates(c, x, nx) == fmi2OK, "get continuous states");
    for (k = 0; k < n; k++) {
        EXPECT(f->SetTime(c, t) == fmi2OK, "set time");
        EXPECT(f->SetContinuousStates(c, x, nx) == fmi2OK, "set continuous states");
        EXPECT(f->GetDerivatives(c, dx, nx) == fmi2OK, "get derivatives");
        for (i = 0; i < nx; i++) {
            x[i] += ME_H * dx[i];
            EXPECT(isfinite(x[i]), "state %d finite", (int)i);
        }
        t += ME_H;
        EXPECT(f->SetTime(c, t) == fmi2OK, "set time");
        EXPECT(f->SetContinuousStates(c, x, nx) == fmi2OK, "set continuous states");
        EXPECT(f->GetEventIndicators(c, z, ni) == fmi2OK, "get event indicators");
        EXPECT(f->CompletedIntegratorStep(c, fmi2True, &enter, &terminate) == fmi2OK &&
                   enter == fmi2False && terminate == fmi2False,
               "completed integrator step");
        g_me_steps++;
        if (*next_event >= 0.0 && t >= *next_event - 1e-12) {
            EXPECT(f->EnterEventMode(c) == fmi2OK, "enter event mode");
            *next_event = event_iteration(f, c);
        }
    }
    return t;
}

/* Initialisation, the first event iteration, and continuous-time mode. */
static double me_init(const Fmi2Api *f, fmi2Component c, size_t nx, double *next_event)
{
    fmi2Real nominal[ME_MAX];
    EXPECT(f->GetNominalsOfContinuousStates(c, nominal, nx) == fmi2OK, "nominals");
    init(f, c);
    *next_event = event_iteration(f, c);
    return 0.0;
}

/* A Model Exchange life cycle with FMU states in continuous-time and in event mode. */
static void me_with_states(const Fmi2Api *f, fmi2Component c, size_t nx, size_t ni, int free_states)
{
    fmi2FMUstate s = NULL, e = NULL, d = NULL;
    fmi2Byte *bytes;
    size_t size;
    double next, t = me_init(f, c, nx, &next);
    t = me_run(f, c, nx, ni, t, 6, &next);
    EXPECT(f->GetFMUstate(c, &s) == fmi2OK && s != NULL, "ME get state (continuous-time mode)");
    bytes = serialize(f, c, s, &size);
    EXPECT(f->DeSerializeFMUstate(c, bytes, size, &d) == fmi2OK && d != NULL, "ME deserialize");
    free(bytes);
    t = me_run(f, c, nx, ni, t, 4, &next);
    EXPECT(f->EnterEventMode(c) == fmi2OK, "enter event mode");
    EXPECT(f->GetFMUstate(c, &e) == fmi2OK && e != NULL, "ME get state (event mode)");
    next = event_iteration(f, c);
    t = me_run(f, c, nx, ni, t, 4, &next);
    EXPECT(f->SetFMUstate(c, e) == fmi2OK, "ME set state (event mode)");
    next = event_iteration(f, c);
    EXPECT(f->SetFMUstate(c, d) == fmi2OK, "ME set deserialized state (continuous-time mode)");
    t = me_run(f, c, nx, ni, 6 * ME_H, 4, &next);
    (void)t;
    if (free_states) {
        EXPECT(f->FreeFMUstate(c, &s) == fmi2OK && s == NULL, "ME free state");
        EXPECT(f->FreeFMUstate(c, &e) == fmi2OK && e == NULL, "ME free event-mode state");
        EXPECT(f->FreeFMUstate(c, &d) == fmi2OK && d == NULL, "ME free deserialized state");
        EXPECT(f->EnterEventMode(c) == fmi2OK, "enter event mode");
        EXPECT(f->Terminate(c) == fmi2OK, "ME terminate");
    }
}

/* Failing Model Exchange calls, fmi2Reset, a new run, and a last failure (freed in error). */
static void me_with_errors(const Fmi2Api *f, fmi2Component c, size_t nx, size_t ni)
{
    fmi2Real x[ME_MAX + 1];
    fmi2EventInfo info;
    size_t i;
    double next, t = me_init(f, c, nx, &next);
    t = me_run(f, c, nx, ni, t, 3, &next);
    EXPECT(f->SetTime(c, NAN) == fmi2Error, "NaN time refused");
    EXPECT(f->Reset(c) == fmi2OK, "reset");
    t = me_init(f, c, nx, &next);
    EXPECT(f->GetContinuousStates(c, x, nx) == fmi2OK, "get continuous states");
    if (nx > 0) {
        x[nx - 1] = NAN;
        EXPECT(f->SetContinuousStates(c, x, nx) == fmi2Error, "NaN state refused");
        EXPECT(f->Reset(c) == fmi2OK, "reset");
        t = me_init(f, c, nx, &next);
    }
    for (i = 0; i <= nx; i++) {
        x[i] = 1.0;
    }
    EXPECT(f->GetDerivatives(c, x, nx + 1) == fmi2Error, "wrong nx refused");
    EXPECT(f->NewDiscreteStates(c, &info) == fmi2Error, "refused in the error state");
    EXPECT(f->Reset(c) == fmi2OK, "reset");
    t = me_init(f, c, nx, &next);
    t = me_run(f, c, nx, ni, t, 3, &next);
    EXPECT(f->DoStep(c, t, H, fmi2True) == fmi2Error, "a CS function in an ME instance");
}

int main(int argc, char **argv)
{
    void *lib;
    Fmi2Api f;
    const char *guids[3];
    int instances = 1000, k;
    size_t nx[3], ni[3];
    fmi2Component c;

    if (argc < 5) {
        fprintf(stderr, "usage: %s <lib.so> <GUID> <GUID> <GUID> [instances]\n", argv[0]);
        return 2;
    }
    guids[0] = argv[2];
    guids[1] = argv[3];
    guids[2] = argv[4];
    if (argc > 5) {
        instances = atoi(argv[5]);
    }
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "dlopen %s: %s\n", argv[1], dlerror());
        return 2;
    }
    if (fmi2_load(lib, &f) != 0) {
        return 2;
    }

    for (k = 0; k < 3; k++) {
        me_counts(&f, guids[k], &nx[k], &ni[k]);
        if (nx[k] > ME_MAX || ni[k] > ME_MAX) {
            fprintf(stderr, "no state or indicator count for %s\n", guids[k]);
            return 1;
        }
    }

    for (k = 0; k < instances; k++) {
        const char *guid = guids[k % 3];
        int cycle = (k / 3) % 9;
        c = instantiate_as(&f, guid, k, cycle >= 6 ? fmi2ModelExchange : fmi2CoSimulation);
        EXPECT(c != NULL, "instantiate %s", guid);
        if (c == NULL) {
            continue;
        }
        switch (cycle) {
        case 0: /* freed right away */
            break;
        case 1: /* states freed by the importer, terminated */
            with_states(&f, c, 1);
            EXPECT(f.Terminate(c) == fmi2OK, "terminate");
            break;
        case 2: /* states left to fmi2FreeInstance */
            with_states(&f, c, 0);
            break;
        case 3: /* errors, reset, rerun; freed in the error state */
            with_errors(&f, c);
            break;
        case 4: /* logging off and on, plain run, freed in step-complete */
            EXPECT(f.SetDebugLogging(c, fmi2True, 0, NULL) == fmi2OK, "debug logging");
            init(&f, c);
            run(&f, c, 5);
            EXPECT(f.SetDebugLogging(c, fmi2False, 0, NULL) == fmi2OK, "logging off");
            break;
        case 5: /* freed in initialisation mode */
            EXPECT(f.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK, "setup");
            EXPECT(f.EnterInitializationMode(c) == fmi2OK, "enter");
            break;
        case 6: /* Model Exchange: states freed by the importer, terminated */
            me_with_states(&f, c, nx[k % 3], ni[k % 3], 1);
            break;
        case 7: /* Model Exchange: states left to fmi2FreeInstance, freed in continuous-time mode */
            me_with_states(&f, c, nx[k % 3], ni[k % 3], 0);
            break;
        default: /* Model Exchange: errors, reset, rerun; freed in the error state */
            me_with_errors(&f, c, nx[k % 3], ni[k % 3]);
            break;
        }
        f.FreeInstance(c);
        /* refused instantiations must not leak either */
        if (k % 50 == 0) {
            c = f.Instantiate("bad", fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}",
                              RESOURCES, &g_callbacks, fmi2False, fmi2True);
            EXPECT(c == NULL, "wrong GUID refused");
            /* any resource location gives an instance (the FMUs need no resources) */
            c = f.Instantiate("odd", fmi2CoSimulation, guid, "http://example.com/x", &g_callbacks,
                              fmi2False, fmi2True);
            EXPECT(c != NULL, "any resource location accepted");
            f.FreeInstance(c);
            c = f.Instantiate("odd", fmi2CoSimulation, guid, NULL, &g_callbacks, fmi2False, fmi2True);
            EXPECT(c != NULL, "NULL resource location accepted");
            f.FreeInstance(c);
            c = f.Instantiate("bad", (fmi2Type)2, guid, RESOURCES, &g_callbacks, fmi2False,
                              fmi2True);
            EXPECT(c == NULL, "fmuType 2 refused");
        }
    }
    f.FreeInstance(NULL);

    printf("fmi2_memory_driver: %d instances over 3 models (a third Model Exchange), %ld steps, %ld ME steps, %ld ME events, %ld states serialized, %ld log messages, %d failures\n",
           instances, g_steps, g_me_steps, g_me_events, g_serialized, g_messages, g_failures);
    /* No dlclose: the library's lazily built tables (variable declarations, GUIDs) live for the
     * life of the process, like any static data; after dlclose valgrind would report that
     * once-per-load memory as lost. Per-instance memory is what this driver checks. */
    return g_failures == 0 ? 0 : 1;
}
