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

/* Token pasting and stringizing after expansion (of FMI_API_PREFIX). */
#define FMI_PASTE3(a, b, c) a##b##c
#define FMI_CAT3(a, b, c) FMI_PASTE3(a, b, c)
#define FMI_STRINGIZE(a) #a
#define FMI_STR(a) FMI_STRINGIZE(a)

/* A table member: a pointer of the function type <prefix><name>TYPE named <name>. */
#define FMI_MEMBER(name) FMI_CAT3(FMI_API_PREFIX, name, TYPE) *name;
/* Resolves <prefix><name> into the member <name>, counting a missing one. */
#define FMI_LOAD(name) missing += fmi_resolve(lib, FMI_STR(FMI_API_PREFIX) #name, &api->name);

/* Defines, for the X-macro LIST of function names without their prefix (FMI_API_PREFIX, to be
 * defined as fmi2 or fmi3 where this is used): the struct Type (a member per name), the enum
 * constant COUNT_NAME (how many names), and `static int load(void *lib, Type *api)`, which
 * fills the table and returns the number of functions that could not be found (each named on
 * stderr, its member NULL). */
#define FMI_DEFINE_API(Type, COUNT_NAME, load, LIST)                           \
    typedef struct {                                                           \
        LIST(FMI_MEMBER)                                                       \
    } Type;                                                                    \
    enum { COUNT_NAME = 0 LIST(FMI_ONE) };                                     \
    static int load(void *lib, Type *api)                                      \
    {                                                                          \
        int missing = 0;                                                       \
        LIST(FMI_LOAD)                                                         \
        return missing;                                                        \
    }

#endif
