/*
 * mujoco_plant.h -- MuJoCo's physics as the plant of ctgen_simulate, through
 * MuJoCo's C API (the libmujoco and headers the `mujoco` wheel ships).
 *
 * Host programs only (ctgen_sim built with MUJOCO_DIR=...): MuJoCo
 * allocates its model and data. The model is a compiled binary model (MJB)
 * that ctgen prepares in Python (the exported MJCF of a chain spec, or a
 * URDF through MuJoCo's parser, with the plant's parameters, payload body,
 * gravity, step and integrator in it; contacts and joint limits disabled)
 * and checks joint by joint against the spec before it is saved. Its joints
 * must be the arm's, in order: nq hinge or slide joints, joint i at qpos i
 * and dof i.
 *
 * With MuJoCo's RK4 integrator the plant is forward dynamics (mj_forward:
 * qacc from qpos, qvel and qfrc_applied), which the loop integrates with its
 * own RK4, calling the controller at every stage as the timing says: the same
 * loop as the generated plant, step for step. With MuJoCo's Euler or
 * implicit integrators the plant steps itself (mj_step under the torque
 * held over the step); a state MuJoCo finds bad (its mjWARN_BADQACC, after
 * which it resets) comes back as NaN, so the loop reports divergence.
 */
#ifndef CTGEN_MUJOCO_PLANT_H
#define CTGEN_MUJOCO_PLANT_H

#include "ctgen_runtime.h"

/** One MuJoCo model and its data; owned by the caller, released by
 * ctgen_mujoco_plant_close. */
typedef struct ctgen_mujoco_plant {
    struct mjModel_ *model;
    struct mjData_ *data;
    int nq;
} ctgen_mujoco_plant;

/**
 * Load a binary MuJoCo model and check that its joints are the arm's.
 *
 * Parameters
 * ----------
 * plant : ctgen_mujoco_plant*
 *     Output.
 * path : const char*
 *     The MJB file.
 * nq : int
 *     The arm's joints, 1..CTGEN_MAX_NQ.
 * error, error_size : char*, size_t
 *     A one-line reason on failure (may be NULL).
 *
 * Returns
 * -------
 * ctgen_status
 *     CTGEN_OK; CTGEN_ERR_ARG when the file cannot be loaded; CTGEN_ERR_NQ
 *     when its joints are not nq hinge or slide joints in order.
 */
ctgen_status ctgen_mujoco_plant_open(ctgen_mujoco_plant *plant, const char *path, int nq,
                                     char *error, size_t error_size);

/** The plant for ctgen_simulate: forward dynamics with MuJoCo's RK4
 * integrator, a self-stepping plant with the others. */
ctgen_plant ctgen_mujoco_plant_interface(ctgen_mujoco_plant *plant);

/** Release the model and data (safe on a plant that failed to open). */
void ctgen_mujoco_plant_close(ctgen_mujoco_plant *plant);

#endif
