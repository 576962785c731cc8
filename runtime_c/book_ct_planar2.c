/*
 * book_ct_planar2.c -- the textbook's hand-written computed-torque law for the two-link
 * planar arm, the yardstick ctgen's generated ct_pd is timed against (ctgen bench).
 *
 * Transcribed from subroutine CTL of Lewis, Dawson and Abdallah, Example 3.4-1 (Fig.
 * 3.4-2), with the part the scan cuts off completed from equation (1) of the example:
 * M(q), N(q, dq) = V + G, then tau = M (qdd_d + kv edot + kp e) + N.
 */
#include <math.h>

#include "book_ct_planar2.h"

void book_ct_planar2(const double x[4], const double qd[2], const double qdp[2],
                     const double qdpp[2], double kp, double kv, double tau[2])
{
    const double m1 = 1.0, m2 = 1.0, a1 = 1.0, a2 = 1.0, g = 9.8;
    /* COMPUTE TRACKING ERRORS */
    const double e1 = qd[0] - x[0], e2 = qd[1] - x[1];
    const double ep1 = qdp[0] - x[2], ep2 = qdp[1] - x[3];
    /* COMPUTATION OF M(q), N(q,qp) */
    const double c2 = cos(x[1]);
    const double m11 = (m1 + m2) * a1 * a1 + m2 * a2 * a2 + 2 * m2 * a1 * a2 * c2;
    const double m12 = m2 * a2 * a2 + m2 * a1 * a2 * c2;
    const double m22 = m2 * a2 * a2;
    const double s2 = sin(x[1]);
    const double c12 = cos(x[0] + x[1]);
    const double n1 = -m2 * a1 * a2 * (2 * x[2] * x[3] + x[3] * x[3]) * s2
                      + (m1 + m2) * g * a1 * cos(x[0]) + m2 * g * a2 * c12;
    const double n2 = m2 * a1 * a2 * x[2] * x[2] * s2 + m2 * g * a2 * c12;
    /* COMPUTED-TORQUE CONTROL LAW */
    const double s1 = qdpp[0] + kv * ep1 + kp * e1;
    const double s2d = qdpp[1] + kv * ep2 + kp * e2;
    tau[0] = m11 * s1 + m12 * s2d + n1;
    tau[1] = m12 * s1 + m22 * s2d + n2;
}
