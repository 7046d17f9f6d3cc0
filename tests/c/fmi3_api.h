/* The FMI 3.0 function table of the C test programs: all 75 functions (fmi3GetVersion ...
 * fmi3ActivateModelPartition), resolved with dlsym from a loaded FMU binary through the
 * function types of fmi3Functions.h (include that first). Member names omit the "fmi3"
 * prefix so the name macros of fmi3Functions.h never touch them. */
#ifndef FMI3_API_H
#define FMI3_API_H

#include "fmi_api.h"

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

/* The table Fmi3Api, FMI3_FUNCTION_COUNT (75), and fmi3_load(lib, api) (see FMI_DEFINE_API). */
#define FMI_API_PREFIX fmi3
FMI_DEFINE_API(Fmi3Api, FMI3_FUNCTION_COUNT, fmi3_load, FMI3_ALL_FUNCTIONS)
#undef FMI_API_PREFIX

#endif
