/* The C runtime of the generated kernels (rrp3_description.ckernels).
 *
 * Every generated kernel module (one per model, made by ckernels.compile_module
 * from the traced graph of the model's kernels) includes this header and is
 * linked with rrp3_kernels.c. Only hand-written code lives here and in
 * rrp3_kernels.c; the per-model code is generated at build time and never
 * committed.
 *
 * Exactness: the kernels must give the generated Python's floats bit for bit,
 * so they are compiled with -ffp-contract=off (no FMA) and sign/relu are the
 * Python's (rrp3_description.batch._sign, _relu). */
#ifndef RRP3_KERNELS_H
#define RRP3_KERNELS_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

#if defined(__GNUC__)
#define RRP3_HIDDEN __attribute__((visibility("hidden")))
#else
#define RRP3_HIDDEN
#endif

/* sign(x): -1, 0 or 1 (0 for NaN), as batch._sign. */
static inline double sign(double x) { return (double)((x > 0.0) - (x < 0.0)); }
/* relu(x): x if x > 0, else 0 (NaN -> 0), as batch._relu. */
static inline double relu(double x) { return x > 0.0 ? x : 0.0; }

/* Reads the n floats of sequence arg into out; ValueError naming the group
 * (name) if its length is not n. 0 on success, -1 with an exception set.
 * Inline (here, not in rrp3_kernels.c) so that each kernel reads its groups
 * of known size without a call, as when it was one translation unit. */
static inline int rrp3_read_group(PyObject *arg, double *out, Py_ssize_t n, const char *name)
{
    PyObject *seq = PySequence_Fast(arg, name);
    if (seq == NULL) return -1;
    if (PySequence_Fast_GET_SIZE(seq) != n) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd components, got %zd", name, n,
                     PySequence_Fast_GET_SIZE(seq));
        Py_DECREF(seq);
        return -1;
    }
    PyObject **items = PySequence_Fast_ITEMS(seq);
    for (Py_ssize_t i = 0; i < n; i++) {
        out[i] = PyFloat_AsDouble(items[i]);
        if (out[i] == -1.0 && PyErr_Occurred()) { Py_DECREF(seq); return -1; }
    }
    Py_DECREF(seq);
    return 0;
}

/* A new tuple of the n floats v (NULL with an exception set on failure). */
static inline PyObject *rrp3_tuple_of(const double *v, Py_ssize_t n)
{
    PyObject *t = PyTuple_New(n);
    if (t == NULL) return NULL;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *x = PyFloat_FromDouble(v[i]);
        if (x == NULL) { Py_DECREF(t); return NULL; }
        PyTuple_SET_ITEM(t, i, x);
    }
    return t;
}

/* A generated kernel (ckernels.c_module_source; tracer.emit_c): its name, its
 * input groups (count, sizes, names), its outputs (count; the array's ndim and
 * shape) and its body, which reads the groups in[0..] and writes the outputs
 * to out, returning 0, or -1 with a ValueError set (a guard: a non-positive
 * pivot). */
typedef struct {
    const char *name;
    int n_groups;
    const Py_ssize_t *sizes;
    const char *const *group_names;
    Py_ssize_t n_out;
    int ndim;
    const Py_ssize_t *shape;
    int (*body)(const double *const *in, double *out);
} rrp3_kernel;

/* At most this many input groups per kernel (q, qd, tau, h, wall, f: 6). */
#define RRP3_MAX_GROUPS 8
/* Inputs and outputs up to this many doubles live on the stack. */
#define RRP3_STACK 1024

/* k_<name>(*groups): each group a sequence of floats of its size; a tuple of
 * the outputs. The kernels' API on lists (Robot.kernel). */
static inline PyObject *rrp3_call_tuple(const rrp3_kernel *k, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != k->n_groups) {
        PyErr_Format(PyExc_TypeError, "%s() takes %d arguments", k->name, k->n_groups);
        return NULL;
    }
    Py_ssize_t n_in = 0;
    for (int g = 0; g < k->n_groups; g++) n_in += k->sizes[g];
    double local[RRP3_STACK];
    double *buf = n_in + k->n_out <= RRP3_STACK ? local
                  : PyMem_Malloc(sizeof(double) * (size_t)(n_in + k->n_out));
    if (buf == NULL) return PyErr_NoMemory();
    const double *in[RRP3_MAX_GROUPS];
    PyObject *result = NULL;
    Py_ssize_t at = 0;
    for (int g = 0; g < k->n_groups; g++) {
        if (rrp3_read_group(args[g], buf + at, k->sizes[g], k->group_names[g]) < 0) goto done;
        in[g] = buf + at;
        at += k->sizes[g];
    }
    if (k->body(in, buf + n_in) == 0) result = rrp3_tuple_of(buf + n_in, k->n_out);
done:
    if (buf != local) PyMem_Free(buf);
    return result;
}

/* tape(code, consts, messages, *groups): the interpreter of a traced kernel
 * of any model (ckernels.tape_kernel; the program is tracer.tape_program). A
 * METH_FASTCALL function. */
RRP3_HIDDEN PyObject *rrp3_tape(PyObject *self, PyObject *const *args, Py_ssize_t nargs);

#endif
