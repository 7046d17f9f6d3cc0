/* The FMI 2.0 function table of the C test programs: all 44 functions (the 34 of
 * Co-Simulation and the 10 of Model Exchange), resolved with dlsym from a loaded FMU binary
 * through the function types of fmi2Functions.h (include that first). Member names omit the
 * "fmi2" prefix so the name macros of fmi2Functions.h never touch them. */
#ifndef FMI2_API_H
#define FMI2_API_H

#include <dlfcn.h>
#include <stdio.h>
#include <string.h>

#define FMI2_ALL_FUNCTIONS(X)                                                  \
    X(GetTypesPlatform) X(GetVersion) X(SetDebugLogging) X(Instantiate)        \
    X(FreeInstance) X(SetupExperiment) X(EnterInitializationMode)              \
    X(ExitInitializationMode) X(Terminate) X(Reset)                            \
    X(GetReal) X(GetInteger) X(GetBoolean) X(GetString)                        \
    X(SetReal) X(SetInteger) X(SetBoolean) X(SetString)                        \
    X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate) X(SerializedFMUstateSize)    \
    X(SerializeFMUstate) X(DeSerializeFMUstate) X(GetDirectionalDerivative)    \
    X(SetRealInputDerivatives) X(GetRealOutputDerivatives) X(DoStep)           \
    X(CancelStep) X(GetStatus) X(GetRealStatus) X(GetIntegerStatus)            \
    X(GetBooleanStatus) X(GetStringStatus)                                     \
    /* Model Exchange */                                                       \
    X(EnterEventMode) X(NewDiscreteStates) X(EnterContinuousTimeMode)          \
    X(CompletedIntegratorStep) X(SetTime) X(SetContinuousStates)               \
    X(GetDerivatives) X(GetEventIndicators) X(GetContinuousStates)             \
    X(GetNominalsOfContinuousStates)

#define FMI2_MEMBER(name) fmi2##name##TYPE *name;
typedef struct {
    FMI2_ALL_FUNCTIONS(FMI2_MEMBER)
} Fmi2Api;
#undef FMI2_MEMBER

#define FMI2_COUNT(name) +1
/* The number of functions in the table (44). */
enum { FMI2_FUNCTION_COUNT = 0 FMI2_ALL_FUNCTIONS(FMI2_COUNT) };
#undef FMI2_COUNT

/* Fills the table; returns the number of symbols that could not be found (each named on
 * stderr, its member NULL). A data pointer from dlsym is converted to a function pointer
 * through memcpy (ISO C has no direct conversion). */
static int fmi2_load(void *lib, Fmi2Api *api)
{
    int missing = 0;
    void *symbol;
#define FMI2_LOAD(name)                                                        \
    symbol = dlsym(lib, "fmi2" #name);                                         \
    if (symbol == NULL) {                                                      \
        fprintf(stderr, "missing symbol: fmi2" #name "\n");                    \
        missing++;                                                             \
        api->name = NULL;                                                      \
    } else {                                                                   \
        memcpy(&api->name, &symbol, sizeof symbol);                            \
    }
    FMI2_ALL_FUNCTIONS(FMI2_LOAD)
#undef FMI2_LOAD
    return missing;
}

#endif
