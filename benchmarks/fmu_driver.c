/* Step an embcore plant FMU through the FMI 3.0 C API for N communication steps of 1 ms with a
 * torque read from a file (one value per line), and print the wall time of the loop: the cost of
 * the FMU itself, without a host's overhead.
 *
  * usage: fmu_driver LIBRARY RESOURCES/ TOKEN VR_TORQUE VR_CLAMP_FORCE TORQUE_FILE REPEATS
 */
#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fmi3FunctionTypes.h"

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    fprintf(stderr, "log [%d] %s: %s\n", (int)status, category, message);
}

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc != 8) return 2;
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    fmi3InstantiateCoSimulationTYPE *instantiate = dlsym(library, "fmi3InstantiateCoSimulation");
    fmi3EnterInitializationModeTYPE *enter = dlsym(library, "fmi3EnterInitializationMode");
    fmi3ExitInitializationModeTYPE *exit_init = dlsym(library, "fmi3ExitInitializationMode");
    fmi3SetFloat64TYPE *set = dlsym(library, "fmi3SetFloat64");
    fmi3GetFloat64TYPE *get = dlsym(library, "fmi3GetFloat64");
    fmi3DoStepTYPE *step = dlsym(library, "fmi3DoStep");
    fmi3FreeInstanceTYPE *free_instance = dlsym(library, "fmi3FreeInstance");
    fmi3ValueReference torque_vr = (fmi3ValueReference)atoi(argv[4]), force_vr = (fmi3ValueReference)atoi(argv[5]);
    FILE *f = fopen(argv[6], "r");
    if (!f) return 3;
    size_t n = 0, capacity = 1 << 16;
    double *torque = malloc(capacity * sizeof(double));
    while (fscanf(f, "%lf", &torque[n]) == 1) {
        if (++n == capacity) torque = realloc(torque, (capacity *= 2) * sizeof(double));
    }
    fclose(f);
    int repeats = atoi(argv[7]);
    double best = 1e300, force = 0.0;
    for (int r = 0; r < repeats; r++) {
        fmi3Instance s = instantiate("bench", argv[3], argv[2], fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, NULL, logger, NULL);
        if (!s || enter(s, fmi3False, 0.0, 0.0, fmi3False, 0.0) != fmi3OK || exit_init(s) != fmi3OK) return 4;
        fmi3Boolean event, terminate, early;
        fmi3Float64 last;
        double t0 = now();
        for (size_t k = 0; k < n; k++) {
            set(s, &torque_vr, 1, &torque[k], 1);
            if (step(s, k * 1e-3, 1e-3, fmi3True, &event, &terminate, &early, &last) != fmi3OK) return 5;
            get(s, &force_vr, 1, &force, 1);
        }
        double elapsed = now() - t0;
        if (elapsed < best) best = elapsed;
        free_instance(s);
    }
    printf("%.9f %.17g\n", best, force);
    return 0;
}
