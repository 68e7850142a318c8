/* Prints the FMU's own discretisation (Phi = expm(Abar h)[0:NX] and the motor-energy Gramian W) for
   tests/test_fmu.py, which checks them against scipy.linalg.expm. Built from the FMU's sources:
   cc -I SOURCES -DFMU_SOURCE='"SOURCES/model.c"' discretise.c -lm; usage: discretise H [PARAM_VR=VALUE ...] */
#include FMU_SOURCE

int main(int argc, char **argv) {
    Instance *c = (Instance *)fmi2Instantiate("discretise", fmi2CoSimulation, GUID, "", NULL, fmi2False, fmi2False);
    if (!c || argc < 2) return 2;
    for (int a = 2; a < argc; a++) {
        unsigned vr;
        double v;
        if (sscanf(argv[a], "%u=%lf", &vr, &v) != 2) return 3;
        fmi2ValueReference r = vr;
        if (fmi2SetReal(c, &r, 1, &v) != fmi2OK) return 4;
    }
    if (!discretise(c, atof(argv[1]))) return 5;
    printf("%d %d\n", NX, NZ);
    for (int i = 0; i < NX; i++)
        for (int j = 0; j < NZ; j++) printf("%.17g\n", c->Phi[i][j]);
    for (int i = 0; i < NZ; i++)
        for (int j = 0; j < NZ; j++) printf("%.17g\n", c->Wm[i][j]);
    fmi2FreeInstance(c);
    return 0;
}
