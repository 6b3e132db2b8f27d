/* Load an embcore FMU's binary in a process without Python, through the FMI 3.0 C API only:
 * instantiate the plant, drive it 1 s with a torque step (0.8 N·m, then 0.3 N·m from 0.5 s) at
 * a 1 ms communication step, print the final clamp force, then check that bad use is an error.
 *
 * usage: harness LIBRARY RESOURCES/ TOKEN VR_TORQUE_REFERENCE VR_CLAMP_FORCE
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi3FunctionTypes.h"

static int errors_logged = 0;

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    if (status == fmi3Error) errors_logged++;
    fprintf(stderr, "log [%d] %s: %s\n", (int)status, category, message);
}

#define LOAD(type, name)                                                   \
    type *name = (type *)dlsym(library, #name);                            \
    if (!name) { fprintf(stderr, "missing symbol %s\n", #name); return 3; }

int main(int argc, char **argv) {
    if (argc != 6) { fprintf(stderr, "usage: harness LIBRARY RESOURCES TOKEN VR_TORQUE VR_FORCE\n"); return 2; }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }
    /* RTLD_NOW resolves every symbol now: a library that needed Python's would fail here. */
    printf("loaded RTLD_NOW\n");
    LOAD(fmi3GetVersionTYPE, fmi3GetVersion)
    LOAD(fmi3InstantiateCoSimulationTYPE, fmi3InstantiateCoSimulation)
    LOAD(fmi3EnterInitializationModeTYPE, fmi3EnterInitializationMode)
    LOAD(fmi3ExitInitializationModeTYPE, fmi3ExitInitializationMode)
    LOAD(fmi3SetFloat64TYPE, fmi3SetFloat64)
    LOAD(fmi3GetFloat64TYPE, fmi3GetFloat64)
    LOAD(fmi3DoStepTYPE, fmi3DoStep)
    LOAD(fmi3TerminateTYPE, fmi3Terminate)
    LOAD(fmi3FreeInstanceTYPE, fmi3FreeInstance)
    printf("version %s\n", fmi3GetVersion());

    fmi3ValueReference torque = (fmi3ValueReference)atoi(argv[4]), force = (fmi3ValueReference)atoi(argv[5]);
    fmi3Instance s = fmi3InstantiateCoSimulation("harness", argv[3], argv[2], fmi3False, fmi3False, fmi3False,
                                                 fmi3False, NULL, 0, NULL, logger, NULL);
    if (!s) { fprintf(stderr, "instantiation failed\n"); return 4; }
    fmi3Boolean event, terminate, early;
    fmi3Float64 last, value, step = 1e-3;
    if (fmi3DoStep(s, 0.0, step, fmi3True, &event, &terminate, &early, &last) != fmi3Error) return 5;
    if (fmi3EnterInitializationMode(s, fmi3False, 0.0, 0.0, fmi3True, 1.0) != fmi3OK) return 6;
    if (fmi3ExitInitializationMode(s) != fmi3OK) return 6;
    for (int k = 0; k < 1000; k++) {
        value = k < 500 ? 0.8 : 0.3;
        if (fmi3SetFloat64(s, &torque, 1, &value, 1) != fmi3OK) return 7;
        if (fmi3DoStep(s, k * step, step, fmi3True, &event, &terminate, &early, &last) != fmi3OK) return 8;
    }
    if (fmi3GetFloat64(s, &force, 1, &value, 1) != fmi3OK) return 9;
    printf("clamp_force %.17g\n", value);
    printf("time %.17g\n", last);

    fmi3Float64 nan = 0.0 / 0.0;
    int bad = 0;
    bad += fmi3SetFloat64(s, &torque, 1, &nan, 1) == fmi3Error;
    bad += fmi3DoStep(s, last, 3e-4, fmi3True, &event, &terminate, &early, &last) == fmi3Error;
    bad += fmi3SetFloat64(s, &force, 1, &value, 1) == fmi3Error;
    printf("errors %d of 3, logged %d\n", bad, errors_logged);
    fmi3Terminate(s);
    fmi3FreeInstance(s);
    dlclose(library);
    return 0;
}
