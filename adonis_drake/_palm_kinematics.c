/* Positions and velocities of points at the end of serial chains of revolute joints.
 *
 * The force-field controller needs both palms' p_WP and v_WP every 1 ms step. Through pydrake
 * that is five bound calls (set the state, two poses, two velocities) costing ~30 us a step in the
 * run, for ~1 us of arithmetic; here it is one call. The chains' geometry is not written here:
 * adonis_drake.palm_kinematics reads every joint's frames and axis from the MultibodyPlant and
 * packs them into `params`, and a test checks the results against Drake's own kinematics.
 *
 * params (float64): n_chains, then per chain: n_joints, X_WF1 (the fixed pose of the first joint's
 * frame F in the world: R row-major 9, p 3), then per joint (base to tip): q_index, x_index (of
 * its rate in x), axis_F (3), X_MF' (the fixed pose of the next joint's F in this joint's M; R 9,
 * p 3), and last p_MQ (3), the point in the last joint's M frame. Welds are folded into the fixed
 * poses. x: the plant state [q; v].
 * Returns a tuple of n_chains (x, y, z) positions, then n_chains (x, y, z) velocities, world frame.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

#include "_pose.h"

#define MAX_CHAINS 4
#define MAX_JOINTS 32
#define JOINT_SIZE 17 /* q_index, x_index, axis (3), X_MF' (12) */

static PyObject *point_kinematics(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "point_kinematics(params, x) takes two arguments");
        return NULL;
    }
    Py_buffer pb, xb;
    if (PyObject_GetBuffer(args[0], &pb, PyBUF_C_CONTIGUOUS) < 0) return NULL;
    if (PyObject_GetBuffer(args[1], &xb, PyBUF_C_CONTIGUOUS) < 0) {
        PyBuffer_Release(&pb);
        return NULL;
    }
    const double *P = (const double *)pb.buf;
    const double *x = (const double *)xb.buf;
    const Py_ssize_t n_params = pb.len / (Py_ssize_t)sizeof(double);
    const Py_ssize_t n_x = xb.len / (Py_ssize_t)sizeof(double);
    double pos[MAX_CHAINS][3], vel[MAX_CHAINS][3];
    const char *error = NULL;
    Py_ssize_t at = 1;
    const int n_chains = n_params > 0 ? (int)P[0] : 0;
    if (n_chains < 1 || n_chains > MAX_CHAINS) error = "params: bad chain count";
    for (int c = 0; c < n_chains && !error; ++c) {
        if (at >= n_params) { error = "params: truncated"; break; }
        const int n_joints = (int)P[at++];
        if (n_joints < 0 || n_joints > MAX_JOINTS || at + 12 + (Py_ssize_t)n_joints * JOINT_SIZE + 3 > n_params) {
            error = "params: truncated or bad joint count";
            break;
        }
        Pose X;
        read_pose(P + at, &X);
        at += 12;
        double origin[MAX_JOINTS][3], axis_W[MAX_JOINTS][3], rate[MAX_JOINTS];
        for (int j = 0; j < n_joints; ++j) {
            const double *J = P + at;
            at += JOINT_SIZE;
            const int qi = (int)J[0], xi = (int)J[1];
            if (qi < 0 || xi < 0 || qi >= n_x || xi >= n_x) { error = "x: a joint's index is outside x (too short a state?)"; break; }
            const double *k = J + 2;
            for (int i = 0; i < 3; ++i) {
                origin[j][i] = X.p[i];
                axis_W[j][i] = X.R[3 * i] * k[0] + X.R[3 * i + 1] * k[1] + X.R[3 * i + 2] * k[2];
            }
            rate[j] = x[xi];
            rotate_about(&X, k, x[qi]); /* X_WM */
            Pose X_MF;
            read_pose(J + 5, &X_MF);
            compose(&X, &X_MF, &X); /* the next joint's F, or the end body's point frame */
        }
        if (error) break;
        const double *p_Q = P + at;
        at += 3;
        for (int i = 0; i < 3; ++i) {
            pos[c][i] = X.R[3 * i] * p_Q[0] + X.R[3 * i + 1] * p_Q[1] + X.R[3 * i + 2] * p_Q[2] + X.p[i];
            vel[c][i] = 0.0;
        }
        /* v_WQ = sum over the joints of qdot_j (a_j x (p_WQ - o_j)). */
        for (int j = 0; j < n_joints; ++j) {
            const double w = rate[j];
            const double *a = axis_W[j];
            const double r0 = pos[c][0] - origin[j][0], r1 = pos[c][1] - origin[j][1], r2 = pos[c][2] - origin[j][2];
            vel[c][0] += w * (a[1] * r2 - a[2] * r1);
            vel[c][1] += w * (a[2] * r0 - a[0] * r2);
            vel[c][2] += w * (a[0] * r1 - a[1] * r0);
        }
    }
    PyBuffer_Release(&pb);
    PyBuffer_Release(&xb);
    if (error) {
        PyErr_SetString(PyExc_ValueError, error);
        return NULL;
    }
    PyObject *result = PyTuple_New(2 * n_chains);
    if (!result) return NULL;
    for (int c = 0; c < n_chains; ++c) {
        PyObject *p = Py_BuildValue("(ddd)", pos[c][0], pos[c][1], pos[c][2]);
        PyObject *v = Py_BuildValue("(ddd)", vel[c][0], vel[c][1], vel[c][2]);
        if (!p || !v) {
            Py_XDECREF(p);
            Py_XDECREF(v);
            Py_DECREF(result);
            return NULL;
        }
        PyTuple_SET_ITEM(result, c, p);
        PyTuple_SET_ITEM(result, n_chains + c, v);
    }
    return result;
}

static PyMethodDef methods[] = {
    {"point_kinematics", (PyCFunction)(void (*)(void))point_kinematics, METH_FASTCALL,
     "point_kinematics(params, x) -> (p_0, ..., p_n-1, v_0, ..., v_n-1): world-frame position and velocity "
     "of each chain's end point at state x = [q; v] (see adonis_drake.palm_kinematics)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_palm_kinematics", "Compiled end-point kinematics of serial revolute chains.", -1, methods,
    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__palm_kinematics(void) { return PyModule_Create(&module); }
