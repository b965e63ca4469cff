/* The force field's per-step arithmetic: one hand's force and EP from its basis fields.
 *
 * The same law as adonis_drake.force_field.basis_force / desired_speed / combine_bases (the
 * readable reference, documented there), evaluated in the same floating-point order; a property
 * test checks the two agree at random inputs. In the run it replaces ~10 us a step of Python.
 *
 * params (float64): c, k_final, T, floor (bell_floor times the bell's peak), winner_take_all (0/1),
 * n, then the n-point bell table.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

typedef struct {
    double c, k_final, T, floor;
    int winner_take_all;
    int n;
    const double *table;
} Field;

static double desired_speed(const Field *F, double d, double D) {
    const double linear = F->k_final * d;
    if (D <= 1e-9) return linear;
    const double rho = d / D;
    double shape;
    if (rho >= 1.0) {
        shape = F->table[F->n - 1];
    } else {
        const double x = rho * (F->n - 1);
        const int i = (int)x;
        shape = F->table[i] + (F->table[i + 1] - F->table[i]) * (x - i);
    }
    if (F->floor > shape) shape = F->floor;
    const double bell = D / F->T * shape;
    return bell < linear ? bell : linear;
}

/* F = c (v_des(p - ep) - v) for one basis. */
static void basis_force(const Field *F, const double *p, const double *v, const double *ep, double D, double *f) {
    const double ex = p[0] - ep[0], ey = p[1] - ep[1], ez = p[2] - ep[2];
    const double d = sqrt(ex * ex + ey * ey + ez * ez);
    double vx = 0.0, vy = 0.0, vz = 0.0;
    if (d > 1e-12) {
        const double s = -desired_speed(F, d, D) / d;
        vx = s * ex;
        vy = s * ey;
        vz = s * ez;
    }
    f[0] = F->c * (vx - v[0]);
    f[1] = F->c * (vy - v[1]);
    f[2] = F->c * (vz - v[2]);
}

static int read3(PyObject *seq, double *out) {
    PyObject *fast = PySequence_Fast(seq, "expected a sequence of three numbers");
    if (!fast) return -1;
    if (PySequence_Fast_GET_SIZE(fast) != 3) {
        Py_DECREF(fast);
        PyErr_SetString(PyExc_ValueError, "expected three numbers");
        return -1;
    }
    PyObject **items = PySequence_Fast_ITEMS(fast);
    for (int i = 0; i < 3; ++i) {
        out[i] = PyFloat_AsDouble(items[i]);
        if (out[i] == -1.0 && PyErr_Occurred()) {
            Py_DECREF(fast);
            return -1;
        }
    }
    Py_DECREF(fast);
    return 0;
}

/* hand_force(params, p, v, cur, D_cur, prev, D_prev, w) -> (fx, fy, fz, ep_x, ep_y, ep_z).
 * With w >= 1 (prev ignored) only the current basis acts; below, the two combine with weights
 * (1 - w, w): their vector sum, or the larger weight's alone. */
static PyObject *hand_force(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 8) {
        PyErr_SetString(PyExc_TypeError, "hand_force(params, p, v, cur, D_cur, prev, D_prev, w) takes 8 arguments");
        return NULL;
    }
    Py_buffer pb;
    if (PyObject_GetBuffer(args[0], &pb, PyBUF_C_CONTIGUOUS) < 0) return NULL;
    const double *P = (const double *)pb.buf;
    const Py_ssize_t n_params = pb.len / (Py_ssize_t)sizeof(double);
    Field F;
    if (n_params < 7 || (Py_ssize_t)P[5] < 2 || 6 + (Py_ssize_t)P[5] != n_params) {
        PyBuffer_Release(&pb);
        PyErr_SetString(PyExc_ValueError, "params: expected c, k_final, T, floor, winner_take_all, n and n table values");
        return NULL;
    }
    F.c = P[0];
    F.k_final = P[1];
    F.T = P[2];
    F.floor = P[3];
    F.winner_take_all = P[4] != 0.0;
    F.n = (int)P[5];
    F.table = P + 6;
    double p[3], v[3], cur[3], prev[3] = {0.0, 0.0, 0.0};
    const double D_cur = PyFloat_AsDouble(args[4]);
    const double D_prev = PyFloat_AsDouble(args[6]);
    const double w = PyFloat_AsDouble(args[7]);
    if (read3(args[1], p) < 0 || read3(args[2], v) < 0 || read3(args[3], cur) < 0 || PyErr_Occurred() ||
        (w < 1.0 && read3(args[5], prev) < 0)) {
        PyBuffer_Release(&pb);
        return NULL;
    }
    double f[3], ep[3];
    if (w >= 1.0) {
        basis_force(&F, p, v, cur, D_cur, f);
        for (int i = 0; i < 3; ++i) ep[i] = cur[i];
    } else {
        double fc[3], fp[3];
        basis_force(&F, p, v, cur, D_cur, fc);
        basis_force(&F, p, v, prev, D_prev, fp);
        if (!F.winner_take_all) {
            const double u = 1.0 - w;
            for (int i = 0; i < 3; ++i) {
                f[i] = u * fp[i] + w * fc[i];
                ep[i] = u * prev[i] + w * cur[i];
            }
        } else {
            const int current = w >= 0.5;
            for (int i = 0; i < 3; ++i) {
                f[i] = current ? fc[i] : fp[i];
                ep[i] = current ? cur[i] : prev[i];
            }
        }
    }
    PyBuffer_Release(&pb);
    return Py_BuildValue("(dddddd)", f[0], f[1], f[2], ep[0], ep[1], ep[2]);
}

static PyMethodDef methods[] = {
    {"hand_force", (PyCFunction)(void (*)(void))hand_force, METH_FASTCALL,
     "hand_force(params, p, v, cur, D_cur, prev, D_prev, w) -> (force, EP) of one hand, world frame "
     "(see adonis_drake.force_field)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_field_force", "The force field's per-step arithmetic.", -1, methods,
    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__field_force(void) { return PyModule_Create(&module); }
