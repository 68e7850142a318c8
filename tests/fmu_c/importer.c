/* A Python-free FMI 2.0 co-simulation importer: dlopen the FMU's binary, run it on the road samples of a file.
   usage: importer LIB GUID INPUTS.txt H SUBSTEPS [VR=VALUE@STEP ...]
   INPUTS.txt: one line per sample, the inputs (in value-reference order 0..NU-1); prints one line per
   communication point with the outputs VR NU..NU+NY-1 ("NY" read from the first line of the file: "NU NY"). */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment e, fmi2String name, fmi2Status s, fmi2String cat, fmi2String msg, ...) {
    va_list ap;
    (void)e; (void)cat;
    va_start(ap, msg);
    fprintf(stderr, "[%s %d] ", name, (int)s);
    vfprintf(stderr, msg, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}

#define LOAD(T, f) T f = (T)dlsym(lib, #f); if (!f) { fprintf(stderr, "missing %s\n", #f); return 4; }

int main(int argc, char **argv) {
    if (argc < 6) return 2;
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 3; }
    LOAD(fmi2InstantiateTYPE *, fmi2Instantiate)
    LOAD(fmi2SetupExperimentTYPE *, fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationModeTYPE *, fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationModeTYPE *, fmi2ExitInitializationMode)
    LOAD(fmi2DoStepTYPE *, fmi2DoStep)
    LOAD(fmi2GetRealTYPE *, fmi2GetReal)
    LOAD(fmi2SetRealTYPE *, fmi2SetReal)
    LOAD(fmi2SetIntegerTYPE *, fmi2SetInteger)
    LOAD(fmi2TerminateTYPE *, fmi2Terminate)
    LOAD(fmi2FreeInstanceTYPE *, fmi2FreeInstance)
    double H = atof(argv[4]);
    int substeps = atoi(argv[5]);
    FILE *f = fopen(argv[3], "r");
    if (!f) return 5;
    int nu, ny, n;
    if (fscanf(f, "%d %d %d", &nu, &ny, &n) != 3) return 6;
    double *u = malloc(sizeof(double) * nu * n), *y = malloc(sizeof(double) * ny * n);
    for (int i = 0; i < nu * n; i++)
        if (fscanf(f, "%lf", &u[i]) != 1) return 7;
    fclose(f);
    fmi2ValueReference vru[64], vry[64];
    for (int i = 0; i < nu; i++) vru[i] = i;
    for (int i = 0; i < ny; i++) vry[i] = nu + i;
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("importer", fmi2CoSimulation, argv[2], "", &cb, fmi2False, fmi2False);
    if (!c) return 8;
    fmi2ValueReference vrs = 0;
    fmi2Integer ns = substeps;
    if (fmi2SetInteger(c, &vrs, 1, &ns) != fmi2OK) return 9;
    if (fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK) return 10;
    if (fmi2EnterInitializationMode(c) != fmi2OK) return 11;
    if (fmi2SetReal(c, vru, nu, u) != fmi2OK) return 12;
    if (fmi2ExitInitializationMode(c) != fmi2OK) return 13;
    fmi2GetReal(c, vry, ny, y);
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (int k = 0; k + 1 < n; k++) {
        for (int a = 6; a < argc; a++) { /* VR=VALUE@STEP: set a parameter before step STEP */
            unsigned vr; double val; int at;
            if (sscanf(argv[a], "%u=%lf@%d", &vr, &val, &at) == 3 && at == k) {
                fmi2ValueReference r = vr;
                if (fmi2SetReal(c, &r, 1, &val) != fmi2OK) return 14;
            }
        }
        if (fmi2SetReal(c, vru, nu, u + k * nu) != fmi2OK) return 15;
        if (fmi2DoStep(c, k * H, H, fmi2True) != fmi2OK) return 16;
        if (fmi2GetReal(c, vry, ny, y + (k + 1) * ny) != fmi2OK) return 17;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double us = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / 1e3 / (n - 1);
    for (int k = 0; k < n; k++) {
        for (int i = 0; i < ny; i++) printf(i ? " %.17g" : "%.17g", y[k * ny + i]);
        printf("\n");
    }
    fprintf(stderr, "us_per_step %.6g\n", us);
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    dlclose(lib);
    return 0;
}
