/* Interface between a cosim C model and the generic FMI 2.0 / 3.0 CS wrappers.
 *
 * A model directory holds model.c (the physics) and the generated vars.h
 * (value references VR_<name>, N_VARS, START_VALUES; generated from the
 * Python twin's variable list by tools/build_fmus.py, never edited by hand).
 * All Real, Integer and Boolean variables are stored as doubles in v[], indexed
 * by value reference, Strings in str[] by slot; the model's hidden states live in s[].
 */
#ifndef COSIM_MODEL_H
#define COSIM_MODEL_H

#include "vars.h"

#include <string.h>

#ifndef N_STATES
#define N_STATES 0
#endif

typedef struct {
    double v[N_VARS];            /* variables by value reference (SI units) */
    double s[N_STATES + 1];      /* hidden states of the model */
    char str[N_STRINGS + 1][STRING_SIZE];  /* String variables by slot */
    double time;                 /* s */
    char msg[512];               /* error message set by the model */
} ModelData;

/* variable by name: V(x) is m->v[VR_x]; S(s) is the String variable s */
#define V(name) (m->v[VR_##name])
#define S(name) (m->str[SLOT_##name])

/* all variables at their start values */
static void model_defaults(ModelData *m) {
    int i;
    memset(m, 0, sizeof *m);
    for (i = 0; i < N_VARS; i++) m->v[i] = START_VALUES[i];
    for (i = 0; i < N_STRINGS; i++) strncpy(m->str[i], STRING_START[i], STRING_SIZE - 1);
}

/* Compute derived quantities, initial states and outputs from parameters and
 * inputs (run at exit of initialization mode, and before outputs are read in
 * initialization mode after inputs changed). Return 0, or nonzero with m->msg. */
int model_initialize(ModelData *m);

/* Advance from t to t + h (s) with the current inputs. Return 0, or nonzero
 * with m->msg set (the wrapper returns fmiError). */
int model_step(ModelData *m, double t, double h);

#endif
