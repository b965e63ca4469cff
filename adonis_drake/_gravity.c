/* The joint torques that hold a tree of revolute (and weld) joints against gravity, g_c(q) = -tau_g(q).
 *
 * Drake's InverseDynamics computes the same in gravity-compensation mode at ~66k instructions a
 * step for Adonis (its own context, a full inverse-dynamics pass); this is ~1 us. The tree is not
 * written here: adonis_drake.gravity reads every body's inboard joint, mass and centre of mass from
 * the MultibodyPlant, and a test checks the result against MultibodyPlant.CalcGravityGeneralizedForces.
 *
 * params (float64): gx, gy, gz, n_bodies, then per body in base-to-tip order: parent (index in this
 * list, -1 for the world), q_index (-1 for a weld), x_index (of its rate in x), v_index (its place
 * among the generalized velocities), X_PF (R row-major 9, p 3), axis_F (3), X_MB (R 9, p 3), mass,
 * p_BoBcm_B (3).
 * gravity_compensation(params, x, dt, out, offset): writes g_c at q = x_q + dt x_v (the positions
 * one step of dt ahead, to first order: the torques act on the next step) into out[offset + v].
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

#include "_pose.h"

#define MAX_BODIES 64
#define BODY_SIZE 35

static PyObject *gravity_compensation(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 5) {
        PyErr_SetString(PyExc_TypeError, "gravity_compensation(params, x, dt, out, offset) takes 5 arguments");
        return NULL;
    }
    const double dt = PyFloat_AsDouble(args[2]);
    const Py_ssize_t offset = PyLong_AsSsize_t(args[4]);
    if (PyErr_Occurred()) return NULL;
    if (offset < 0) {
        PyErr_SetString(PyExc_ValueError, "offset: must be >= 0");
        return NULL;
    }
    Py_buffer pb, xb, ob;
    if (PyObject_GetBuffer(args[0], &pb, PyBUF_C_CONTIGUOUS) < 0) return NULL;
    if (PyObject_GetBuffer(args[1], &xb, PyBUF_C_CONTIGUOUS) < 0) {
        PyBuffer_Release(&pb);
        return NULL;
    }
    if (PyObject_GetBuffer(args[3], &ob, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE) < 0) {
        PyBuffer_Release(&pb);
        PyBuffer_Release(&xb);
        return NULL;
    }
    const double *P = (const double *)pb.buf;
    const double *x = (const double *)xb.buf;
    double *out = (double *)ob.buf;
    const Py_ssize_t n_params = pb.len / (Py_ssize_t)sizeof(double);
    const Py_ssize_t n_x = xb.len / (Py_ssize_t)sizeof(double);
    const Py_ssize_t n_out = ob.len / (Py_ssize_t)sizeof(double);
    const char *error = NULL;
    const int n = n_params >= 4 ? (int)P[3] : -1;
    if (n < 0 || n > MAX_BODIES || 4 + (Py_ssize_t)n * BODY_SIZE != n_params) error = "params: bad body count or length";
    Pose X_WB[MAX_BODIES];
    double origin[MAX_BODIES][3], axis_W[MAX_BODIES][3], mass[MAX_BODIES], moment[MAX_BODIES][3];
    for (int b = 0; b < n && !error; ++b) {
        const double *B = P + 4 + (Py_ssize_t)b * BODY_SIZE;
        const int parent = (int)B[0], qi = (int)B[1], xi = (int)B[2], vi = (int)B[3];
        if (parent >= b || qi >= n_x || (qi >= 0 && (xi < 0 || xi >= n_x || vi < 0 || offset + vi >= n_out))) {
            error = "params: a parent after its child, or an index outside x or out";
            break;
        }
        Pose X_WF;
        if (parent < 0) {
            read_pose(B + 4, &X_WF);
        } else {
            Pose X_PF;
            read_pose(B + 4, &X_PF);
            compose(&X_WB[parent], &X_PF, &X_WF);
        }
        const double *k = B + 16;
        for (int i = 0; i < 3; ++i) {
            origin[b][i] = X_WF.p[i];
            axis_W[b][i] = X_WF.R[3 * i] * k[0] + X_WF.R[3 * i + 1] * k[1] + X_WF.R[3 * i + 2] * k[2];
        }
        if (qi >= 0) rotate_about(&X_WF, k, x[qi] + dt * x[xi]);
        Pose X_MB;
        read_pose(B + 19, &X_MB);
        compose(&X_WF, &X_MB, &X_WB[b]);
        mass[b] = B[31];
        const double *c = B + 32;
        for (int i = 0; i < 3; ++i) {
            const double c_W = X_WB[b].R[3 * i] * c[0] + X_WB[b].R[3 * i + 1] * c[1] + X_WB[b].R[3 * i + 2] * c[2] +
                               X_WB[b].p[i];
            moment[b][i] = mass[b] * c_W;
        }
    }
    if (!error) {
        const double g[3] = {P[0], P[1], P[2]};
        /* Tip to base: each body's subtree mass and first moment, then its joint's torque
         * tau_g = a . ((S - M o) x g); the compensation is its negative. */
        for (int b = n - 1; b >= 0; --b) {
            const double *B = P + 4 + (Py_ssize_t)b * BODY_SIZE;
            const int parent = (int)B[0], qi = (int)B[1], vi = (int)B[3];
            if (qi >= 0) {
                const double r0 = moment[b][0] - mass[b] * origin[b][0];
                const double r1 = moment[b][1] - mass[b] * origin[b][1];
                const double r2 = moment[b][2] - mass[b] * origin[b][2];
                const double t0 = r1 * g[2] - r2 * g[1], t1 = r2 * g[0] - r0 * g[2], t2 = r0 * g[1] - r1 * g[0];
                out[offset + vi] = -(axis_W[b][0] * t0 + axis_W[b][1] * t1 + axis_W[b][2] * t2);
            }
            if (parent >= 0) {
                mass[parent] += mass[b];
                for (int i = 0; i < 3; ++i) moment[parent][i] += moment[b][i];
            }
        }
    }
    PyBuffer_Release(&pb);
    PyBuffer_Release(&xb);
    PyBuffer_Release(&ob);
    if (error) {
        PyErr_SetString(PyExc_ValueError, error);
        return NULL;
    }
    Py_RETURN_NONE;
}

static PyMethodDef methods[] = {
    {"gravity_compensation", (PyCFunction)(void (*)(void))gravity_compensation, METH_FASTCALL,
     "gravity_compensation(params, x, dt, out, offset): -tau_g(q + dt v) into out[offset + v_index] "
     "(see adonis_drake.gravity)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_gravity", "Gravity compensation torques of a tree of revolute joints.", -1, methods,
    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__gravity(void) { return PyModule_Create(&module); }
