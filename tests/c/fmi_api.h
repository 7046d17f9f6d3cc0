/* The function tables of the C test programs (fmi2_api.h, fmi3_api.h): a struct with one
 * function pointer per FMI function, filled with dlsym from a loaded FMU binary. */
#ifndef FMI_API_H
#define FMI_API_H

#include <dlfcn.h>
#include <stdio.h>
#include <string.h>

/* Looks `name` up in `lib` and stores it in the function pointer `member` points to (NULL if
 * it is missing, which is named on stderr); returns 1 if it is missing, else 0. A data
 * pointer from dlsym is converted to a function pointer through memcpy (ISO C has no direct
 * conversion; POSIX gives both the same representation). */
static int fmi_resolve(void *lib, const char *name, void *member)
{
    void *symbol = dlsym(lib, name);
    if (symbol == NULL) {
        fprintf(stderr, "missing symbol: %s\n", name);
    }
    memcpy(member, &symbol, sizeof symbol);
    return symbol == NULL;
}

/* For the count of a function list. */
#define FMI_ONE(name) +1

/* Defines, for the X-macro LIST of function names: the struct Type (a member per name, by
 * MEMBER), the enum constant COUNT_NAME (how many names), and `static int load(void *lib,
 * Type *api)`, which fills the table (each name by LOAD, which adds 1 to `missing` for a
 * symbol it cannot find) and returns the number of functions that could not be found. */
#define FMI_DEFINE_API(Type, COUNT_NAME, load, LIST, MEMBER, LOAD)             \
    typedef struct {                                                           \
        LIST(MEMBER)                                                           \
    } Type;                                                                    \
    enum { COUNT_NAME = 0 LIST(FMI_ONE) };                                     \
    static int load(void *lib, Type *api)                                      \
    {                                                                          \
        int missing = 0;                                                       \
        LIST(LOAD)                                                             \
        return missing;                                                        \
    }

#endif
