/*
 * controller_step.c -- one sample of a digital controller, as firmware runs
 * it and as the simulator's sampled timing does: torque law, saturation,
 * forward-Euler update of the controller state and its projection. No libc
 * calls.
 */
#include "ctgen_math.h"

void ctgen_saturate(ctgen_real *tau, const ctgen_real *tau_max, int nq)
{
    int i;
    for (i = 0; i < nq; ++i) {
        if (tau[i] > tau_max[i]) {
            tau[i] = tau_max[i];
        } else if (tau[i] < -tau_max[i]) {
            tau[i] = -tau_max[i];
        }
    }
}

ctgen_status ctgen_controller_step(const ctgen_controller *ctrl, ctgen_real t,
                                   ctgen_real ts, const ctgen_real *q,
                                   const ctgen_real *dq, const ctgen_real *ddq,
                                   const ctgen_reference *ref,
                                   const ctgen_real *tau_max, ctgen_real *z,
                                   ctgen_real *tau)
{
    ctgen_real zdot[CTGEN_MAX_NZ];
    int i;
    if (ctrl == NULL || q == NULL || dq == NULL || ref == NULL || tau == NULL
        || (ctrl->n_state > 0 && z == NULL) || !(ts >= 0)
        || (ctrl->uses_acceleration && ts > 0 && ddq == NULL)) {
        return CTGEN_ERR_ARG;
    }
    if (ctrl->torque(ctrl->ctx, t, q, dq, z, ref, tau) != 0) {
        return CTGEN_ERR_CONTROLLER;
    }
    if (tau_max != NULL) {
        ctgen_saturate(tau, tau_max, ctrl->nq);
    }
    if (ctrl->n_state == 0 || ts == 0) {
        return CTGEN_OK;
    }
    /* zdot at the sample's state, before z moves: the torque above and the
     * update below see the same z (explicit Euler). */
    if (ctrl->state_deriv(ctrl->ctx, t, q, dq, ddq, z, ref, zdot) != 0) {
        return CTGEN_ERR_CONTROLLER;
    }
    for (i = 0; i < ctrl->n_state; ++i) {
        z[i] += ts * zdot[i];
    }
    if (ctrl->project != NULL && ctrl->project(ctrl->ctx, z) != 0) {
        return CTGEN_ERR_CONTROLLER;
    }
    return CTGEN_OK;
}

ctgen_status ctgen_controller_initial_state(const ctgen_controller *ctrl, ctgen_real *z)
{
    int i;
    if (ctrl == NULL || ctrl->n_state < 0 || ctrl->n_state > CTGEN_MAX_NZ || (ctrl->n_state > 0 && z == NULL)) {
        return CTGEN_ERR_ARG;
    }
    for (i = 0; i < ctrl->n_state; ++i) {
        z[i] = ctrl->state0 != NULL ? ctrl->state0[i] : CTGEN_R(0);
    }
    if (ctrl->n_state > 0 && ctrl->project != NULL && ctrl->project(ctrl->ctx, z) != 0) {
        return CTGEN_ERR_CONTROLLER;
    }
    return CTGEN_OK;
}
