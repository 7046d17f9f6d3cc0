/*
 * fmi2TypesPlatform.h -- FMI 2.0 basic platform types.
 *
 * Project-written declaration of the scalar types used by the FMI 2.0
 * interface (FMI 2.0 standard, section 2.1.2). Type names, sizes and the
 * platform string are those required by the standard, so this file can be
 * used in place of the header published with the standard.
 */
#ifndef fmi2TypesPlatform_h
#define fmi2TypesPlatform_h

/* Platform identifier returned by fmi2GetTypesPlatform(). */
#define fmi2TypesPlatform "default"

/* Opaque handles. */
typedef void *fmi2Component;            /* one FMU instance                 */
typedef void *fmi2ComponentEnvironment; /* importer data passed to callbacks */
typedef void *fmi2FMUstate;             /* a saved copy of an instance state */

/* Scalar value types. */
typedef unsigned int fmi2ValueReference; /* variable handle from modelDescription.xml */
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;                 /* only fmi2True / fmi2False */
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;      /* NUL-terminated, UTF-8 */
typedef char fmi2Byte;                   /* element of a serialized FMU state */

/* Values of fmi2Boolean. */
#define fmi2True 1
#define fmi2False 0

#endif /* fmi2TypesPlatform_h */
