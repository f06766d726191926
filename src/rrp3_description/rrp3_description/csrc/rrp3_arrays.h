/* The array entry points of the generated kernels (rrp3_description.ckernels).
 *
 * Included by every generated kernel module (not by the runtime's
 * rrp3_kernels.c), which calls import_array() in its init function. For one
 * state given as numpy float64 arrays of the kernel's group sizes, a_<name>
 * runs the kernel's body on the arrays' memory and writes its outputs straight
 * into a new float64 array of the kernel's shape: what Robot.inverse_dynamics
 * and the other one-state methods call, with no list or tuple between (the same
 * body as k_<name>, so the same floats bit for bit). */
#ifndef RRP3_ARRAYS_H
#define RRP3_ARRAYS_H

#include "rrp3_kernels.h"

#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

/* a_<name>(*groups): a new array of the kernel's shape; None (no exception) if
 * any argument is not a 1-D, C-contiguous, aligned, native-order float64
 * array of its group's size, so that the caller takes its general path (the
 * conversions, the checks, the error messages). */
static inline PyObject *rrp3_call_array(const rrp3_kernel *k, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != k->n_groups) {
        PyErr_Format(PyExc_TypeError, "%s() takes %d arguments", k->name, k->n_groups);
        return NULL;
    }
    const double *in[RRP3_MAX_GROUPS];
    for (int g = 0; g < k->n_groups; g++) {
        PyObject *a = args[g];
        if (!PyArray_Check(a)) Py_RETURN_NONE;
        PyArrayObject *arr = (PyArrayObject *)a;
        if (PyArray_NDIM(arr) != 1 || PyArray_DIM(arr, 0) != k->sizes[g] || PyArray_TYPE(arr) != NPY_DOUBLE
            || !PyArray_ISCARRAY_RO(arr))
            Py_RETURN_NONE;
        in[g] = (const double *)PyArray_DATA(arr);
    }
    npy_intp dims[NPY_MAXDIMS];
    for (int d = 0; d < k->ndim; d++) dims[d] = (npy_intp)k->shape[d];
    PyObject *out = PyArray_SimpleNew(k->ndim, dims, NPY_DOUBLE);
    if (out == NULL) return NULL;
    if (k->body(in, (double *)PyArray_DATA((PyArrayObject *)out)) < 0) {
        Py_DECREF(out);
        return NULL;
    }
    return out;
}

#endif
