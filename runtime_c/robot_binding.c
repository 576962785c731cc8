/*
 * robot_binding.c -- wraps the generated <r>_fd and <r>_ct_pd (CasADi
 * calling convention) as the runtime's plant and torque-law callbacks.
 */
#include <string.h>

#include "robot_binding.h"
#include "ctgen_math.h"

#define CTGEN_STR_(x) #x
#define CTGEN_STR(x) CTGEN_STR_(x)

/* With --symbolic-params every generated function takes p as its last
 * input, right after its documented ones. */
#define CTGEN_FD_N_ARGS 3
#define CTGEN_CT_PD_N_ARGS 7

typedef char ctgen_check_fd_args[CTGEN_FN_SIZE(fd, _SZ_ARG) >= CTGEN_FD_N_ARGS + (CTGEN_ROBOT_NP > 0) ? 1 : -1];
typedef char ctgen_check_ct_pd_args[CTGEN_FN_SIZE(ct_pd, _SZ_ARG) >= CTGEN_CT_PD_N_ARGS + (CTGEN_ROBOT_NP > 0) ? 1 : -1];

#if CTGEN_ROBOT_NP > 0
static const ctgen_real nominal_params[CTGEN_ROBOT_NP] = CTGEN_UC(_P_NOMINAL);
#endif

const char *ctgen_robot_name(void)
{
    return CTGEN_STR(CTGEN_ROBOT);
}

int ctgen_robot_nq(void)
{
    return CTGEN_ROBOT_NQ;
}

int ctgen_robot_np(void)
{
    return CTGEN_ROBOT_NP;
}

const ctgen_real *ctgen_robot_nominal_params(void)
{
#if CTGEN_ROBOT_NP > 0
    return nominal_params;
#else
    return NULL;
#endif
}

static void copy_params(ctgen_real *dst, const ctgen_real *src, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        dst[i] = src[i];
    }
}

ctgen_status ctgen_robot_init(ctgen_robot *robot)
{
    static const ctgen_robot zero;
    if (robot == NULL) {
        return CTGEN_ERR_ARG;
    }
    /* Also enforced at compile time; kept so a start-up check exists even
     * where that typedef is patched out. */
    if (CTGEN_ROBOT_NQ < 1 || CTGEN_ROBOT_NQ > CTGEN_MAX_NQ) {
        return CTGEN_ERR_NQ;
    }
    *robot = zero;
#if CTGEN_ROBOT_NP > 0
    copy_params(robot->plant_p, nominal_params, CTGEN_ROBOT_NP);
    copy_params(robot->ctrl_p, nominal_params, CTGEN_ROBOT_NP);
#endif
    return CTGEN_OK;
}

static ctgen_status set_params(ctgen_real *dst, const ctgen_real *p, int np)
{
    int i;
    if (p == NULL || np != CTGEN_ROBOT_NP || np < 1) {
        return CTGEN_ERR_ARG;
    }
    for (i = 0; i < np; ++i) {
        if (!ctgen_is_finite(p[i])) {
            return CTGEN_ERR_ARG;
        }
    }
    copy_params(dst, p, np);
    return CTGEN_OK;
}

ctgen_status ctgen_robot_set_plant_params(ctgen_robot *robot,
                                          const ctgen_real *p, int np)
{
    return robot == NULL ? CTGEN_ERR_ARG : set_params(robot->plant_p, p, np);
}

ctgen_status ctgen_robot_set_ctrl_params(ctgen_robot *robot,
                                         const ctgen_real *p, int np)
{
    return robot == NULL ? CTGEN_ERR_ARG : set_params(robot->ctrl_p, p, np);
}

/* qdd = <r>_fd(q, dq, tau[, plant_p]). */
static int robot_fd(void *ctx, const ctgen_real *q, const ctgen_real *dq,
                    const ctgen_real *tau, ctgen_real *qdd)
{
    ctgen_robot *robot = (ctgen_robot *)ctx;
    robot->fd_work.arg[0] = q;
    robot->fd_work.arg[1] = dq;
    robot->fd_work.arg[2] = tau;
#if CTGEN_ROBOT_NP > 0
    robot->fd_work.arg[CTGEN_FD_N_ARGS] = robot->plant_p;
#endif
    robot->fd_work.res[0] = qdd;
    return CTGEN_FN(fd)(robot->fd_work.arg, robot->fd_work.res,
                        robot->fd_work.iw, robot->fd_work.w, 0);
}

/* tau = <r>_ct_pd(q, dq, qr, dqr, ddqr, kp, kv[, ctrl_p]); stateless and
 * time-invariant, so t and z are unused. */
static int robot_ct_pd(void *ctx, ctgen_real t, const ctgen_real *q,
                       const ctgen_real *dq, const ctgen_real *z,
                       const ctgen_reference *ref, ctgen_real *tau)
{
    ctgen_robot *robot = (ctgen_robot *)ctx;
    (void)t;
    (void)z;
    robot->ct_pd_work.arg[0] = q;
    robot->ct_pd_work.arg[1] = dq;
    robot->ct_pd_work.arg[2] = ref->qr;
    robot->ct_pd_work.arg[3] = ref->dqr;
    robot->ct_pd_work.arg[4] = ref->ddqr;
    robot->ct_pd_work.arg[5] = robot->gains.kp;
    robot->ct_pd_work.arg[6] = robot->gains.kv;
#if CTGEN_ROBOT_NP > 0
    robot->ct_pd_work.arg[CTGEN_CT_PD_N_ARGS] = robot->ctrl_p;
#endif
    robot->ct_pd_work.res[0] = tau;
    return CTGEN_FN(ct_pd)(robot->ct_pd_work.arg, robot->ct_pd_work.res,
                           robot->ct_pd_work.iw, robot->ct_pd_work.w, 0);
}

/* The controllers this binding knows. A new law is one wrapper above and
 * one row here; wrap the row in #ifdef <r>_<law>_SZ_ARG when not every
 * robot is generated with it. */
typedef struct controller_entry {
    const char *name;
    int n_state;
    ctgen_torque_fn torque;
    ctgen_ctrl_state_fn state_deriv;
} controller_entry;

static const controller_entry controllers[] = {
    {"ct_pd", 0, robot_ct_pd, NULL},
};

#define N_CONTROLLERS ((int)(sizeof controllers / sizeof controllers[0]))

ctgen_plant ctgen_robot_plant(ctgen_robot *robot)
{
    ctgen_plant plant;
    plant.nq = CTGEN_ROBOT_NQ;
    plant.fd = robot_fd;
    plant.ctx = robot;
    return plant;
}

int ctgen_robot_controller_count(void)
{
    return N_CONTROLLERS;
}

const char *ctgen_robot_controller_name(int i)
{
    return (i >= 0 && i < N_CONTROLLERS) ? controllers[i].name : NULL;
}

ctgen_status ctgen_robot_controller(ctgen_robot *robot, const char *name,
                                    const ctgen_gains *gains,
                                    ctgen_controller *ctrl)
{
    int i;
    if (robot == NULL || name == NULL || gains == NULL || ctrl == NULL) {
        return CTGEN_ERR_ARG;
    }
    for (i = 0; i < N_CONTROLLERS; ++i) {
        if (strcmp(controllers[i].name, name) == 0) {
            robot->gains = *gains;
            ctrl->name = controllers[i].name;
            ctrl->nq = CTGEN_ROBOT_NQ;
            ctrl->n_state = controllers[i].n_state;
            ctrl->torque = controllers[i].torque;
            ctrl->state_deriv = controllers[i].state_deriv;
            ctrl->ctx = robot;
            return CTGEN_OK;
        }
    }
    return CTGEN_ERR_UNKNOWN_CONTROLLER;
}
