/* Shared by the C test programs: resolve "fmi2<name>" from a loaded library into the struct
 * member <name>, with the header's function-pointer type fmi2<name>TYPE, counting what is
 * missing. Member names omit the "fmi2" prefix so the name macros of fmi2Functions.h never
 * touch them. */
#ifndef FMI_LOAD_H
#define FMI_LOAD_H

#include <dlfcn.h>
#include <stdio.h>

#define FMI_LOAD(table, lib, missing, name)                                    \
    do {                                                                       \
        (table)->name = (fmi2##name##TYPE *)dlsym((lib), "fmi2" #name);        \
        if ((table)->name == NULL) {                                           \
            fprintf(stderr, "missing symbol: fmi2" #name "\n");                \
            (missing)++;                                                       \
        }                                                                      \
    } while (0)

#endif
