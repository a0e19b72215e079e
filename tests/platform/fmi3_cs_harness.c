/*
 * A minimal FMI 3.0 Co-Simulation importer for the platform tests, the FMI 3.0 twin of
 * fmi2_cs_harness.c: loads one FMU binary (LoadLibrary on Windows, dlopen elsewhere),
 * instantiates it with fmi3InstantiateCoSimulation, feeds it one line of inputs from stdin
 * per communication step and prints every output after each step as the IEEE 754 bit
 * pattern, in the same format as the FMI 2.0 importer, so that the two standards' runs and
 * two platforms' runs can be compared bitwise with diff.
 *
 * The FMI 3.0 types and function signatures below are written from the FMI 3.0 standard
 * (section 2.2, fmi3PlatformTypes.h and fmi3FunctionTypes.h); no header is vendored.
 *
 * usage: fmi3_cs_harness LIBRARY INSTANTIATION_TOKEN RESOURCE_PATH STEP_SIZE [LIST]...
 *   LIST is one of  real-in=VR,VR  bool-in=VR  real-out=VR  int-out=VR  bool-out=VR
 *   (real: Float64, int: Int32); stdin as for fmi2_cs_harness.
 * stdout, one line per step:
 *   k <fmi3DoStep status> <real outputs as 16 hex digits> <integer outputs> <boolean outputs>
 * then, if there is a real input, a probe of the error path:
 *   nan-input <fmi3SetFloat64 status>   (a NaN into the first real input)
 *   free ok
 * Exit status 0 when every call before the probe returned fmi3OK and no step asked for
 * event handling, termination or returned early; 1 otherwise.
 */
#include <inttypes.h>
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <fcntl.h>
#include <io.h>
#endif

#include "load_library.h"
#define IMPORTER_NAME "fmi3_cs_harness"
#include "importer_io.h"

typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef uint32_t fmi3ValueReference;
typedef double fmi3Float64;
typedef int32_t fmi3Int32;
typedef bool fmi3Boolean;
typedef const char *fmi3String;
typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;

typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
typedef void (*fmi3IntermediateUpdateCallback)(fmi3InstanceEnvironment, fmi3Float64, fmi3Boolean, fmi3Boolean,
                                               fmi3Boolean, fmi3Boolean, fmi3Boolean *, fmi3Float64 *);

typedef fmi3Instance (*fmi3InstantiateCoSimulationTYPE)(fmi3String, fmi3String, fmi3String, fmi3Boolean,
                                                         fmi3Boolean, fmi3Boolean, fmi3Boolean,
                                                         const fmi3ValueReference[], size_t,
                                                         fmi3InstanceEnvironment, fmi3LogMessageCallback,
                                                         fmi3IntermediateUpdateCallback);
typedef fmi3Status (*fmi3EnterInitializationModeTYPE)(fmi3Instance, fmi3Boolean, fmi3Float64, fmi3Float64,
                                                      fmi3Boolean, fmi3Float64);
typedef fmi3Status (*fmi3InstanceTYPE)(fmi3Instance);
typedef void (*fmi3FreeInstanceTYPE)(fmi3Instance);
typedef fmi3Status (*fmi3SetFloat64TYPE)(fmi3Instance, const fmi3ValueReference[], size_t, const fmi3Float64[],
                                         size_t);
typedef fmi3Status (*fmi3GetFloat64TYPE)(fmi3Instance, const fmi3ValueReference[], size_t, fmi3Float64[], size_t);
typedef fmi3Status (*fmi3GetInt32TYPE)(fmi3Instance, const fmi3ValueReference[], size_t, fmi3Int32[], size_t);
typedef fmi3Status (*fmi3SetBooleanTYPE)(fmi3Instance, const fmi3ValueReference[], size_t, const fmi3Boolean[],
                                         size_t);
typedef fmi3Status (*fmi3GetBooleanTYPE)(fmi3Instance, const fmi3ValueReference[], size_t, fmi3Boolean[], size_t);
typedef fmi3Status (*fmi3DoStepTYPE)(fmi3Instance, fmi3Float64, fmi3Float64, fmi3Boolean, fmi3Boolean *,
                                     fmi3Boolean *, fmi3Boolean *, fmi3Float64 *);

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    fprintf(stderr, "[harness] %d %s: %s\n", (int)status, category ? category : "", message ? message : "");
}

static int ok(fmi3Status status, const char *call) {
    if (status != fmi3OK) {
        fprintf(stderr, "fmi3_cs_harness: %s returned status %d\n", call, (int)status);
        return 0;
    }
    return 1;
}

int main(int argc, char **argv) {
    Lists lists = {{{0}, 0}, {{0}, 0}, {{0}, 0}, {{0}, 0}, {{0}, 0}};
    const VrList *const real_in = &lists.real_in, *const bool_in = &lists.bool_in, *const real_out = &lists.real_out,
                        *const int_out = &lists.int_out, *const bool_out = &lists.bool_out;
    fmi3Float64 reals[MAX_VR];
    fmi3Int32 ints[MAX_VR];
    fmi3Boolean bools[MAX_VR], step_bools[MAX_VR];
    Inputs inputs;
    long k;
    double h;
    int a, all_ok = 1;

#ifdef _WIN32
    /* "\n", not "\r\n": the output is compared bytewise with the Linux run's */
    _setmode(_fileno(stdout), _O_BINARY);
#endif
    if (argc < 5) die("usage: fmi3_cs_harness LIBRARY INSTANTIATION_TOKEN RESOURCE_PATH STEP_SIZE [LIST]...");
    h = strtod(argv[4], NULL);
    for (a = 5; a < argc; a++)
        if (!parse_list_argument(argv[a], &lists)) die("unknown list (real-in, bool-in, real-out, int-out, bool-out)");
    inputs = read_inputs(&lists);

    open_library(argv[1]);
    fmi3InstantiateCoSimulationTYPE instantiate =
        (fmi3InstantiateCoSimulationTYPE)symbol("fmi3InstantiateCoSimulation");
    fmi3EnterInitializationModeTYPE enter_init = (fmi3EnterInitializationModeTYPE)symbol("fmi3EnterInitializationMode");
    fmi3InstanceTYPE exit_init = (fmi3InstanceTYPE)symbol("fmi3ExitInitializationMode");
    fmi3InstanceTYPE terminate = (fmi3InstanceTYPE)symbol("fmi3Terminate");
    fmi3FreeInstanceTYPE free_instance = (fmi3FreeInstanceTYPE)symbol("fmi3FreeInstance");
    fmi3SetFloat64TYPE set_float64 = (fmi3SetFloat64TYPE)symbol("fmi3SetFloat64");
    fmi3GetFloat64TYPE get_float64 = (fmi3GetFloat64TYPE)symbol("fmi3GetFloat64");
    fmi3GetInt32TYPE get_int32 = (fmi3GetInt32TYPE)symbol("fmi3GetInt32");
    fmi3SetBooleanTYPE set_boolean = (fmi3SetBooleanTYPE)symbol("fmi3SetBoolean");
    fmi3GetBooleanTYPE get_boolean = (fmi3GetBooleanTYPE)symbol("fmi3GetBoolean");
    fmi3DoStepTYPE do_step = (fmi3DoStepTYPE)symbol("fmi3DoStep");

    /* visible, loggingOn, eventModeUsed, earlyReturnAllowed; no intermediate variables */
    fmi3Instance c = instantiate("harness", argv[2], argv[3], false, true, false, false, NULL, 0, NULL, logger, NULL);
    if (!c) die("fmi3InstantiateCoSimulation returned NULL");
    all_ok &= ok(enter_init(c, false, 0.0, 0.0, false, 0.0), "fmi3EnterInitializationMode");
    all_ok &= ok(exit_init(c), "fmi3ExitInitializationMode");

    for (k = 0; k < inputs.steps && all_ok; k++) {
        size_t j;
        fmi3Status step;
        fmi3Boolean event = false, stop = false, early = false;
        fmi3Float64 reached = NAN;
        if (real_in->n)
            all_ok &= ok(set_float64(c, real_in->vr, real_in->n, inputs.reals + (size_t)k * real_in->n, real_in->n),
                         "fmi3SetFloat64");
        if (bool_in->n) {
            for (j = 0; j < bool_in->n; j++) step_bools[j] = inputs.bools[(size_t)k * bool_in->n + j] != 0;
            all_ok &= ok(set_boolean(c, bool_in->vr, bool_in->n, step_bools, bool_in->n), "fmi3SetBoolean");
        }
        /* t = k h exactly as a master computing each communication point from its index */
        step = do_step(c, (double)k * h, h, true, &event, &stop, &early, &reached);
        all_ok &= ok(step, "fmi3DoStep");
        if (event || stop || early || reached != (double)k * h + h) {
            fprintf(stderr, "fmi3_cs_harness: step %ld: eventHandlingNeeded %d terminateSimulation %d earlyReturn %d "
                            "lastSuccessfulTime %.17g\n", k + 1, (int)event, (int)stop, (int)early, reached);
            all_ok = 0;
        }
        printf("%ld %d", k + 1, (int)step);
        if (real_out->n) {
            all_ok &= ok(get_float64(c, real_out->vr, real_out->n, reals, real_out->n), "fmi3GetFloat64");
            for (j = 0; j < real_out->n; j++) printf(" %016" PRIx64, bits(reals[j]));
        }
        if (int_out->n) {
            all_ok &= ok(get_int32(c, int_out->vr, int_out->n, ints, int_out->n), "fmi3GetInt32");
            for (j = 0; j < int_out->n; j++) printf(" %d", (int)ints[j]);
        }
        if (bool_out->n) {
            all_ok &= ok(get_boolean(c, bool_out->vr, bool_out->n, bools, bool_out->n), "fmi3GetBoolean");
            for (j = 0; j < bool_out->n; j++) printf(" %d", (int)bools[j]);
        }
        printf("\n");
    }

    if (real_in->n) {
        fmi3Float64 nan_input = NAN;
        printf("nan-input %d\n", (int)set_float64(c, real_in->vr, 1, &nan_input, 1));
    }
    /* after fmi3Error the instance is Terminated (FMI 3.0's state machine); fmi3Terminate is
     * then not allowed, so it is called only where the probe did not run */
    if (!real_in->n) all_ok &= ok(terminate(c), "fmi3Terminate");
    free_instance(c);
    printf("free ok\n");
    free_inputs(&inputs);
    fflush(stdout);
    return all_ok ? 0 : 1;
}
