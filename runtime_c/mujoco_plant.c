/*
 * mujoco_plant.c -- MuJoCo's physics as the plant of ctgen_simulate
 * (mujoco_plant.h).
 */
#include "mujoco_plant.h"

#include <stdio.h>

#include <mujoco/mujoco.h>

#include "ctgen_math.h"

static void set_error(char *error, size_t size, const char *text, const char *path)
{
    if (error != NULL && size > 0) {
        snprintf(error, size, text, path);
    }
}

/* Joint i must be a hinge or slide at qpos i and dof i: the arm's joints in
 * the arm's order (ctgen checked their names before saving the model). */
static int joints_are_the_arms(const mjModel *m, int nq)
{
    int i;
    if (m->nq != nq || m->nv != nq || m->njnt != nq) {
        return 0;
    }
    for (i = 0; i < nq; ++i) {
        if ((m->jnt_type[i] != mjJNT_HINGE && m->jnt_type[i] != mjJNT_SLIDE)
            || m->jnt_qposadr[i] != i || m->jnt_dofadr[i] != i) {
            return 0;
        }
    }
    return 1;
}

ctgen_status ctgen_mujoco_plant_open(ctgen_mujoco_plant *plant, const char *path, int nq,
                                     char *error, size_t error_size)
{
    set_error(error, error_size, "%s", "");
    if (plant == NULL || path == NULL) {
        set_error(error, error_size, "%s", "no plant or no model path");
        return CTGEN_ERR_ARG;
    }
    plant->model = NULL;
    plant->data = NULL;
    plant->nq = nq;
    if (nq < 1 || nq > CTGEN_MAX_NQ) {
        set_error(error, error_size, "%s", "the arm's joints are out of range");
        return CTGEN_ERR_NQ;
    }
    plant->model = mj_loadModel(path, NULL);
    if (plant->model == NULL) {
        set_error(error, error_size, "MuJoCo cannot load the model '%s'", path);
        return CTGEN_ERR_ARG;
    }
    if (!joints_are_the_arms(plant->model, nq)) {
        set_error(error, error_size, "the joints of the MuJoCo model '%s' are not the arm's", path);
        ctgen_mujoco_plant_close(plant);
        return CTGEN_ERR_NQ;
    }
    plant->data = mj_makeData(plant->model);
    if (plant->data == NULL) {
        set_error(error, error_size, "MuJoCo cannot make the data of '%s'", path);
        ctgen_mujoco_plant_close(plant);
        return CTGEN_ERR_ARG;
    }
    return CTGEN_OK;
}

void ctgen_mujoco_plant_close(ctgen_mujoco_plant *plant)
{
    if (plant == NULL) {
        return;
    }
    if (plant->data != NULL) {
        mj_deleteData(plant->data);
    }
    if (plant->model != NULL) {
        mj_deleteModel(plant->model);
    }
    plant->data = NULL;
    plant->model = NULL;
}

static void load_state(ctgen_mujoco_plant *p, const ctgen_real *q, const ctgen_real *dq,
                       const ctgen_real *tau)
{
    int i;
    for (i = 0; i < p->nq; ++i) {
        p->data->qpos[i] = (mjtNum)q[i];
        p->data->qvel[i] = (mjtNum)dq[i];
        p->data->qfrc_applied[i] = (mjtNum)tau[i];
    }
}

/* MuJoCo's counts of bad qpos, qvel and qacc (|x| > mjMAXVAL or not finite),
 * zeroed before each call: after a reset it zeroes them itself and counts one,
 * so a count compared with the one before could miss a second bad state. */
static void clear_bad_state_counts(mjData *d)
{
    d->warning[mjWARN_BADQPOS].number = 0;
    d->warning[mjWARN_BADQVEL].number = 0;
    d->warning[mjWARN_BADQACC].number = 0;
}

static int bad_state(const mjData *d)
{
    return d->warning[mjWARN_BADQPOS].number > 0 || d->warning[mjWARN_BADQVEL].number > 0
           || d->warning[mjWARN_BADQACC].number > 0;
}

/* out = NaN when MuJoCo found the state bad (it has reset its own), else
 * MuJoCo's values: the loop then reports divergence, as mj_step's checks
 * would have ended the run. */
static void copy_out(const mjData *d, int nq, const mjtNum *from, ctgen_real *out)
{
    const int bad = bad_state(d);
    int i;
    for (i = 0; i < nq; ++i) {
        out[i] = bad ? (ctgen_real)NAN : (ctgen_real)from[i];
    }
}

/* qdd = qacc of mj_forward at (q, dq) under tau, with the checks mj_step
 * makes around it (mj_checkPos, mj_checkVel, mj_checkAcc). */
static int mujoco_fd(void *ctx, const ctgen_real *q, const ctgen_real *dq,
                     const ctgen_real *tau, ctgen_real *qdd)
{
    ctgen_mujoco_plant *p = (ctgen_mujoco_plant *)ctx;
    clear_bad_state_counts(p->data);
    load_state(p, q, dq, tau);
    mj_checkPos(p->model, p->data);
    mj_checkVel(p->model, p->data);
    mj_forward(p->model, p->data);
    mj_checkAcc(p->model, p->data);
    copy_out(p->data, p->nq, p->data->qacc, qdd);
    return 0;
}

/* One mj_step of h from t under tau held. */
static int mujoco_step(void *ctx, ctgen_real t, ctgen_real h, const ctgen_real *tau,
                       ctgen_real *q, ctgen_real *dq)
{
    ctgen_mujoco_plant *p = (ctgen_mujoco_plant *)ctx;
    clear_bad_state_counts(p->data);
    load_state(p, q, dq, tau);
    p->model->opt.timestep = (mjtNum)h;
    p->data->time = (mjtNum)t;
    mj_step(p->model, p->data);
    copy_out(p->data, p->nq, p->data->qpos, q);
    copy_out(p->data, p->nq, p->data->qvel, dq);
    return 0;
}

ctgen_plant ctgen_mujoco_plant_interface(ctgen_mujoco_plant *plant)
{
    ctgen_plant out;
    const int own_rk4 = plant->model->opt.integrator == mjINT_RK4;
    out.nq = plant->nq;
    out.fd = own_rk4 ? mujoco_fd : NULL;
    out.step = own_rk4 ? NULL : mujoco_step;
    out.ctx = plant;
    return out;
}
