/* ptc_mex: the prescribed-time controller (Shakouri & Assadian, eq. 19 with the switching of
   eq. 26p) from MATLAB and GNU Octave, over the C ABI of crates/ptc-capi.

     h = ptc_mex('create', scenario [, 'ptc' | 'itc'])   controller of a scenario (TOML file or text)
     u = ptc_mex('torque', h, t, q, dq)                  torque (n x 1, N m) at time t (s)
     s = ptc_mex('status', h)                            struct: kappa_dot, ratio, switched, t_s
         ptc_mex('reset', h, t0)                         new manoeuvre from t0 (s)
     n = ptc_mex('dof', h)                               degrees of freedom (controller or model)
     m = ptc_mex('model', scenario)                      the scenario's plant, for its dynamics
     m = ptc_mex('urdf', urdf [, lock_joints, lock_values])
                                                         a model from a URDF (file, text, or
                                                         'builtin:panda'), joints held fixed
     M = ptc_mex('mass', m, q)                           inertia matrix M(q) (n x n)
     b = ptc_mex('nle', m, q, dq)                        C(dq, q) dq + g(q) (n x 1)
         ptc_mex('free', h)                              frees a controller or a model
     k = ptc_mex('count')                                live handles

   A `scenario` or `urdf` argument that contains a newline is the text itself, otherwise it is a
   file name (relative file names inside a scenario resolve against the current folder). Handles are uint64 scalars looked up in a registry of live handles: a freed, bogus or
   wrong-kind handle is an error (ptc:badHandle), never a crash. Every error is raised with
   mexErrMsgIdAndTxt: ptc:badInput (arguments), ptc:badHandle, ptc:library (the library refused
   the input; its message names the field), ptc:nonFinite (the torque is not finite). All live
   handles are freed when the MEX file is cleared (mexAtExit). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "mex.h"
#include "ptc.h"

enum kind { KIND_CONTROLLER = 1, KIND_MODEL = 2 };

/* The most joints 'urdf' may hold fixed. */
#define PTC_MEX_MAX_LOCKS 64

struct entry {
  uint64_t id;
  int kind;
  void *ptr;
};

static struct entry *registry = NULL;
static size_t registry_len = 0, registry_cap = 0;
static uint64_t next_id = 0;

static void free_entry(struct entry *e) {
  if (e->kind == KIND_CONTROLLER) {
    ptc_free((PtcController *)e->ptr);
  } else {
    ptc_model_free((PtcModel *)e->ptr);
  }
}

static void free_all(void) {
  for (size_t i = 0; i < registry_len; i++) free_entry(&registry[i]);
  free(registry);
  registry = NULL;
  registry_len = registry_cap = 0;
}

/* Handle ids start at a value drawn from the clock, so that a handle kept across `clear ptc_mex`
   (which frees every handle) does not name a handle of the next load. */
static uint64_t new_id(void) {
  if (next_id == 0) {
    next_id = (((uint64_t)time(NULL) & 0xffffffu) << 32) | ((uint64_t)clock() & 0xfffu) << 20;
    next_id |= 1;
  }
  return next_id++;
}

static mxArray *add_entry(int kind, void *ptr) {
  if (registry_len == registry_cap) {
    size_t cap = registry_cap ? 2 * registry_cap : 16;
    struct entry *r = realloc(registry, cap * sizeof *r);
    if (!r) {
      if (kind == KIND_CONTROLLER) {
        ptc_free((PtcController *)ptr);
      } else {
        ptc_model_free((PtcModel *)ptr);
      }
      mexErrMsgIdAndTxt("ptc:outOfMemory", "ptc_mex: out of memory");
    }
    registry = r;
    registry_cap = cap;
  }
  uint64_t id = new_id();
  registry[registry_len].id = id;
  registry[registry_len].kind = kind;
  registry[registry_len].ptr = ptr;
  registry_len++;
  mxArray *h = mxCreateNumericMatrix(1, 1, mxUINT64_CLASS, mxREAL);
  *(uint64_t *)mxGetData(h) = id;
  return h;
}

static const char *kind_name(int kind) {
  return kind == KIND_CONTROLLER ? "controller" : kind == KIND_MODEL ? "model" : "controller or model";
}

/* The entry of handle argument `a` of `cmd`; `kind` 0 accepts either kind. */
static struct entry *lookup(const mxArray *a, int kind, const char *cmd) {
  if (!mxIsUint64(a) || mxIsComplex(a) || mxGetNumberOfElements(a) != 1) {
    mexErrMsgIdAndTxt("ptc:badHandle",
                      "ptc_mex('%s'): the handle must be a uint64 scalar returned by ptc_mex", cmd);
  }
  uint64_t id = *(const uint64_t *)mxGetData(a);
  for (size_t i = 0; i < registry_len; i++) {
    if (registry[i].id == id) {
      if (kind && registry[i].kind != kind) {
        mexErrMsgIdAndTxt("ptc:badHandle", "ptc_mex('%s'): the handle is a %s, not a %s", cmd,
                          kind_name(registry[i].kind), kind_name(kind));
      }
      return &registry[i];
    }
  }
  mexErrMsgIdAndTxt("ptc:badHandle",
                    "ptc_mex('%s'): no live %s has this handle (freed, or never created)", cmd,
                    kind_name(kind));
  return NULL;
}

static char *string_arg(const mxArray *a, const char *cmd, const char *what) {
  if (!mxIsChar(a)) {
    mexErrMsgIdAndTxt("ptc:badInput", "ptc_mex('%s'): %s must be a character vector", cmd, what);
  }
  char *s = mxArrayToString(a);
  if (!s) mexErrMsgIdAndTxt("ptc:badInput", "ptc_mex('%s'): cannot read %s", cmd, what);
  return s;
}

/* The text of a scenario or URDF argument: the argument itself if it has a newline, else the
   contents of the file it names. Returns memory from mxMalloc (freed by mxFree, or by the
   interpreter after an error). */
static char *text_arg(const mxArray *a, const char *cmd, const char *what, size_t *len) {
  char *s = string_arg(a, cmd, what);
  if (strchr(s, '\n')) {
    *len = strlen(s);
    return s;
  }
  FILE *f = fopen(s, "rb");
  if (!f) {
    mexErrMsgIdAndTxt("ptc:badInput", "ptc_mex('%s'): cannot open the %s file '%s'", cmd, what,
                      s);
  }
  char *buf = NULL;
  long n = -1;
  if (fseek(f, 0, SEEK_END) == 0) n = ftell(f);
  if (n >= 0 && fseek(f, 0, SEEK_SET) == 0) {
    buf = mxMalloc((size_t)n + 1);
    if (fread(buf, 1, (size_t)n, f) != (size_t)n) n = -1;
  }
  fclose(f);
  if (n < 0) {
    mexErrMsgIdAndTxt("ptc:badInput", "ptc_mex('%s'): cannot read the %s file '%s'", cmd, what, s);
  }
  buf[n] = 0;
  mxFree(s);
  *len = (size_t)n;
  return buf;
}

static double scalar_arg(const mxArray *a, const char *cmd, const char *what) {
  if (!mxIsDouble(a) || mxIsComplex(a) || mxIsSparse(a) || mxGetNumberOfElements(a) != 1) {
    mexErrMsgIdAndTxt("ptc:badInput", "ptc_mex('%s'): %s must be a real double scalar", cmd,
                      what);
  }
  return mxGetScalar(a);
}

static const double *vector_arg(const mxArray *a, size_t n, const char *cmd, const char *what) {
  if (!mxIsDouble(a) || mxIsComplex(a) || mxIsSparse(a) || mxGetNumberOfElements(a) != n ||
      (mxGetM(a) != 1 && mxGetN(a) != 1)) {
    mexErrMsgIdAndTxt("ptc:badInput",
                      "ptc_mex('%s'): %s must be a real double vector of %zu elements (the "
                      "degrees of freedom)",
                      cmd, what, n);
  }
  return mxGetPr(a);
}

static void nargs(int nrhs, int lo, int hi, const char *cmd, const char *usage) {
  if (nrhs < lo || nrhs > hi) {
    mexErrMsgIdAndTxt("ptc:badInput", "ptc_mex('%s'): wrong number of arguments; usage: %s", cmd,
                      usage);
  }
}

static void raise_status(PtcStatusCode code, const char *msg, const char *cmd) {
  const char *id = code == PTC_STATUS_CODE_NON_FINITE ? "ptc:nonFinite"
                   : code == PTC_STATUS_CODE_INVALID_ARGUMENT ? "ptc:badInput"
                                                               : "ptc:library";
  mexErrMsgIdAndTxt(id, "ptc_mex('%s'): %s", cmd, msg[0] ? msg : "failed");
}

static void controller_check(PtcController *c, PtcStatusCode code, const char *cmd) {
  if (code != PTC_STATUS_CODE_OK) {
    char msg[512];
    ptc_last_error(c, msg, sizeof msg);
    raise_status(code, msg, cmd);
  }
}

static void model_check(PtcModel *m, PtcStatusCode code, const char *cmd) {
  if (code != PTC_STATUS_CODE_OK) {
    char msg[512];
    ptc_model_last_error(m, msg, sizeof msg);
    raise_status(code, msg, cmd);
  }
}

void mexFunction(int nlhs, mxArray *plhs[], int nrhs, const mxArray *prhs[]) {
  static int registered = 0;
  if (!registered) {
    mexAtExit(free_all);
    registered = 1;
  }
  (void)nlhs;
  if (nrhs < 1 || !mxIsChar(prhs[0])) {
    mexErrMsgIdAndTxt("ptc:badInput",
                      "ptc_mex: the first argument must be a command: 'create', 'torque', "
                      "'status', 'reset', 'dof', 'model', 'urdf', 'mass', 'nle', 'free', 'count'");
  }
  char cmd[16] = {0};
  if (mxGetString(prhs[0], cmd, sizeof cmd) != 0) cmd[0] = 0;
  char err[1024] = {0};

  if (!strcmp(cmd, "create")) {
    nargs(nrhs, 2, 3, cmd, "h = ptc_mex('create', scenario [, 'ptc' | 'itc'])");
    int law = PTC_LAW_PTC;
    if (nrhs == 3) {
      char *l = string_arg(prhs[2], cmd, "the law");
      if (!strcmp(l, "itc")) {
        law = PTC_LAW_ITC;
      } else if (strcmp(l, "ptc")) {
        mexErrMsgIdAndTxt("ptc:badInput", "ptc_mex('create'): the law must be 'ptc' or 'itc', not '%s'",
                          l);
      }
      mxFree(l);
    }
    size_t len;
    char *text = text_arg(prhs[1], cmd, "scenario", &len);
    PtcController *c = ptc_controller_from_toml(text, len, law, err, sizeof err);
    mxFree(text);
    if (!c) mexErrMsgIdAndTxt("ptc:library", "ptc_mex('create'): %s", err);
    plhs[0] = add_entry(KIND_CONTROLLER, c);
  } else if (!strcmp(cmd, "model")) {
    nargs(nrhs, 2, 2, cmd, "m = ptc_mex('model', scenario)");
    size_t len;
    char *text = text_arg(prhs[1], cmd, "scenario", &len);
    PtcModel *m = ptc_model_from_toml(text, len, err, sizeof err);
    mxFree(text);
    if (!m) mexErrMsgIdAndTxt("ptc:library", "ptc_mex('model'): %s", err);
    plhs[0] = add_entry(KIND_MODEL, m);
  } else if (!strcmp(cmd, "urdf")) {
    const char *usage = "m = ptc_mex('urdf', urdf [, lock_joints, lock_values])";
    if (nrhs != 2 && nrhs != 4) nargs(nrhs, 2, 2, cmd, usage);
    /* the joints held fixed: a cell array of names and a vector of values */
    size_t n_locks = 0;
    const double *values = NULL;
    char *names[PTC_MEX_MAX_LOCKS];
    if (nrhs == 4) {
      n_locks = mxGetNumberOfElements(prhs[2]);
      if (!mxIsCell(prhs[2]) || n_locks > PTC_MEX_MAX_LOCKS) {
        mexErrMsgIdAndTxt("ptc:badInput",
                          "ptc_mex('urdf'): lock_joints must be a cell array of at most %d joint "
                          "names",
                          PTC_MEX_MAX_LOCKS);
      }
      values = vector_arg(prhs[3], n_locks, cmd, "lock_values");
      for (size_t k = 0; k < n_locks; k++) {
        const mxArray *c = mxGetCell(prhs[2], k);
        if (!c || !mxIsChar(c)) {
          mexErrMsgIdAndTxt("ptc:badInput", "ptc_mex('urdf'): lock_joints{%zu} must be a name",
                            k + 1);
        }
        names[k] = mxArrayToString(c);
      }
    }
    size_t len;
    const char *text;
    char *owned = NULL;
    char *arg = string_arg(prhs[1], cmd, "URDF");
    if (!strncmp(arg, "builtin:", 8)) {
      text = ptc_builtin_urdf(arg + 8, &len);
      if (!text) {
        mexErrMsgIdAndTxt("ptc:badInput",
                          "ptc_mex('urdf'): no built-in URDF '%s' (builtin:panda, "
                          "builtin:double-pendulum)",
                          arg);
      }
    } else {
      owned = text_arg(prhs[1], cmd, "URDF", &len);
      text = owned;
    }
    mxFree(arg);
    PtcModel *m = ptc_model_from_urdf_locked(text, len, (const char *const *)names, values,
                                             n_locks, NULL, err, sizeof err);
    if (owned) mxFree(owned);
    for (size_t k = 0; k < n_locks; k++) mxFree(names[k]);
    if (!m) mexErrMsgIdAndTxt("ptc:library", "ptc_mex('urdf'): %s", err);
    plhs[0] = add_entry(KIND_MODEL, m);
  } else if (!strcmp(cmd, "torque")) {
    nargs(nrhs, 5, 5, cmd, "u = ptc_mex('torque', h, t, q, dq)");
    PtcController *c = lookup(prhs[1], KIND_CONTROLLER, cmd)->ptr;
    size_t n = ptc_controller_dof(c);
    double t = scalar_arg(prhs[2], cmd, "t");
    const double *q = vector_arg(prhs[3], n, cmd, "q");
    const double *dq = vector_arg(prhs[4], n, cmd, "dq");
    plhs[0] = mxCreateDoubleMatrix(n, 1, mxREAL);
    controller_check(c, ptc_torque(c, t, q, dq, mxGetPr(plhs[0])), cmd);
  } else if (!strcmp(cmd, "status")) {
    nargs(nrhs, 2, 2, cmd, "s = ptc_mex('status', h)");
    PtcController *c = lookup(prhs[1], KIND_CONTROLLER, cmd)->ptr;
    PtcControllerStatus s;
    controller_check(c, ptc_status(c, &s), cmd);
    const char *fields[] = {"kappa_dot", "ratio", "switched", "t_s"};
    plhs[0] = mxCreateStructMatrix(1, 1, 4, fields);
    mxSetField(plhs[0], 0, "kappa_dot", mxCreateDoubleScalar(s.kappa_dot));
    mxSetField(plhs[0], 0, "ratio", mxCreateDoubleScalar(s.kddot_over_kdot));
    mxSetField(plhs[0], 0, "switched", mxCreateLogicalScalar(s.switched != 0));
    mxSetField(plhs[0], 0, "t_s", mxCreateDoubleScalar(s.t_switch));
  } else if (!strcmp(cmd, "reset")) {
    nargs(nrhs, 3, 3, cmd, "ptc_mex('reset', h, t0)");
    PtcController *c = lookup(prhs[1], KIND_CONTROLLER, cmd)->ptr;
    controller_check(c, ptc_reset(c, scalar_arg(prhs[2], cmd, "t0")), cmd);
  } else if (!strcmp(cmd, "dof")) {
    nargs(nrhs, 2, 2, cmd, "n = ptc_mex('dof', h)");
    struct entry *e = lookup(prhs[1], 0, cmd);
    size_t n = e->kind == KIND_CONTROLLER ? ptc_controller_dof(e->ptr) : ptc_model_dof(e->ptr);
    plhs[0] = mxCreateDoubleScalar((double)n);
  } else if (!strcmp(cmd, "mass")) {
    nargs(nrhs, 3, 3, cmd, "M = ptc_mex('mass', m, q)");
    PtcModel *m = lookup(prhs[1], KIND_MODEL, cmd)->ptr;
    size_t n = ptc_model_dof(m);
    const double *q = vector_arg(prhs[2], n, cmd, "q");
    plhs[0] = mxCreateDoubleMatrix(n, n, mxREAL);
    double *out = mxGetPr(plhs[0]);
    model_check(m, ptc_model_mass_matrix(m, q, out), cmd);
    /* row-major (the C ABI) to column-major (MATLAB), in place */
    for (size_t i = 0; i < n; i++) {
      for (size_t j = i + 1; j < n; j++) {
        double x = out[i * n + j];
        out[i * n + j] = out[j * n + i];
        out[j * n + i] = x;
      }
    }
  } else if (!strcmp(cmd, "nle")) {
    nargs(nrhs, 4, 4, cmd, "b = ptc_mex('nle', m, q, dq)");
    PtcModel *m = lookup(prhs[1], KIND_MODEL, cmd)->ptr;
    size_t n = ptc_model_dof(m);
    const double *q = vector_arg(prhs[2], n, cmd, "q");
    const double *dq = vector_arg(prhs[3], n, cmd, "dq");
    plhs[0] = mxCreateDoubleMatrix(n, 1, mxREAL);
    model_check(m, ptc_model_nonlinear_effects(m, q, dq, mxGetPr(plhs[0])), cmd);
  } else if (!strcmp(cmd, "free")) {
    nargs(nrhs, 2, 2, cmd, "ptc_mex('free', h)");
    struct entry *e = lookup(prhs[1], 0, cmd);
    free_entry(e);
    *e = registry[--registry_len];
  } else if (!strcmp(cmd, "count")) {
    nargs(nrhs, 1, 1, cmd, "k = ptc_mex('count')");
    plhs[0] = mxCreateDoubleScalar((double)registry_len);
  } else {
    mexErrMsgIdAndTxt("ptc:badInput",
                      "ptc_mex: unknown command '%s': one of 'create', 'torque', 'status', "
                      "'reset', 'dof', 'model', 'urdf', 'mass', 'nle', 'free', 'count'",
                      cmd);
  }
}
