/* Rigid transforms for the force field's compiled kernels (_palm_kinematics.c, _gravity.c). */
#ifndef ADONIS_DRAKE_POSE_H
#define ADONIS_DRAKE_POSE_H

#include <math.h>

typedef struct {
    double R[9]; /* row-major */
    double p[3];
} Pose;

/* out = a * b (out may be a or b). */
static inline void compose(const Pose *a, const Pose *b, Pose *out) {
    Pose r;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j)
            r.R[3 * i + j] = a->R[3 * i] * b->R[j] + a->R[3 * i + 1] * b->R[3 + j] + a->R[3 * i + 2] * b->R[6 + j];
        r.p[i] = a->R[3 * i] * b->p[0] + a->R[3 * i + 1] * b->p[1] + a->R[3 * i + 2] * b->p[2] + a->p[i];
    }
    *out = r;
}

/* A pose packed as R row-major (9) then p (3), as adonis_drake packs RigidTransforms. */
static inline void read_pose(const double *src, Pose *out) {
    for (int i = 0; i < 9; ++i) out->R[i] = src[i];
    for (int i = 0; i < 3; ++i) out->p[i] = src[9 + i];
}

/* X = X * Rot(k, q): the rotation by q about the unit axis k (Rodrigues) composed on the right. */
static inline void rotate_about(Pose *X, const double *k, double q) {
    const double c = cos(q), s = sin(q), t = 1.0 - c;
    const double x = k[0], y = k[1], z = k[2];
    const double Rk[9] = {t * x * x + c,     t * x * y - s * z, t * x * z + s * y,
                          t * x * y + s * z, t * y * y + c,     t * y * z - s * x,
                          t * x * z - s * y, t * y * z + s * x, t * z * z + c};
    double R[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            R[3 * i + j] = X->R[3 * i] * Rk[j] + X->R[3 * i + 1] * Rk[3 + j] + X->R[3 * i + 2] * Rk[6 + j];
    for (int i = 0; i < 9; ++i) X->R[i] = R[i];
}

#endif
