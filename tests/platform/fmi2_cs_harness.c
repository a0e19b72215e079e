/*
 * A minimal FMI 2.0 Co-Simulation importer for the platform tests: loads one FMU binary
 * (LoadLibrary on Windows, dlopen elsewhere), instantiates it, feeds it one line of
 * inputs from stdin per communication step and prints every output after each step as
 * the IEEE 754 bit pattern, so two platforms' runs can be compared bitwise with diff.
 *
 * The FMI types and function signatures below are written from the FMI 2.0 standard
 * (section 2.1 and 4.2); no header is vendored.
 *
 * usage: fmi2_cs_harness LIBRARY GUID RESOURCE_URI STEP_SIZE [LIST]...
 *   LIST is one of  real-in=VR,VR  bool-in=VR  real-out=VR  int-out=VR  bool-out=VR
 *   stdin: one line per step, the real inputs as IEEE 754 bit patterns (16 hex digits,
 *   exact on every C runtime) followed by the boolean inputs (0 or 1), in list order.
 * stdout, one line per step:
 *   k <doStep status> <real outputs as 16 hex digits> <integer outputs> <boolean outputs>
 * then, if there is a real input, a probe of the error path:
 *   nan-input <fmi2SetReal status>   (a NaN into the first real input)
 *   free ok
 * With the extra argument misuse=1 it then calls the FMU as a careless or hostile importer
 * would (section "misuse" below) and prints one line per case, "misuse NAME STATUS": the
 * status returned (or 0/1 for a NULL/non-NULL instance), for the sanitizer builds of the
 * platform tests (tests/test_sanitizers.py).
 * With the extra argument repeat=R it prints no trajectory but times R replays of the
 * input sequence (each on a fresh instance, set-up untimed; timed: setting the inputs and
 * fmi2DoStep, per step) and prints "median-ns-per-step <median over the R replays>".
 * Exit status 0 when every call before the probe returned fmi2OK, 1 otherwise.
 */
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifdef _WIN32
#include <fcntl.h>
#include <io.h>
#endif

#include "load_library.h"
#define IMPORTER_NAME "fmi2_cs_harness"
#include "importer_io.h"

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackAllocateMemory allocateMemory;
    fmi2CallbackFreeMemory freeMemory;
    fmi2StepFinished stepFinished;
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*fmi2InstantiateTYPE)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                             const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*fmi2SetupExperimentTYPE)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                                              fmi2Real);
typedef fmi2Status (*fmi2ComponentTYPE)(fmi2Component);
typedef void (*fmi2FreeInstanceTYPE)(fmi2Component);
typedef fmi2Status (*fmi2SetRealTYPE)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
typedef fmi2Status (*fmi2GetRealTYPE)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
typedef fmi2Status (*fmi2GetIntegerTYPE)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]);
typedef fmi2Status (*fmi2SetBooleanTYPE)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Boolean[]);
typedef fmi2Status (*fmi2GetBooleanTYPE)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[]);
typedef fmi2Status (*fmi2DoStepTYPE)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef void *fmi2FMUstate;
typedef unsigned char fmi2Byte;
typedef fmi2Status (*fmi2SetDebugLoggingTYPE)(fmi2Component, fmi2Boolean, size_t, const fmi2String[]);
typedef fmi2Status (*fmi2GetStringTYPE)(fmi2Component, const fmi2ValueReference[], size_t, fmi2String[]);
typedef fmi2Status (*fmi2GetFMUstateTYPE)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*fmi2FMUstateTYPE)(fmi2Component, fmi2FMUstate);
typedef fmi2Status (*fmi2FreeFMUstateTYPE)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*fmi2SerializedFMUstateSizeTYPE)(fmi2Component, fmi2FMUstate, size_t *);
typedef fmi2Status (*fmi2SerializeFMUstateTYPE)(fmi2Component, fmi2FMUstate, fmi2Byte[], size_t);
typedef fmi2Status (*fmi2DeSerializeFMUstateTYPE)(fmi2Component, const fmi2Byte[], size_t, fmi2FMUstate *);

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    (void)env;
    fprintf(stderr, "[%s] %d %s: ", instance ? instance : "?", (int)status, category ? category : "");
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}


static double seconds(void) {
#ifdef _WIN32
    LARGE_INTEGER now, frequency;
    QueryPerformanceCounter(&now);
    QueryPerformanceFrequency(&frequency);
    return (double)now.QuadPart / (double)frequency.QuadPart;
#else
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (double)now.tv_sec + 1e-9 * (double)now.tv_nsec;
#endif
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int ok(fmi2Status status, const char *call) {
    if (status != fmi2OK) {
        fprintf(stderr, "fmi2_cs_harness: %s returned status %d\n", call, (int)status);
        return 0;
    }
    return 1;
}

/* The FMI functions the importer calls, looked up once. */
static fmi2InstantiateTYPE instantiate;
static fmi2SetupExperimentTYPE setup;
static fmi2ComponentTYPE enter_init;
static fmi2ComponentTYPE exit_init;
static fmi2ComponentTYPE terminate;
static fmi2FreeInstanceTYPE free_instance;
static fmi2SetRealTYPE set_real;
static fmi2GetRealTYPE get_real;
static fmi2GetIntegerTYPE get_integer;
static fmi2SetBooleanTYPE set_boolean;
static fmi2GetBooleanTYPE get_boolean;
static fmi2DoStepTYPE do_step;
static fmi2SetDebugLoggingTYPE set_debug_logging;
static fmi2GetStringTYPE get_string;
static fmi2ComponentTYPE reset;
static fmi2GetFMUstateTYPE get_state;
static fmi2FMUstateTYPE set_state;
static fmi2FreeFMUstateTYPE free_state;
static fmi2SerializedFMUstateSizeTYPE serialized_size;
static fmi2SerializeFMUstateTYPE serialize;
static fmi2DeSerializeFMUstateTYPE deserialize;

static void load_fmi2(const char *path) {
    open_library(path);
    instantiate = (fmi2InstantiateTYPE)symbol("fmi2Instantiate");
    setup = (fmi2SetupExperimentTYPE)symbol("fmi2SetupExperiment");
    enter_init = (fmi2ComponentTYPE)symbol("fmi2EnterInitializationMode");
    exit_init = (fmi2ComponentTYPE)symbol("fmi2ExitInitializationMode");
    terminate = (fmi2ComponentTYPE)symbol("fmi2Terminate");
    free_instance = (fmi2FreeInstanceTYPE)symbol("fmi2FreeInstance");
    set_real = (fmi2SetRealTYPE)symbol("fmi2SetReal");
    get_real = (fmi2GetRealTYPE)symbol("fmi2GetReal");
    get_integer = (fmi2GetIntegerTYPE)symbol("fmi2GetInteger");
    set_boolean = (fmi2SetBooleanTYPE)symbol("fmi2SetBoolean");
    get_boolean = (fmi2GetBooleanTYPE)symbol("fmi2GetBoolean");
    do_step = (fmi2DoStepTYPE)symbol("fmi2DoStep");
    set_debug_logging = (fmi2SetDebugLoggingTYPE)symbol("fmi2SetDebugLogging");
    get_string = (fmi2GetStringTYPE)symbol("fmi2GetString");
    reset = (fmi2ComponentTYPE)symbol("fmi2Reset");
    get_state = (fmi2GetFMUstateTYPE)symbol("fmi2GetFMUstate");
    set_state = (fmi2FMUstateTYPE)symbol("fmi2SetFMUstate");
    free_state = (fmi2FreeFMUstateTYPE)symbol("fmi2FreeFMUstate");
    serialized_size = (fmi2SerializedFMUstateSizeTYPE)symbol("fmi2SerializedFMUstateSize");
    serialize = (fmi2SerializeFMUstateTYPE)symbol("fmi2SerializeFMUstate");
    deserialize = (fmi2DeSerializeFMUstateTYPE)symbol("fmi2DeSerializeFMUstate");
}

/* fmi2Instantiate (Co-Simulation) through fmi2ExitInitializationMode, default experiment. */
static fmi2Component start_instance(const char *guid, const char *resources, const fmi2CallbackFunctions *callbacks,
                                    int logging, int *all_ok) {
    fmi2Component c = instantiate("harness", fmi2CoSimulation, guid, resources, callbacks, 0, logging);
    if (!c) die("fmi2Instantiate returned NULL");
    *all_ok &= ok(setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
    *all_ok &= ok(enter_init(c), "fmi2EnterInitializationMode");
    *all_ok &= ok(exit_init(c), "fmi2ExitInitializationMode");
    return c;
}

static void report(const char *name, int status) { printf("misuse %s %d\n", name, status); }

/* Calls a well-behaved importer never makes, each on a fresh initialised instance (so one
 * refusal does not hide the next), then the recovery the standard allows: fmi2Reset and a
 * new initialisation. An FMU passes when every case reports an error status or a NULL
 * instance and nothing crashes; under -fsanitize=address,undefined, also when the
 * sanitizers stay silent. A printed status is the FMU's answer, checked by the test. */
static void misuse(const char *guid, const char *resources, const fmi2CallbackFunctions *callbacks,
                   const VrList *real_in, const VrList *real_out, int *all_ok) {
    fmi2Component c;
    fmi2Real value = 0.0, nan = NAN;
    fmi2ValueReference unknown = 4000000000u;
    fmi2String categories[1] = {NULL}, text = NULL;
    fmi2FMUstate state = NULL, restored = NULL;
    fmi2Byte garbage[64];
    fmi2Byte *bytes;
    size_t size = 0, j;
    /* a block the FMU did not allocate, shaped like nothing of its own */
    uint64_t foreign[32];
    memset(foreign, 0, sizeof foreign);
    for (j = 0; j < sizeof garbage; j++) garbage[j] = (fmi2Byte)(37 * j + 11);

    c = instantiate("misuse", fmi2CoSimulation, "not-the-guid", resources, callbacks, 0, 0);
    report("instantiate-wrong-guid", c != NULL);
    if (c) free_instance(c);
    c = instantiate("misuse", fmi2CoSimulation, guid, resources, NULL, 0, 0);
    report("instantiate-null-callbacks", c != NULL);
    if (c) free_instance(c);
    c = instantiate(NULL, fmi2CoSimulation, guid, resources, callbacks, 0, 0);
    report("instantiate-null-name", c != NULL);
    if (c) free_instance(c);
    free_instance(NULL);
    report("free-null", 0);
    report("do-step-foreign-instance", (int)do_step((fmi2Component)foreign, 0.0, 1e-3, 1));
    report("get-real-foreign-instance", (int)get_real((fmi2Component)foreign, real_out->vr, 1, &value));

    c = instantiate("misuse", fmi2CoSimulation, guid, resources, callbacks, 0, 0);
    if (!c) die("fmi2Instantiate returned NULL");
    report("do-step-before-initialisation", (int)do_step(c, 0.0, 1e-3, 1));
    free_instance(c);

    c = start_instance(guid, resources, callbacks, 0, all_ok);
    report("set-real-null-values", real_in->n ? (int)set_real(c, real_in->vr, 1, NULL) : 3);
    free_instance(c);
    c = start_instance(guid, resources, callbacks, 0, all_ok);
    report("get-real-null-references", (int)get_real(c, NULL, 1, &value));
    free_instance(c);
    c = start_instance(guid, resources, callbacks, 0, all_ok);
    report("get-real-unknown-reference", (int)get_real(c, &unknown, 1, &value));
    free_instance(c);
    c = start_instance(guid, resources, callbacks, 0, all_ok);
    report("set-real-nan", real_in->n ? (int)set_real(c, real_in->vr, 1, &nan) : 3);
    free_instance(c);
    c = start_instance(guid, resources, callbacks, 0, all_ok);
    report("get-string-unknown-reference", (int)get_string(c, &unknown, 1, &text));
    free_instance(c);
    c = start_instance(guid, resources, callbacks, 0, all_ok);
    report("debug-logging-null-category", (int)set_debug_logging(c, 1, 1, categories));
    free_instance(c);
    c = start_instance(guid, resources, callbacks, 0, all_ok);
    report("do-step-negative-size", (int)do_step(c, 0.0, -1e-3, 1));
    free_instance(c);
    c = start_instance(guid, resources, callbacks, 0, all_ok);
    report("do-step-nan-size", (int)do_step(c, 0.0, nan, 1));
    free_instance(c);
    c = start_instance(guid, resources, callbacks, 0, all_ok);
    *all_ok &= ok(do_step(c, 0.0, 1e-3, 1), "fmi2DoStep");
    report("do-step-time-back", (int)do_step(c, 0.0, 1e-3, 1));
    free_instance(c);
    c = start_instance(guid, resources, callbacks, 0, all_ok);
    report("deserialize-garbage", (int)deserialize(c, garbage, sizeof garbage, &restored));
    free_instance(c);
    c = start_instance(guid, resources, callbacks, 0, all_ok);
    report("deserialize-empty", (int)deserialize(c, garbage, 0, &restored));
    free_instance(c);
    c = start_instance(guid, resources, callbacks, 0, all_ok);
    report("set-foreign-state", (int)set_state(c, (fmi2FMUstate)foreign));
    free_instance(c);

    /* A real state, serialized, damaged in its last byte, and restored. */
    c = start_instance(guid, resources, callbacks, 0, all_ok);
    *all_ok &= ok(do_step(c, 0.0, 1e-3, 1), "fmi2DoStep");
    *all_ok &= ok(get_state(c, &state), "fmi2GetFMUstate");
    *all_ok &= ok(serialized_size(c, state, &size), "fmi2SerializedFMUstateSize");
    bytes = malloc(size ? size : 1);
    if (!bytes) die("out of memory");
    *all_ok &= ok(serialize(c, state, bytes, size), "fmi2SerializeFMUstate");
    report("serialize-short-buffer", size ? (int)serialize(c, state, bytes, size - 1) : 3);
    bytes[size - 1] ^= 0x5a;
    report("deserialize-damaged", (int)deserialize(c, bytes, size, &restored));
    bytes[size - 1] ^= 0x5a;
    *all_ok &= ok(deserialize(c, bytes, size, &restored), "fmi2DeSerializeFMUstate");
    *all_ok &= ok(set_state(c, restored), "fmi2SetFMUstate");
    *all_ok &= ok(free_state(c, &restored), "fmi2FreeFMUstate");
    report("free-state-twice", (int)free_state(c, &restored));
    *all_ok &= ok(free_state(c, &state), "fmi2FreeFMUstate");
    free(bytes);
    /* After an error the standard allows fmi2Reset; the instance then starts again. */
    report("after-error-do-step", (int)do_step(c, 0.0, -1.0, 1));
    report("after-error-get-real", (int)get_real(c, real_out->vr, 1, &value));
    *all_ok &= ok(reset(c), "fmi2Reset");
    *all_ok &= ok(setup(c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment after fmi2Reset");
    *all_ok &= ok(enter_init(c), "fmi2EnterInitializationMode after fmi2Reset");
    *all_ok &= ok(exit_init(c), "fmi2ExitInitializationMode after fmi2Reset");
    *all_ok &= ok(do_step(c, 0.0, 1e-3, 1), "fmi2DoStep after fmi2Reset");
    *all_ok &= ok(get_real(c, real_out->vr, real_out->n, (fmi2Real[MAX_VR]){0}), "fmi2GetReal after fmi2Reset");
    report("recovered", 0);
    *all_ok &= ok(terminate(c), "fmi2Terminate");
    free_instance(c);
}

int main(int argc, char **argv) {
    Lists lists = {{{0}, 0}, {{0}, 0}, {{0}, 0}, {{0}, 0}, {{0}, 0}};
    const VrList *const real_in = &lists.real_in, *const bool_in = &lists.bool_in, *const real_out = &lists.real_out,
                        *const int_out = &lists.int_out, *const bool_out = &lists.bool_out;
    fmi2Real reals[MAX_VR];
    fmi2Integer ints[MAX_VR];
    fmi2Boolean bools[MAX_VR];
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    double h;
    int all_ok = 1;
    long steps, repeats = 0, k, r;
    int with_misuse = 0;
    Inputs inputs;
    const fmi2Real *step_reals;
    const fmi2Boolean *step_bools;
    int i;

#ifdef _WIN32
    _setmode(_fileno(stdout), _O_BINARY); /* "\n", not "\r\n": the output is compared bytewise */
#endif
    if (argc < 5) die("usage: fmi2_cs_harness LIBRARY GUID RESOURCE_URI STEP_SIZE [LIST]... [repeat=R]");
    h = strtod(argv[4], NULL);
    for (i = 5; i < argc; i++) {
        const char *eq = strchr(argv[i], '=');
        if (!eq) die("a list must look like real-in=0,1");
        if (!strncmp(argv[i], "repeat=", 7)) {
            repeats = strtol(eq + 1, NULL, 10);
            if (repeats < 1) die("repeat must be at least 1");
            continue;
        }
        if (!strncmp(argv[i], "misuse=", 7)) {
            with_misuse = strtol(eq + 1, NULL, 10) != 0;
            continue;
        }
        if (!parse_list_argument(argv[i], &lists)) die("unknown list (real-in, bool-in, real-out, int-out, bool-out)");
    }

    /* All inputs first, so that timed replays read no file (fmi2Real is double, fmi2Boolean int). */
    inputs = read_inputs(&lists);
    step_reals = inputs.reals;
    step_bools = inputs.bools;
    steps = inputs.steps;

    load_fmi2(argv[1]);

    if (repeats) {
        double *ns_per_step = malloc(sizeof(double) * (size_t)repeats);
        if (!ns_per_step || steps == 0) die("nothing to time");
        for (r = 0; r < repeats && all_ok; r++) {
            fmi2Component c = start_instance(argv[2], argv[3], &callbacks, 0, &all_ok);
            fmi2Status status = fmi2OK;
            double start = seconds();
            for (k = 0; k < steps; k++) {
                if (real_in->n) status |= set_real(c, real_in->vr, real_in->n, step_reals + (size_t)k * real_in->n);
                if (bool_in->n) status |= set_boolean(c, bool_in->vr, bool_in->n, step_bools + (size_t)k * bool_in->n);
                status |= do_step(c, (double)k * h, h, 1);
            }
            ns_per_step[r] = 1e9 * (seconds() - start) / (double)steps;
            all_ok &= ok(status, "a timed fmi2SetReal, fmi2SetBoolean or fmi2DoStep");
            all_ok &= ok(terminate(c), "fmi2Terminate");
            free_instance(c);
        }
        qsort(ns_per_step, (size_t)repeats, sizeof(double), by_value);
        printf("median-ns-per-step %.1f\n", repeats % 2 ? ns_per_step[repeats / 2]
                                                       : 0.5 * (ns_per_step[repeats / 2 - 1] + ns_per_step[repeats / 2]));
        return all_ok ? 0 : 1;
    }

    fmi2Component c = start_instance(argv[2], argv[3], &callbacks, 1, &all_ok);

    for (k = 0; k < steps && all_ok; k++) {
        size_t j;
        fmi2Status step;
        if (real_in->n) all_ok &= ok(set_real(c, real_in->vr, real_in->n, step_reals + (size_t)k * real_in->n), "fmi2SetReal");
        if (bool_in->n)
            all_ok &= ok(set_boolean(c, bool_in->vr, bool_in->n, step_bools + (size_t)k * bool_in->n), "fmi2SetBoolean");
        /* t = k h exactly as a master computing each communication point from its index */
        step = do_step(c, (double)k * h, h, 1);
        all_ok &= ok(step, "fmi2DoStep");
        printf("%ld %d", k + 1, (int)step);
        if (real_out->n) {
            all_ok &= ok(get_real(c, real_out->vr, real_out->n, reals), "fmi2GetReal");
            for (j = 0; j < real_out->n; j++) printf(" %016" PRIx64, bits(reals[j]));
        }
        if (int_out->n) {
            all_ok &= ok(get_integer(c, int_out->vr, int_out->n, ints), "fmi2GetInteger");
            for (j = 0; j < int_out->n; j++) printf(" %d", (int)ints[j]);
        }
        if (bool_out->n) {
            all_ok &= ok(get_boolean(c, bool_out->vr, bool_out->n, bools), "fmi2GetBoolean");
            for (j = 0; j < bool_out->n; j++) printf(" %d", (int)bools[j]);
        }
        printf("\n");
    }

    if (real_in->n) {
        fmi2Real nan_input = NAN;
        printf("nan-input %d\n", (int)set_real(c, real_in->vr, 1, &nan_input));
    }
    all_ok &= ok(terminate(c), "fmi2Terminate");
    free_instance(c);
    printf("free ok\n");
    if (with_misuse) misuse(argv[2], argv[3], &callbacks, real_in, real_out, &all_ok);
    free_inputs(&inputs);
    fflush(stdout);
    return all_ok ? 0 : 1;
}
