/*
 * ctgen_defaults.h -- Lewis, Dawson and Abdallah, Example 3.4-1, as the
 * defaults of the simulator: written here once and read from here by the C
 * runtime (ctgen_sim, ctgen_sim_config_default) and by ctgen's Python side
 * (ctgen simulate, ctgen demo, ctgen robustness; ctgen.simulate.example reads
 * the #define lines below, one "name value" pair each).
 *
 * Two-link arm tracking theta1_d = 0.1 sin(2 pi t / 2), theta2_d = 0.1
 * cos(2 pi t / 2) (phase (i-1) pi/2) with kp = 100, kv = 20 (wn = 10,
 * zeta = 1), RK4 at h = 1 ms from 0 to 5 s.
 */
#ifndef CTGEN_DEFAULTS_H
#define CTGEN_DEFAULTS_H

#define CTGEN_DEFAULT_T_END 5.0
#define CTGEN_DEFAULT_STEP 0.001
#define CTGEN_DEFAULT_KP 100.0
#define CTGEN_DEFAULT_KV 20.0
/* Integral gain of ct_pid / pid_joint; ct_pid needs 0 < ki < kp kv = 2000. */
#define CTGEN_DEFAULT_KI 100.0
#define CTGEN_DEFAULT_AMP 0.1
#define CTGEN_DEFAULT_PERIOD 2.0
#define CTGEN_DEFAULT_OFFSET 0.0
/* A default rest-to-rest quintic move. */
#define CTGEN_DEFAULT_Q_START 0.0
#define CTGEN_DEFAULT_Q_END 0.5
#define CTGEN_DEFAULT_MOVE_TIME 1.0

/* The adaptive laws' (not the book's: ctgen's, said in docs/controllers.md):
 * Lambda [1/s], Kd per unit of the model's M_ii at q0 [1/s], and Gamma. */
#define CTGEN_ADAPTIVE_DEFAULT_LAMBDA 10.0
#define CTGEN_ADAPTIVE_DEFAULT_KD_PER_INERTIA 10.0
#define CTGEN_ADAPTIVE_DEFAULT_GAMMA 10.0
/* An adaptive computed torque's Gamma, scaled by each entry's unit kg m^k
 * (<R>_THETA_LENGTH_POWERS): CT_GAMMA * CT_LENGTH^(2 k), so that an entry
 * moves at the same relative rate whatever its unit (masses 100, first
 * moments 1, inertias, armatures and friction 0.01); its update divides by
 * M_hat, and the light wrist bodies' inertias would run away under one
 * uniform gain. */
#define CTGEN_ADAPTIVE_DEFAULT_CT_GAMMA 100.0
#define CTGEN_ADAPTIVE_DEFAULT_CT_LENGTH 0.1

/* The robust laws' boundary layer [rad/s] (ctgen's, docs/controllers.md). */
#define CTGEN_ROBUST_DEFAULT_EPS 0.01

#endif /* CTGEN_DEFAULTS_H */
