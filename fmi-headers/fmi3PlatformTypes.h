/*
 * fmi3PlatformTypes.h -- FMI 3.0 basic platform types.
 *
 * Project-written declaration of the data types used by the FMI 3.0
 * interface (FMI 3.0 standard, section 2.2.2). FMI 3.0 fixes the widths of
 * all integer types (<stdint.h>) and uses C99 bool for Boolean and Clock,
 * so this file can be used in place of the header published with the
 * standard.
 */
#ifndef fmi3PlatformTypes_h
#define fmi3PlatformTypes_h

#include <stdbool.h>
#include <stdint.h>

/* Opaque handles. */
typedef void *fmi3Instance;            /* one FMU instance                  */
typedef void *fmi3InstanceEnvironment; /* importer data passed to callbacks */
typedef void *fmi3FMUState;            /* a saved copy of an instance state */

/* Variable handle from modelDescription.xml. */
typedef uint32_t fmi3ValueReference;

/* Floating point and fixed-width integer value types. */
typedef float fmi3Float32;
typedef double fmi3Float64;
typedef int8_t fmi3Int8;
typedef uint8_t fmi3UInt8;
typedef int16_t fmi3Int16;
typedef uint16_t fmi3UInt16;
typedef int32_t fmi3Int32;
typedef uint32_t fmi3UInt32;
typedef int64_t fmi3Int64;
typedef uint64_t fmi3UInt64;

/* Logical values and clock ticks: C99 bool. */
typedef bool fmi3Boolean;
typedef bool fmi3Clock;

/* Text: NUL-terminated, UTF-8. */
typedef char fmi3Char;
typedef const fmi3Char *fmi3String;

/* Binary data: bytes whose length travels separately (valueSizes). */
typedef uint8_t fmi3Byte;
typedef const fmi3Byte *fmi3Binary;

/* Values of fmi3Boolean and fmi3Clock. */
#define fmi3True true
#define fmi3False false
#define fmi3ClockActive true
#define fmi3ClockInactive false

#endif /* fmi3PlatformTypes_h */
