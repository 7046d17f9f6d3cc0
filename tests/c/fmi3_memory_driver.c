/*
 * fmi3_memory_driver.c -- memory check of the FMI 3.0 side of the FMU binary, meant to run
 * under valgrind (as fmi2_memory_driver.c does for FMI 2.0).
 *
 * Loads the shared library with dlopen and, across the three models, creates and frees
 * instances (300 by default) in a rotation of FMI 3 life cycles: freed right after
 * instantiation; Co-Simulation steps with FMU states got, serialized, deserialized (also into
 * an existing state), restored and freed, or left for fmi3FreeInstance; failing calls (wrong
 * communication point, NaN input, corrupted and truncated state bytes, an illegal call)
 * followed by fmi3Reset and a new run, instances freed in the error and terminated states;
 * Co-Simulation with eventModeUsed (Event Mode, fmi3UpdateDiscreteStates, fmi3EnterStepMode);
 * Model Exchange: the event iteration, explicit Euler steps over fmi3SetTime,
 * fmi3SetContinuousStates, fmi3GetContinuousStateDerivatives and fmi3GetEventIndicators with
 * the time events, FMU states saved in Continuous-Time and Event Mode; failing ME calls (NaN
 * time, NaN states, wrong nContinuousStates) then fmi3Reset; and refused instantiations (wrong
 * token, Scheduled Execution) that must not leak either.
 *
 * Build:
 *     cc -std=c99 -Wall -Wextra -Werror -Ifmi-headers tests/c/fmi3_memory_driver.c -ldl
 *
 * Usage (for each of the three models: instantiation token, FMI 3 value reference and
 * length of a Float64 input array, of a Float64 output):
 *     fmi3_memory_driver <lib.so> {<token> <inVR> <inN> <outVR> <outN>}x3 [instances]
 *
 * Exit status 0 if every call answered as expected, 1 otherwise, 2 for usage or loading
 * problems.
 */
#define _POSIX_C_SOURCE 200809L

#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "expect.h"
#include "fmi3_api.h"

static long g_messages = 0;
static long g_steps = 0;
static long g_me_steps = 0;
static long g_serialized = 0;
static int g_environment_token = 0;

/* Reads every message (so valgrind sees uninitialised bytes in it); prints nothing, counts. */
static void log_message(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                        fmi3String message)
{
    (void)status;
    if (env != (fmi3InstanceEnvironment)&g_environment_token) {
        g_failures++;
        fprintf(stderr, "FAIL: logger got a foreign instanceEnvironment\n");
    }
    if (strlen(message) + strlen(category) == 0) {
        g_failures++;
    }
    g_messages++;
}

typedef struct {
    const char *token;
    fmi3ValueReference in_vr, out_vr;
    size_t in_n, out_n;
} Model;

#define MAX_N 64
static const double H = 1e-3;

static fmi3Instance instantiate_cs(const Fmi3Api *f, const Model *m, fmi3Boolean events)
{
    return f->InstantiateCoSimulation("mem3", m->token, NULL, fmi3False, fmi3False, events,
                                      fmi3False, NULL, 0,
                                      (fmi3InstanceEnvironment)&g_environment_token,
                                      log_message, NULL);
}

static fmi3Instance instantiate_me(const Fmi3Api *f, const Model *m)
{
    return f->InstantiateModelExchange("mem3", m->token, NULL, fmi3False, fmi3False,
                                       (fmi3InstanceEnvironment)&g_environment_token,
                                       log_message);
}

static void init(const Fmi3Api *f, fmi3Instance c, const Model *m)
{
    fmi3Float64 u[MAX_N];
    size_t i;
    EXPECT(f->EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0) == fmi3OK,
           "EnterInitializationMode");
    for (i = 0; i < m->in_n; i++) {
        u[i] = 1e-4 * (double)(i + 1);
    }
    EXPECT(f->SetFloat64(c, &m->in_vr, 1, u, m->in_n) == fmi3OK, "SetFloat64 input");
    EXPECT(f->ExitInitializationMode(c) == fmi3OK, "ExitInitializationMode");
}

/* n CS steps from t; returns the time reached. */
static double run(const Fmi3Api *f, fmi3Instance c, const Model *m, double t, int n)
{
    fmi3Boolean e, term, early;
    fmi3Float64 last = t, y[MAX_N];
    int k;
    for (k = 0; k < n; k++) {
        EXPECT(f->DoStep(c, t, H, fmi3False, &e, &term, &early, &last) == fmi3OK, "DoStep");
        t = last;
        EXPECT(f->GetFloat64(c, &m->out_vr, 1, y, m->out_n) == fmi3OK, "GetFloat64 output");
        g_steps++;
    }
    return t;
}

static fmi3Byte *serialize(const Fmi3Api *f, fmi3Instance c, fmi3FMUState s, size_t *size)
{
    fmi3Byte *bytes;
    *size = 0;
    EXPECT(f->SerializedFMUStateSize(c, s, size) == fmi3OK, "SerializedFMUStateSize");
    bytes = (fmi3Byte *)checked_malloc(*size > 0 ? *size : 1);
    EXPECT(f->SerializeFMUState(c, s, bytes, *size) == fmi3OK, "SerializeFMUState");
    g_serialized++;
    return bytes;
}

/* FMU states: get, serialize, deserialize (new and into an existing state), restore; freed
 * here or left for fmi3FreeInstance. */
static void with_states(const Fmi3Api *f, fmi3Instance c, const Model *m, double t, int free_states)
{
    fmi3FMUState s = NULL, d = NULL;
    fmi3Byte *bytes;
    size_t size;
    EXPECT(f->GetFMUState(c, &s) == fmi3OK, "GetFMUState");
    t = run(f, c, m, t, 3);
    EXPECT(f->GetFMUState(c, &s) == fmi3OK, "GetFMUState into an existing state");
    bytes = serialize(f, c, s, &size);
    EXPECT(f->DeserializeFMUState(c, bytes, size, &d) == fmi3OK, "DeserializeFMUState");
    EXPECT(f->DeserializeFMUState(c, bytes, size, &d) == fmi3OK, "DeserializeFMUState into d");
    free(bytes);
    run(f, c, m, t, 2);
    EXPECT(f->SetFMUState(c, d) == fmi3OK, "SetFMUState");
    run(f, c, m, t, 2);
    if (free_states) {
        EXPECT(f->FreeFMUState(c, &s) == fmi3OK && s == NULL, "FreeFMUState s");
        EXPECT(f->FreeFMUState(c, &d) == fmi3OK && d == NULL, "FreeFMUState d");
    }
}

/* Failing calls, each followed by fmi3Reset and a new initialisation. */
static void with_errors(const Fmi3Api *f, fmi3Instance c, const Model *m)
{
    fmi3Boolean e, term, early;
    fmi3Float64 last, u[MAX_N];
    fmi3FMUState s = NULL, d = NULL;
    fmi3Byte *bytes;
    size_t size, i;

    EXPECT(f->DoStep(c, 0.5, H, fmi3False, &e, &term, &early, &last) == fmi3Error, "DoStep wrong t");
    EXPECT(f->Reset(c) == fmi3OK, "Reset");
    init(f, c, m);
    for (i = 0; i < m->in_n; i++) {
        u[i] = NAN;
    }
    EXPECT(f->SetFloat64(c, &m->in_vr, 1, u, m->in_n) == fmi3Error, "SetFloat64 NaN");
    EXPECT(f->Reset(c) == fmi3OK, "Reset");
    init(f, c, m);
    run(f, c, m, 0.0, 2);
    EXPECT(f->GetFMUState(c, &s) == fmi3OK, "GetFMUState");
    bytes = serialize(f, c, s, &size);
    EXPECT(f->DeserializeFMUState(c, bytes, size / 2, &d) == fmi3Error && d == NULL,
           "truncated bytes");
    EXPECT(f->Reset(c) == fmi3OK, "Reset");
    bytes[size / 3] ^= 0x3C;
    bytes[size - 1] ^= 0xC3;
    EXPECT(f->DeserializeFMUState(c, bytes, size, &d) == fmi3Error && d == NULL,
           "corrupted bytes");
    free(bytes);
    EXPECT(f->Reset(c) == fmi3OK, "Reset");
    init(f, c, m);
    run(f, c, m, 0.0, 2);
    EXPECT(f->EnterInitializationMode(c, fmi3False, 0.0, 0.0, fmi3False, 0.0) == fmi3Error,
           "illegal call");
    /* s is left for fmi3FreeInstance, freed in the error state */
}

static void co_simulation(const Fmi3Api *f, const Model *m, int k)
{
    fmi3Instance c = instantiate_cs(f, m, (fmi3Boolean)(k % 5 == 4));
    double t;
    EXPECT(c != NULL, "InstantiateCoSimulation");
    if (c == NULL) {
        return;
    }
    switch (k % 5) {
    case 0: /* freed right away */
        break;
    case 1:
        init(f, c, m);
        t = run(f, c, m, 0.0, 3);
        with_states(f, c, m, t, 1);
        EXPECT(f->Terminate(c) == fmi3OK, "Terminate");
        break;
    case 2:
        init(f, c, m);
        t = run(f, c, m, 0.0, 2);
        with_states(f, c, m, t, 0);
        break;
    case 3:
        init(f, c, m);
        with_errors(f, c, m);
        break;
    case 4: { /* eventModeUsed */
        fmi3Boolean need, term, nom, val, def;
        fmi3Float64 next;
        init(f, c, m);
        EXPECT(f->UpdateDiscreteStates(c, &need, &term, &nom, &val, &def, &next) == fmi3OK,
               "UpdateDiscreteStates CS");
        EXPECT(f->EnterStepMode(c) == fmi3OK, "EnterStepMode");
        t = run(f, c, m, 0.0, 3);
        EXPECT(f->EnterEventMode(c) == fmi3OK, "EnterEventMode CS");
        EXPECT(f->EnterStepMode(c) == fmi3OK, "EnterStepMode again");
        run(f, c, m, t, 2);
        EXPECT(f->Reset(c) == fmi3OK, "Reset");
        break;
    }
    }
    f->FreeInstance(c);
}

/* Model Exchange: the event iteration, then Continuous-Time Mode; the next time event. */
static double event_iteration(const Fmi3Api *f, fmi3Instance c)
{
    fmi3Boolean need = fmi3True, term, nom, val, def = fmi3False;
    fmi3Float64 next = -1.0;
    int i;
    for (i = 0; i < 10 && need; i++) {
        EXPECT(f->UpdateDiscreteStates(c, &need, &term, &nom, &val, &def, &next) == fmi3OK,
               "UpdateDiscreteStates");
    }
    EXPECT(f->EnterContinuousTimeMode(c) == fmi3OK, "EnterContinuousTimeMode");
    return def ? next : -1.0;
}

static double me_run(const Fmi3Api *f, fmi3Instance c, size_t nx, size_t ni, double t, int n,
                     double *next)
{
    fmi3Float64 x[MAX_N], dx[MAX_N], z[MAX_N];
    fmi3Boolean enter, term;
    const double h = 1e-4;
    size_t i;
    int k;
    EXPECT(f->GetContinuousStates(c, x, nx) == fmi3OK, "GetContinuousStates");
    for (k = 0; k < n; k++) {
        EXPECT(f->GetContinuousStateDerivatives(c, dx, nx) == fmi3OK, "derivatives");
        for (i = 0; i < nx; i++) {
            x[i] += h * dx[i];
        }
        t += h;
        EXPECT(f->SetTime(c, t) == fmi3OK, "SetTime");
        EXPECT(f->SetContinuousStates(c, x, nx) == fmi3OK, "SetContinuousStates");
        EXPECT(f->GetEventIndicators(c, z, ni) == fmi3OK, "GetEventIndicators");
        EXPECT(f->CompletedIntegratorStep(c, fmi3True, &enter, &term) == fmi3OK, "Completed");
        if (enter || (*next >= 0.0 && t >= *next - 1e-12)) {
            EXPECT(f->EnterEventMode(c) == fmi3OK, "EnterEventMode");
            *next = event_iteration(f, c);
            EXPECT(f->GetContinuousStates(c, x, nx) == fmi3OK, "GetContinuousStates");
        }
        g_me_steps++;
    }
    return t;
}

static void model_exchange(const Fmi3Api *f, const Model *m, int k)
{
    fmi3Instance c = instantiate_me(f, m);
    size_t nx = 0, ni = 0;
    double next, t;
    EXPECT(c != NULL, "InstantiateModelExchange");
    if (c == NULL) {
        return;
    }
    EXPECT(f->GetNumberOfContinuousStates(c, &nx) == fmi3OK && nx <= MAX_N, "nx");
    EXPECT(f->GetNumberOfEventIndicators(c, &ni) == fmi3OK && ni <= MAX_N, "ni");
    if (k % 3 != 0) {
        init(f, c, m);
        next = event_iteration(f, c);
        t = me_run(f, c, nx, ni, 0.0, 20, &next);
    }
    if (k % 3 == 1) { /* FMU states in Continuous-Time and Event Mode */
        fmi3FMUState s = NULL, e = NULL, d = NULL;
        fmi3Byte *bytes;
        size_t size;
        EXPECT(f->GetFMUState(c, &s) == fmi3OK, "GetFMUState CT");
        t = me_run(f, c, nx, ni, t, 5, &next);
        EXPECT(f->EnterEventMode(c) == fmi3OK, "EnterEventMode");
        EXPECT(f->GetFMUState(c, &e) == fmi3OK, "GetFMUState EM");
        bytes = serialize(f, c, e, &size);
        EXPECT(f->DeserializeFMUState(c, bytes, size, &d) == fmi3OK, "DeserializeFMUState");
        free(bytes);
        next = event_iteration(f, c);
        EXPECT(f->SetFMUState(c, s) == fmi3OK, "SetFMUState CT");
        me_run(f, c, nx, ni, t, 5, &next);
        EXPECT(f->FreeFMUState(c, &s) == fmi3OK, "FreeFMUState");
        if (k % 2 == 0) {
            EXPECT(f->FreeFMUState(c, &e) == fmi3OK, "FreeFMUState");
            EXPECT(f->FreeFMUState(c, &d) == fmi3OK, "FreeFMUState");
        }
        EXPECT(f->Terminate(c) == fmi3OK, "Terminate ME");
    } else if (k % 3 == 2) { /* failing ME calls */
        fmi3Float64 x[MAX_N + 1];
        size_t i;
        EXPECT(f->SetTime(c, NAN) == fmi3Error, "SetTime NaN");
        EXPECT(f->Reset(c) == fmi3OK, "Reset");
        init(f, c, m);
        next = event_iteration(f, c);
        EXPECT(f->GetContinuousStates(c, x, nx) == fmi3OK, "GetContinuousStates");
        if (nx > 0) {
            for (i = 0; i < nx; i++) {
                x[i] = NAN;
            }
            EXPECT(f->SetContinuousStates(c, x, nx) == fmi3Error, "SetContinuousStates NaN");
            EXPECT(f->Reset(c) == fmi3OK, "Reset");
            init(f, c, m);
            next = event_iteration(f, c);
        }
        EXPECT(f->GetContinuousStates(c, x, nx + 1) == fmi3Error, "wrong nx");
        /* freed in the error state */
    }
    f->FreeInstance(c);
}

int main(int argc, char **argv)
{
    void *lib;
    Fmi3Api f;
    Model models[3];
    int i, n = 300;

    if (argc != 17 && argc != 18) {
        fprintf(stderr,
                "usage: %s <lib.so> {<token> <inVR> <inN> <outVR> <outN>}x3 [instances]\n",
                argv[0]);
        return 2;
    }
    for (i = 0; i < 3; i++) {
        models[i].token = argv[2 + 5 * i];
        models[i].in_vr = (fmi3ValueReference)strtoul(argv[3 + 5 * i], NULL, 10);
        models[i].in_n = (size_t)strtoul(argv[4 + 5 * i], NULL, 10);
        models[i].out_vr = (fmi3ValueReference)strtoul(argv[5 + 5 * i], NULL, 10);
        models[i].out_n = (size_t)strtoul(argv[6 + 5 * i], NULL, 10);
        if (models[i].in_n == 0 || models[i].in_n > MAX_N || models[i].out_n == 0 ||
            models[i].out_n > MAX_N) {
            fprintf(stderr, "bad array length for model %d\n", i);
            return 2;
        }
    }
    if (argc == 18) {
        n = atoi(argv[17]);
    }
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 2;
    }
    if (fmi3_load(lib, &f) != 0) {
        return 2;
    }
    for (i = 0; i < n; i++) {
        const Model *m = &models[i % 3];
        int k = i / 3;
        if (k % 10 == 9) {
            /* refused instantiations */
            Model wrong = *m;
            wrong.token = "{00000000-0000-0000-0000-000000000000}";
            EXPECT(instantiate_cs(&f, &wrong, fmi3False) == NULL, "wrong token CS");
            EXPECT(instantiate_me(&f, &wrong) == NULL, "wrong token ME");
            EXPECT(f.InstantiateScheduledExecution("mem3", m->token, NULL, fmi3False, fmi3False,
                                                   (fmi3InstanceEnvironment)&g_environment_token,
                                                   log_message, NULL, NULL, NULL) == NULL,
                   "Scheduled Execution refused");
        } else if (k % 2 == 0) {
            co_simulation(&f, m, k / 2);
        } else {
            model_exchange(&f, m, k / 2);
        }
    }
    printf("fmi3 memory driver: %d instances, %ld CS steps, %ld ME steps, %ld serializations, "
           "%ld messages, %d failures\n",
           n, g_steps, g_me_steps, g_serialized, g_messages, g_failures);
    /* No dlclose (as in fmi2_memory_driver.c): the library's lazily built tables (declarations,
     * the FMI 3 views) live for the life of the process; after dlclose valgrind would report
     * that once-per-load memory as lost. Per-instance memory is what this driver checks. */
    return g_failures == 0 ? 0 : 1;
}
