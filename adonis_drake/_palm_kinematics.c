/* Positions and velocities of points at the end of serial chains of revolute (and weld) joints.
 *
 * The force-field controller needs both palms' p_WP and v_WP every 1 ms step. Through pydrake
 * that is five bound calls (set the state, two poses, two velocities) costing ~30 us a step in the
 * run, for ~1 us of arithmetic; here it is one call. The chains' geometry is not written here:
 * adonis_drake.palm_kinematics reads every joint's frames and axis from the MultibodyPlant and
 * packs them into `params`, and a test checks the results against Drake's own kinematics.
 *
 * params (float64): n_chains, then per chain: n_joints, then per joint (base to tip):
 *   q_index (-1 for a weld), v_index, X_PF (R row-major 9, p 3), axis_F (3), X_MB (R 9, p 3),
 * then the point's position in the last body, p_BQ (3).
 * x: the plant state [q; v].
 * Returns a tuple of n_chains (x, y, z) positions, then n_chains (x, y, z) velocities, world frame.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

typedef struct {
    double R[9]; /* row-major */
    double p[3];
} Pose;

/* out = a * b */
static void compose(const Pose *a, const Pose *b, Pose *out) {
    Pose r;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            r.R[3 * i + j] = a->R[3 * i] * b->R[j] + a->R[3 * i + 1] * b->R[3 + j] + a->R[3 * i + 2] * b->R[6 + j];
        }
        r.p[i] = a->R[3 * i] * b->p[0] + a->R[3 * i + 1] * b->p[1] + a->R[3 * i + 2] * b->p[2] + a->p[i];
    }
    *out = r;
}

/* The rotation by angle q about the unit axis k (Rodrigues), no translation. */
static void axis_angle(const double *k, double q, Pose *out) {
    const double c = cos(q), s = sin(q), t = 1.0 - c;
    const double x = k[0], y = k[1], z = k[2];
    double *R = out->R;
    R[0] = t * x * x + c;     R[1] = t * x * y - s * z; R[2] = t * x * z + s * y;
    R[3] = t * x * y + s * z; R[4] = t * y * y + c;     R[5] = t * y * z - s * x;
    R[6] = t * x * z - s * y; R[7] = t * y * z + s * x; R[8] = t * z * z + c;
    out->p[0] = out->p[1] = out->p[2] = 0.0;
}

static void read_pose(const double *src, Pose *out) {
    for (int i = 0; i < 9; ++i) out->R[i] = src[i];
    for (int i = 0; i < 3; ++i) out->p[i] = src[9 + i];
}

#define MAX_CHAINS 4
#define MAX_JOINTS 32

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
        if (n_joints < 0 || n_joints > MAX_JOINTS || at + (Py_ssize_t)n_joints * 29 + 3 > n_params) {
            error = "params: truncated or bad joint count";
            break;
        }
        Pose X_WB = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}};
        double origin[MAX_JOINTS][3], axis_W[MAX_JOINTS][3];
        int q_index[MAX_JOINTS], v_index[MAX_JOINTS];
        for (int j = 0; j < n_joints; ++j) {
            const double *J = P + at;
            at += 29;
            const int qi = q_index[j] = (int)J[0];
            v_index[j] = (int)J[1];
            if (qi >= n_x || v_index[j] >= n_x) { error = "x: shorter than the joints' indices"; break; }
            Pose X_PF, X_MB, X_WF;
            read_pose(J + 2, &X_PF);
            read_pose(J + 17, &X_MB);
            compose(&X_WB, &X_PF, &X_WF);
            const double *k = J + 14;
            for (int i = 0; i < 3; ++i) {
                origin[j][i] = X_WF.p[i];
                axis_W[j][i] = X_WF.R[3 * i] * k[0] + X_WF.R[3 * i + 1] * k[1] + X_WF.R[3 * i + 2] * k[2];
            }
            if (qi >= 0) {
                Pose X_FM, X_WM;
                axis_angle(k, x[qi], &X_FM);
                compose(&X_WF, &X_FM, &X_WM);
                compose(&X_WM, &X_MB, &X_WB);
            } else {
                compose(&X_WF, &X_MB, &X_WB);
            }
        }
        if (error) break;
        const double *p_BQ = P + at;
        at += 3;
        for (int i = 0; i < 3; ++i) {
            pos[c][i] = X_WB.R[3 * i] * p_BQ[0] + X_WB.R[3 * i + 1] * p_BQ[1] + X_WB.R[3 * i + 2] * p_BQ[2] + X_WB.p[i];
            vel[c][i] = 0.0;
        }
        /* v_WQ = sum over revolute joints of qdot_j (a_j x (p_WQ - o_j)). */
        for (int j = 0; j < n_joints; ++j) {
            if (q_index[j] < 0) continue;
            const double w = x[v_index[j]];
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

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_palm_kinematics",
                                    "Compiled end-point kinematics of serial revolute chains.", -1, methods};

PyMODINIT_FUNC PyInit__palm_kinematics(void) { return PyModule_Create(&module); }
