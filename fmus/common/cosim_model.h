/* Interface between a cosim C model and the generic FMI 2.0 / 3.0 CS wrappers.
 *
 * A model directory holds model.c (the physics) and the generated vars.h
 * (value references VR_<name>, N_VARS, START_VALUES; generated from the
 * Python twin's variable list by tools/build_fmus.py, never edited by hand).
 * All variables (Real, Integer, Boolean) are stored as doubles in v[], indexed
 * by value reference; the model's hidden states live in s[].
 */
#ifndef COSIM_MODEL_H
#define COSIM_MODEL_H

#include "vars.h"

#ifndef N_STATES
#define N_STATES 0
#endif

typedef struct {
    double v[N_VARS];            /* variables by value reference (SI units) */
    double s[N_STATES + 1];      /* hidden states of the model */
    double time;                 /* s */
    char msg[512];               /* error message set by the model */
} ModelData;

/* variable by name: V(x) is m->v[VR_x] */
#define V(name) (m->v[VR_##name])

/* Compute derived quantities, initial states and outputs from parameters and
 * inputs (run at exit of initialization mode, and before outputs are read in
 * initialization mode after inputs changed). Return 0, or nonzero with m->msg. */
int model_initialize(ModelData *m);

/* Advance from t to t + h (s) with the current inputs. Return 0, or nonzero
 * with m->msg set (the wrapper returns fmiError). */
int model_step(ModelData *m, double t, double h);

#endif
