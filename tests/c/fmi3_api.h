/* The FMI 3.0 function table of the C test programs: all 75 functions (fmi3GetVersion ...
 * fmi3ActivateModelPartition), resolved with dlsym from a loaded FMU binary through the
 * function types of fmi3Functions.h (include that first). Member names omit the "fmi3"
 * prefix so the name macros of fmi3Functions.h never touch them. */
#ifndef FMI3_API_H
#define FMI3_API_H

#include <dlfcn.h>
#include <stdio.h>
#include <string.h>

#define FMI3_ALL_FUNCTIONS(X)                                                  \
    X(GetVersion) X(SetDebugLogging) X(InstantiateModelExchange)               \
    X(InstantiateCoSimulation) X(InstantiateScheduledExecution) X(FreeInstance) \
    X(EnterInitializationMode) X(ExitInitializationMode) X(EnterEventMode)     \
    X(Terminate) X(Reset)                                                      \
    X(GetFloat32) X(GetFloat64) X(GetInt8) X(GetUInt8) X(GetInt16)             \
    X(GetUInt16) X(GetInt32) X(GetUInt32) X(GetInt64) X(GetUInt64)             \
    X(GetBoolean) X(GetString) X(GetBinary) X(GetClock)                        \
    X(SetFloat32) X(SetFloat64) X(SetInt8) X(SetUInt8) X(SetInt16)             \
    X(SetUInt16) X(SetInt32) X(SetUInt32) X(SetInt64) X(SetUInt64)             \
    X(SetBoolean) X(SetString) X(SetBinary) X(SetClock)                        \
    X(GetNumberOfVariableDependencies) X(GetVariableDependencies)              \
    X(GetFMUState) X(SetFMUState) X(FreeFMUState) X(SerializedFMUStateSize)    \
    X(SerializeFMUState) X(DeserializeFMUState) X(GetDirectionalDerivative)    \
    X(GetAdjointDerivative) X(EnterConfigurationMode) X(ExitConfigurationMode) \
    X(GetIntervalDecimal) X(GetIntervalFraction) X(GetShiftDecimal)            \
    X(GetShiftFraction) X(SetIntervalDecimal) X(SetIntervalFraction)           \
    X(SetShiftDecimal) X(SetShiftFraction) X(EvaluateDiscreteStates)           \
    X(UpdateDiscreteStates) X(EnterContinuousTimeMode)                         \
    X(CompletedIntegratorStep) X(SetTime) X(SetContinuousStates)               \
    X(GetContinuousStateDerivatives) X(GetEventIndicators)                     \
    X(GetContinuousStates) X(GetNominalsOfContinuousStates)                    \
    X(GetNumberOfEventIndicators) X(GetNumberOfContinuousStates)               \
    X(EnterStepMode) X(GetOutputDerivatives) X(DoStep)                         \
    X(ActivateModelPartition)

#define FMI3_MEMBER(name) fmi3##name##TYPE *name;
typedef struct {
    FMI3_ALL_FUNCTIONS(FMI3_MEMBER)
} Fmi3Api;
#undef FMI3_MEMBER

#define FMI3_COUNT(name) +1
/* The number of functions in the table (75). */
enum { FMI3_FUNCTION_COUNT = 0 FMI3_ALL_FUNCTIONS(FMI3_COUNT) };
#undef FMI3_COUNT

/* Fills the table; returns the number of symbols that could not be found (each named on
 * stderr, its member NULL). A data pointer from dlsym is converted to a function pointer
 * through memcpy (ISO C has no direct conversion). */
static int fmi3_load(void *lib, Fmi3Api *api)
{
    int missing = 0;
    void *symbol;
#define FMI3_LOAD(name)                                                        \
    symbol = dlsym(lib, "fmi3" #name);                                         \
    if (symbol == NULL) {                                                      \
        fprintf(stderr, "missing symbol: fmi3" #name "\n");                    \
        missing++;                                                             \
        api->name = NULL;                                                      \
    } else {                                                                   \
        memcpy(&api->name, &symbol, sizeof symbol);                            \
    }
    FMI3_ALL_FUNCTIONS(FMI3_LOAD)
#undef FMI3_LOAD
    return missing;
}

#endif
