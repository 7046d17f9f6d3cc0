/*
 * test_logger.c -- the fmi2CallbackLogger of the Rust tests and benchmarks.
 *
 * fmi2CallbackLogger is variadic, and Rust cannot define a variadic function on stable; a
 * non-variadic function called through the variadic type is undefined behaviour. So the logger
 * is this C function, which formats the message like a real importer does (the FMU passes it as
 * a printf format with every '%' escaped as "%%" and no arguments) and hands the formatted text
 * to a non-variadic sink.
 *
 * componentEnvironment must point to a struct whose first member is an fmi_test_log_target;
 * the sink gets that pointer back, so the caller can reach the rest of its struct.
 *
 * Compiled by tests/support/build.rs (crate fmi_test_support, a dev-dependency only).
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2FunctionTypes.h"

typedef void fmi_test_log_sink(void *environment, fmi2String instanceName, int status,
                               fmi2String category, fmi2String format, fmi2String formatted);

typedef struct {
    fmi_test_log_sink *sink;
} fmi_test_log_target;

void fmi_test_logger(fmi2ComponentEnvironment componentEnvironment, fmi2String instanceName,
                     fmi2Status status, fmi2String category, fmi2String message, ...)
{
    const fmi_test_log_target *target = (const fmi_test_log_target *)componentEnvironment;
    va_list args;
    va_list measure;
    int length;
    char *formatted;

    if (target == NULL || target->sink == NULL || message == NULL) {
        return;
    }
    va_start(args, message);
    va_copy(measure, args);
    length = vsnprintf(NULL, 0, message, measure);
    va_end(measure);
    if (length < 0) {
        va_end(args);
        /* An invalid format: hand on the raw text so the test sees what arrived. */
        target->sink(componentEnvironment, instanceName, (int)status, category, message, message);
        return;
    }
    formatted = malloc((size_t)length + 1);
    if (formatted == NULL) {
        va_end(args);
        abort();
    }
    vsnprintf(formatted, (size_t)length + 1, message, args);
    va_end(args);
    target->sink(componentEnvironment, instanceName, (int)status, category, message, formatted);
    free(formatted);
}
