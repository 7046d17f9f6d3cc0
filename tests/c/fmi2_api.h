/* The FMI 2.0 function table of the C test programs: all 44 functions (the 34 of
 * Co-Simulation and the 10 of Model Exchange), resolved with dlsym from a loaded FMU binary
 * through the function types of fmi2Functions.h (include that first). Member names omit the
 * "fmi2" prefix so the name macros of fmi2Functions.h never touch them. */
#ifndef FMI2_API_H
#define FMI2_API_H

#include "fmi_api.h"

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

/* The table Fmi2Api, FMI2_FUNCTION_COUNT (44), and fmi2_load(lib, api) (see FMI_DEFINE_API). */
#define FMI_API_PREFIX fmi2
FMI_DEFINE_API(Fmi2Api, FMI2_FUNCTION_COUNT, fmi2_load, FMI2_ALL_FUNCTIONS)
#undef FMI_API_PREFIX

#endif
