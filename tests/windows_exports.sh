#!/usr/bin/env bash
# Checks the win64 binaries of the FMUs.
#   1. Every binaries/win64/<modelIdentifier>.dll exports all 44 FMI 2.0 functions, Co-Simulation
#      and Model Exchange (read with objdump -p).
#   2. Where Wine and the MinGW-w64 compiler are installed, under Wine: a small loader built with
#      MinGW LoadLibrary's each DLL, GetProcAddress's the 44 functions, instantiates the model by
#      its GUID and takes ten steps; and tests/c/fmi2_abi_check.c (the C ABI check that
#      `cargo xtask test` runs on the Linux binary, Model Exchange included) runs on
#      PneumaticRobotPlant's DLL.
#   3. The FMI 3.0 FMUs beside them (<dir>/fmi3/<modelIdentifier>.fmu): every
#      binaries/x86_64-windows/<modelIdentifier>.dll exports all 75 FMI 3.0 functions, and under
#      Wine tests/c/fmi3_abi_check.c runs on PneumaticRobotPlant's FMI 3 DLL with the arguments
#      in FMI3_ABI_ARGS (token, mdot VR and length, phi VR and length, nx, ni; set by
#      `cargo xtask test`).
#
# Usage: bash tests/windows_exports.sh [FMU...]        (default: target/fmu/*.fmu)
#   REQUIRE_WIN64=1  fail, instead of skipping, when no FMU has a win64 binary
#   REQUIRE_WINE=1   fail, instead of skipping, when Wine or MinGW-w64 is missing
#   SKIP_WINE=1      only check the export tables
# Prints PASS/FAIL/SKIP lines and finally "N passed, M failed, K skipped"; exits non-zero on a failure.
set -euo pipefail
cd "$(dirname "$0")/.."

FUNCTIONS="fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate fmi2Reset
fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal fmi2SetInteger fmi2SetBoolean
fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate fmi2SerializedFMUstateSize
fmi2SerializeFMUstate fmi2DeSerializeFMUstate fmi2GetDirectionalDerivative
fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives fmi2DoStep fmi2CancelStep fmi2GetStatus
fmi2GetRealStatus fmi2GetIntegerStatus fmi2GetBooleanStatus fmi2GetStringStatus
fmi2EnterEventMode fmi2NewDiscreteStates fmi2EnterContinuousTimeMode fmi2CompletedIntegratorStep
fmi2SetTime fmi2SetContinuousStates fmi2GetEventIndicators fmi2GetContinuousStates
fmi2GetDerivatives fmi2GetNominalsOfContinuousStates"
FUNCTIONS3="fmi3GetVersion fmi3SetDebugLogging fmi3InstantiateModelExchange fmi3InstantiateCoSimulation
fmi3InstantiateScheduledExecution fmi3FreeInstance fmi3EnterInitializationMode fmi3ExitInitializationMode
fmi3EnterEventMode fmi3Terminate fmi3Reset fmi3GetFloat32 fmi3GetFloat64 fmi3GetInt8 fmi3GetUInt8
fmi3GetInt16 fmi3GetUInt16 fmi3GetInt32 fmi3GetUInt32 fmi3GetInt64 fmi3GetUInt64 fmi3GetBoolean
fmi3GetString fmi3GetBinary fmi3GetClock fmi3SetFloat32 fmi3SetFloat64 fmi3SetInt8 fmi3SetUInt8
fmi3SetInt16 fmi3SetUInt16 fmi3SetInt32 fmi3SetUInt32 fmi3SetInt64 fmi3SetUInt64 fmi3SetBoolean
fmi3SetString fmi3SetBinary fmi3SetClock fmi3GetNumberOfVariableDependencies fmi3GetVariableDependencies
fmi3GetFMUState fmi3SetFMUState fmi3FreeFMUState fmi3SerializedFMUStateSize fmi3SerializeFMUState
fmi3DeserializeFMUState fmi3GetDirectionalDerivative fmi3GetAdjointDerivative fmi3EnterConfigurationMode
fmi3ExitConfigurationMode fmi3GetIntervalDecimal fmi3GetIntervalFraction fmi3GetShiftDecimal
fmi3GetShiftFraction fmi3SetIntervalDecimal fmi3SetIntervalFraction fmi3SetShiftDecimal
fmi3SetShiftFraction fmi3EvaluateDiscreteStates fmi3UpdateDiscreteStates fmi3EnterContinuousTimeMode
fmi3CompletedIntegratorStep fmi3SetTime fmi3SetContinuousStates fmi3GetContinuousStateDerivatives
fmi3GetEventIndicators fmi3GetContinuousStates fmi3GetNominalsOfContinuousStates
fmi3GetNumberOfEventIndicators fmi3GetNumberOfContinuousStates fmi3EnterStepMode fmi3GetOutputDerivatives
fmi3DoStep fmi3ActivateModelPartition"
INSTALL="rustup target add x86_64-pc-windows-gnu && apt-get install gcc-mingw-w64-x86-64, then cargo xtask fmu"

passed=0 failed=0 skipped=0
pass() { echo "PASS: $*"; passed=$((passed + 1)); }
fail() { echo "FAIL: $*"; failed=$((failed + 1)); }
skip() { echo "SKIP: $*"; skipped=$((skipped + 1)); }
finish() {
  echo "$passed passed, $failed failed, $skipped skipped"
  if [ "$failed" -eq 0 ]; then exit 0; else exit 1; fi
}
# A missing prerequisite $2: a failure if the variable named $1 is 1, else a skip.
unavailable() {
  if [ "${!1:-0}" = 1 ]; then fail "$2 ($1=1)"; else skip "$2"; fi
}
# Unzips the FMU $1 into the folder $2 if it holds the DLL $3 (else returns 1).
unzip_with_dll() {
  unzip -l "$1" "$3" >/dev/null 2>&1 || return 1
  mkdir -p "$2"
  unzip -q -o "$1" -d "$2"
}

work=$(mktemp -d)
export WINEPREFIX="$work/wineprefix" WINEDEBUG=-all WINEARCH=win64 WINEDLLOVERRIDES="mscoree,mshtml="
cleanup() {
  if [ -d "$WINEPREFIX" ] && command -v wineserver >/dev/null 2>&1; then wineserver -k >/dev/null 2>&1 || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

if [ $# -gt 0 ]; then fmus=("$@"); else fmus=(target/fmu/*.fmu); fi
with_dll=()
for fmu in "${fmus[@]}"; do
  [ -f "$fmu" ] || { fail "$fmu does not exist (run cargo xtask fmu)"; continue; }
  id=$(basename "$fmu" .fmu)
  if unzip_with_dll "$fmu" "$work/$id" "binaries/win64/$id.dll"; then with_dll+=("$id"); fi
done
# The FMI 3.0 FMU of each model, beside the FMI 2.0 ones.
with_dll3=()
for fmu in "${fmus[@]}"; do
  id=$(basename "$fmu" .fmu)
  fmu3="$(dirname "$fmu")/fmi3/$id.fmu"
  [ -f "$fmu3" ] || continue
  if unzip_with_dll "$fmu3" "$work/fmi3/$id" "binaries/x86_64-windows/$id.dll"; then with_dll3+=("$id"); fi
done
if [ ${#with_dll[@]} -eq 0 ]; then
  unavailable REQUIRE_WIN64 "no FMU has a binaries/win64 DLL; to build them: $INSTALL"
  finish
fi

# --- 1. Export tables ---------------------------------------------------------------------------
objdump=""
for tool in x86_64-w64-mingw32-objdump objdump; do
  if command -v "$tool" >/dev/null 2>&1; then objdump=$tool; break; fi
done
# Passes if the DLL $2 (called $1 in the messages) exports every function of the list $3, the
# $4 FMI $5 functions (read with $objdump -p into <dll>.objdump).
check_exports() {
  local name=$1 dll=$2 functions=$3 count=$4 version=$5 dump exports f
  local absent=()
  dump="${dll%.dll}.objdump"
  if [ -z "$objdump" ]; then
    fail "$name: no objdump to read its exports (apt-get install binutils-mingw-w64-x86-64)"
    return
  fi
  if ! "$objdump" -p "$dll" >"$dump" 2>&1; then
    fail "$name: $objdump -p failed: $(head -c 300 "$dump")"
    return
  fi
  # Entries of the "[Ordinal/Name Pointer] Table" up to the next blank line; the name is the last field.
  exports=$(awk '/\[Ordinal\/Name Pointer\] Table/ { on = 1; next }
                 on && /^[[:space:]]*$/ { exit }
                 on && $1 ~ /^\[/ && $NF ~ /^fmi[23]/ { print $NF }' "$dump" | sort -u)
  for f in $functions; do
    grep -qx "$f" <<<"$exports" || absent+=("$f")
  done
  if [ ${#absent[@]} -eq 0 ]; then
    pass "$name exports all $count FMI $version functions ($objdump -p)"
  else
    fail "$name does not export ${#absent[@]} of $count FMI $version functions: ${absent[*]}"
  fi
}
for id in "${with_dll[@]}"; do
  check_exports "$id.dll" "$work/$id/binaries/win64/$id.dll" "$FUNCTIONS" 44 "2.0 (Co-Simulation and Model Exchange)"
done

# FMI 3.0: binaries/x86_64-windows/<id>.dll of the FMI 3 FMUs exports the 75 functions.
if [ ${#with_dll3[@]} -eq 0 ]; then
  unavailable REQUIRE_WIN64 "no FMI 3.0 FMU (fmi3/<id>.fmu beside the FMI 2.0 ones) has a binaries/x86_64-windows DLL"
fi
for id in "${with_dll3[@]}"; do
  check_exports "FMI 3 $id.dll (binaries/x86_64-windows)" "$work/fmi3/$id/binaries/x86_64-windows/$id.dll" \
    "$FUNCTIONS3" 75 3.0
done

# --- 2. Under Wine --------------------------------------------------------------------------------
if [ "${SKIP_WINE:-0}" = 1 ]; then
  skip "Wine run (SKIP_WINE=1)"
  finish
fi
if ! command -v wine >/dev/null 2>&1 || ! command -v x86_64-w64-mingw32-gcc >/dev/null 2>&1; then
  unavailable REQUIRE_WINE "Wine run: needs wine and x86_64-w64-mingw32-gcc (apt-get install wine64 gcc-mingw-w64-x86-64)"
  finish
fi

bin="$work/bin"
mkdir -p "$bin/shim"
cat >"$bin/fmi_win_load.c" <<'EOF'
/* LoadLibrary's an FMU DLL, GetProcAddress's the 44 FMI 2.0 functions (CS and ME), instantiates
 * the model by GUID and takes ten steps. usage: fmi_win_load <dll> <GUID> <resourceURI> [<outputRealVR>] */
#include <windows.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

static const char *NAMES[44] = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal",
    "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger",
    "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate",
    "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep",
    "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus", "fmi2GetStringStatus", "fmi2EnterEventMode",
    "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode", "fmi2CompletedIntegratorStep",
    "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetEventIndicators",
    "fmi2GetContinuousStates", "fmi2GetDerivatives", "fmi2GetNominalsOfContinuousStates"};

static int failures = 0;
static void check(int ok, const char *what) {
    printf("%s %s\n", ok ? "ok:" : "NOT OK:", what);
    if (!ok) failures++;
}

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    char buffer[1024];
    va_list args;
    (void)env;
    buffer[0] = '\0';
    if (message) {
        va_start(args, message);
        vsnprintf(buffer, sizeof buffer, message, args);
        va_end(args);
    }
    printf("[log] %s %d %s: %s\n", name ? name : "?", (int)status, category ? category : "?", buffer);
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

int main(int argc, char **argv) {
    HMODULE lib;
    FARPROC f[44];
    int i, missing = 0;
    if (argc != 4 && argc != 5) {
        fprintf(stderr, "usage: %s <dll> <GUID> <resourceURI> [<outputRealVR>]\n", argv[0]);
        return 2;
    }
    lib = LoadLibraryA(argv[1]);
    if (!lib) {
        printf("LoadLibrary(%s) failed: error %lu\n", argv[1], GetLastError());
        return 3;
    }
    for (i = 0; i < 44; i++) {
        f[i] = GetProcAddress(lib, NAMES[i]);
        if (!f[i]) { printf("missing export %s\n", NAMES[i]); missing++; }
    }
    check(missing == 0, "GetProcAddress resolves all 44 functions");
    if (missing) return 1;
    {
        fmi2GetVersionTYPE *getVersion = (fmi2GetVersionTYPE *)(void *)f[1];
        fmi2InstantiateTYPE *instantiate = (fmi2InstantiateTYPE *)(void *)f[3];
        fmi2FreeInstanceTYPE *freeInstance = (fmi2FreeInstanceTYPE *)(void *)f[4];
        fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)(void *)f[5];
        fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)(void *)f[6];
        fmi2ExitInitializationModeTYPE *exitInit = (fmi2ExitInitializationModeTYPE *)(void *)f[7];
        fmi2TerminateTYPE *terminate = (fmi2TerminateTYPE *)(void *)f[8];
        fmi2GetRealTYPE *getReal = (fmi2GetRealTYPE *)(void *)f[10];
        fmi2DoStepTYPE *doStep = (fmi2DoStepTYPE *)(void *)f[27];
        fmi2Component c;
        fmi2Real t = 0.0, h = 1e-3;
        int ok = 1;
        check(strcmp(getVersion(), "2.0") == 0, "fmi2GetVersion() == \"2.0\"");
        c = instantiate("wine", fmi2CoSimulation, argv[2], argv[3], &callbacks, fmi2False, fmi2True);
        check(c != NULL, "fmi2Instantiate by GUID");
        if (c == NULL) return 1;
        check(setup(c, fmi2False, 0.0, 0.0, fmi2True, 1.0) == fmi2OK, "fmi2SetupExperiment");
        check(enter(c) == fmi2OK, "fmi2EnterInitializationMode");
        check(exitInit(c) == fmi2OK, "fmi2ExitInitializationMode");
        for (i = 0; i < 10; i++, t += h) ok = ok && doStep(c, t, h, fmi2True) == fmi2OK;
        check(ok, "10 x fmi2DoStep(h = 1 ms)");
        if (argc == 5) {
            fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[4], NULL, 10);
            fmi2Real value = 0.0 / 0.0;
            check(getReal(c, &vr, 1, &value) == fmi2OK && value == value, "fmi2GetReal of an output is a number");
            printf("output %u = %.17g at t = %g\n", (unsigned)vr, value, t);
        }
        check(terminate(c) == fmi2OK, "fmi2Terminate");
        freeInstance(c);
    }
    FreeLibrary(lib);
    return failures ? 1 : 0;
}
EOF
cat >"$bin/shim/dlfcn.h" <<'EOF'
/* dlopen & co. over LoadLibrary/GetProcAddress, so that tests/c/fmi2_abi_check.c builds with MinGW. */
#ifndef WIN_DLFCN_SHIM_H
#define WIN_DLFCN_SHIM_H
#include <windows.h>
#include <stdio.h>
#define RTLD_NOW 2
#define RTLD_LOCAL 0
static char shim_dl_error[64];
static void *dlopen(const char *path, int flags) {
    HMODULE m = LoadLibraryA(path);
    (void)flags;
    if (!m) snprintf(shim_dl_error, sizeof shim_dl_error, "LoadLibrary error %lu", GetLastError());
    return (void *)m;
}
static void *dlsym(void *lib, const char *name) { return (void *)GetProcAddress((HMODULE)lib, name); }
static int dlclose(void *lib) { return FreeLibrary((HMODULE)lib) ? 0 : -1; }
static const char *dlerror(void) { return shim_dl_error; }
#endif
EOF
# Rust's std (1.78 on) imports ProcessPrng from bcryptprimitives.dll, which Windows 10 and later
# have but Wine before 9 does not: a test-only stand-in, put next to the executables when needed.
cat >"$bin/bcryptprimitives.c" <<'EOF'
#include <windows.h>
BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length); /* RtlGenRandom */
__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG chunk = len > 0x40000000 ? 0x40000000 : (ULONG)len;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        len -= chunk;
    }
    return TRUE;
}
EOF
cc_flags=(-std=c99 -O1 -Wall -Wextra -Werror -Ifmi-headers)
if ! x86_64-w64-mingw32-gcc "${cc_flags[@]}" "$bin/fmi_win_load.c" -o "$bin/fmi_win_load.exe" 2>"$work/cc.log" ||
   ! x86_64-w64-mingw32-gcc "${cc_flags[@]}" -I"$bin/shim" tests/c/fmi2_abi_check.c -o "$bin/fmi2_abi_check.exe" 2>>"$work/cc.log" ||
   ! x86_64-w64-mingw32-gcc "${cc_flags[@]}" -I"$bin/shim" tests/c/fmi3_abi_check.c -o "$bin/fmi3_abi_check.exe" 2>>"$work/cc.log"; then
  fail "compiling the Windows test programs with x86_64-w64-mingw32-gcc: $(head -c 2000 "$work/cc.log")"
  finish
fi

# Runs a Windows program under Wine, its stdout into $1 (without CRs), stderr into $1.err.
run_wine() {
  local log=$1 status=0
  shift
  timeout 300 wine "$@" >"$log.raw" 2>"$log.err" </dev/null || status=$?
  tr -d '\r' <"$log.raw" >"$log"
  return $status
}
# Prints a log indented, without the lines matching the extended regex $2 (if given).
show() {
  if [ $# -gt 1 ]; then grep -v -E "$2" "$1" | sed 's/^/    /' || true; else sed 's/^/    /' "$1"; fi
}
# Runs a C ABI check (the command after $1 and $2) under Wine, logging into $work/$2.wine;
# passes or fails as "$1 under Wine" with the check's "N passed, M failed" summary.
abi_check_under_wine() {
  local name=$1 log="$work/$2.wine" status=0 summary
  shift 2
  run_wine "$log" "$@" || status=$?
  show "$log" '^(PASS:|  \[log\])|^[0-9]+ passed, [0-9]+ failed$'
  summary=$(grep -E '^[0-9]+ passed, [0-9]+ failed$' "$log" | tail -1 || true)
  if [ $status -eq 0 ]; then
    pass "$name under Wine: ${summary:-no summary}"
  else
    fail "$name under Wine (exit $status): ${summary:-no summary}$(tr -d '\r' <"$log.err" | tail -c 1000 | sed '1s/^/; /')"
  fi
}
echo "Wine: $(wine --version 2>/dev/null || echo '?')"
shim=""
for id in "${with_dll[@]}"; do
  dir="$work/$id"
  xml="$dir/modelDescription.xml"
  guid=$(grep -o 'guid="[^"]*"' "$xml" | head -1 | cut -d'"' -f2 || true)
  # The value reference of the first Real output (attributes of a variable are on its first line).
  out_vr=$(awk '/<ScalarVariable/ { vr = ""; c = "";
                  if (match($0, /valueReference="[0-9]+"/)) vr = substr($0, RSTART + 16, RLENGTH - 17);
                  if (match($0, /causality="[a-zA-Z]+"/)) c = substr($0, RSTART + 11, RLENGTH - 12) }
                /<Real/ && c == "output" && vr != "" { print vr; exit }' "$xml")
  resources="file:///Z:$dir/resources/"
  status=0
  run_wine "$work/$id.wine" "$bin/fmi_win_load.exe" "Z:$dir/binaries/win64/$id.dll" "$guid" "$resources" $out_vr || status=$?
  show "$work/$id.wine"
  if [ $status -eq 3 ] && [ -z "$shim" ] && grep -q 'error 126' "$work/$id.wine"; then
    x86_64-w64-mingw32-gcc -shared -O1 -o "$bin/bcryptprimitives.dll" "$bin/bcryptprimitives.c" -ladvapi32
    shim=yes
    echo "note: LoadLibrary found no dependency (error 126): retrying with a test-only bcryptprimitives.dll (Wine < 9 lacks it)"
    status=0
    run_wine "$work/$id.wine" "$bin/fmi_win_load.exe" "Z:$dir/binaries/win64/$id.dll" "$guid" "$resources" $out_vr || status=$?
    show "$work/$id.wine"
  fi
  if [ $status -eq 0 ]; then
    pass "$id.dll under Wine: loaded, 44 functions resolved, instantiated by GUID, 10 steps"
  else
    fail "$id.dll under Wine (exit $status, output above)$(tr -d '\r' <"$work/$id.wine.err" | tail -c 1000 | sed '1s/^/: /')"
  fi
done

# The C ABI check of `cargo xtask test`, on the model it checks there, with the same variables.
if [[ " ${with_dll[*]} " == *" PneumaticRobotPlant "* ]]; then
  dir="$work/PneumaticRobotPlant"
  xml="$dir/modelDescription.xml"
  vr() { grep -F "name=\"$1\"" "$xml" | head -1 | grep -o 'valueReference="[0-9]*"' | cut -d'"' -f2 || true; }
  guid=$(grep -o 'guid="[^"]*"' "$xml" | head -1 | cut -d'"' -f2 || true)
  nx=$(grep -c 'derivative="' "$xml" || true)
  ni=$(grep -o 'numberOfEventIndicators="[0-9]*"' "$xml" | head -1 | cut -d'"' -f2 || true)
  args=("$(vr 'mdot[1]')" "$(vr 'phi[1]')" "$(vr plant.noise.seed)" "$(vr plant.noise.enabled)" "$nx" "$ni")
  abi_check_under_wine "tests/c/fmi2_abi_check.c on PneumaticRobotPlant.dll" abi "$bin/fmi2_abi_check.exe" \
    "Z:$dir/binaries/win64/PneumaticRobotPlant.dll" "$guid" "file:///Z:$dir/resources/" "${args[@]}"
fi

# The FMI 3.0 C ABI check on the FMI 3 plant's DLL.
if [[ " ${with_dll3[*]} " == *" PneumaticRobotPlant "* ]]; then
  if [ -z "${FMI3_ABI_ARGS:-}" ]; then
    skip "tests/c/fmi3_abi_check.c under Wine: FMI3_ABI_ARGS is not set (cargo xtask test sets it)"
  else
    read -r -a args3 <<<"$FMI3_ABI_ARGS"
    abi_check_under_wine "tests/c/fmi3_abi_check.c on the FMI 3 PneumaticRobotPlant.dll" abi3 "$bin/fmi3_abi_check.exe" \
      "Z:$work/fmi3/PneumaticRobotPlant/binaries/x86_64-windows/PneumaticRobotPlant.dll" "${args3[@]}"
  fi
fi
finish
