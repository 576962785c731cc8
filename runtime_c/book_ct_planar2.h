/*
 * book_ct_planar2.h -- the textbook's hand-written PD computed-torque law for the
 * two-link planar arm of Example 3.4-1 (m1 = m2 = 1 kg, a1 = a2 = 1 m, g = 9.8).
 */
#ifndef BOOK_CT_PLANAR2_H
#define BOOK_CT_PLANAR2_H

/**
 * tau = M(q) (qdd_d + kv edot + kp e) + N(q, dq), scalar gains as in the book.
 *
 * Parameters
 * ----------
 * x : const double[4]
 *     State [q1, q2, dq1, dq2] (rad, rad/s).
 * qd, qdp, qdpp : const double[2]
 *     Desired position (rad), velocity (rad/s), acceleration (rad/s^2).
 * kp, kv : double
 *     PD gains (1/s^2, 1/s).
 * tau : double[2]
 *     Output torques (N m).
 */
void book_ct_planar2(const double x[4], const double qd[2], const double qdp[2],
                     const double qdpp[2], double kp, double kv, double tau[2]);

#endif /* BOOK_CT_PLANAR2_H */
