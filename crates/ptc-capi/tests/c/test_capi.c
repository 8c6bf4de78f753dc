/* The C ABI from C: torques of the paper's PTC along fixed states (printed for the Rust test to
   compare), status, reset, the model's dynamics, and bad input returning errors. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ptc.h"
#include "states.h"

static char *read_file(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *buf = malloc((size_t)n + 1);
  if (fread(buf, 1, (size_t)n, f) != (size_t)n) return NULL;
  fclose(f);
  buf[n] = 0;
  *len = (size_t)n;
  return buf;
}

#define CHECK(cond, ...)                       \
  do {                                         \
    if (!(cond)) {                             \
      fprintf(stderr, "FAILED: " __VA_ARGS__); \
      fprintf(stderr, "\n");                   \
      return 1;                                \
    }                                          \
  } while (0)

int main(int argc, char **argv) {
  CHECK(argc == 2, "usage: test_capi SCENARIO.toml");
  size_t len = 0;
  char *toml = read_file(argv[1], &len);
  CHECK(toml, "cannot read %s", argv[1]);
  char err[1024] = {0};
  PtcController *c = ptc_controller_from_toml(toml, len, PTC_LAW_PTC, err, sizeof err);
  CHECK(c, "from_toml: %s", err);
  CHECK(ptc_controller_dof(c) == 2, "dof");
  double t, q[2], dq[2], u[2];
  for (int k = 0; k < PTC_TEST_STATES; k++) {
    ptc_test_state(k, &t, q, dq);
    CHECK(ptc_torque(c, t, q, dq, u) == PTC_STATUS_CODE_OK, "torque at k = %d", k);
    printf("torque %d %.17g %.17g\n", k, u[0], u[1]);
  }
  PtcControllerStatus s;
  CHECK(ptc_status(c, &s) == PTC_STATUS_CODE_OK, "status");
  printf("status %.17g %.17g %d %.17g\n", s.kappa_dot, s.kddot_over_kdot, s.switched, s.t_switch);
  CHECK(s.switched == 1 && s.t_switch == 19.0, "switched at 19 s");
  CHECK(ptc_reset(c, 100.0) == PTC_STATUS_CODE_OK, "reset");
  ptc_test_state(0, &t, q, dq);
  CHECK(ptc_torque(c, 100.0, q, dq, u) == PTC_STATUS_CODE_OK, "torque after reset");
  CHECK(ptc_status(c, &s) == PTC_STATUS_CODE_OK && s.switched == 0 && isnan(s.t_switch),
        "reset clears the switch");
  printf("reset %.17g %.17g\n", u[0], u[1]);

  /* bad input */
  double nan_q[2] = {NAN, 0.0};
  CHECK(ptc_torque(c, 1.0, nan_q, dq, u) == PTC_STATUS_CODE_INVALID_ARGUMENT, "NaN q");
  char msg[256];
  CHECK(ptc_last_error(c, msg, sizeof msg) > 0 && strstr(msg, "finite"), "message: %s", msg);
  CHECK(ptc_torque(c, 1.0, NULL, dq, u) == PTC_STATUS_CODE_NULL_POINTER, "NULL q");
  CHECK(ptc_torque(NULL, 1.0, q, dq, u) == PTC_STATUS_CODE_NULL_POINTER, "NULL handle");
  CHECK(ptc_reset(c, INFINITY) == PTC_STATUS_CODE_INVALID_ARGUMENT, "infinite t0");
  const char *bad = "name = \"x\"\n[plant]\nmodel = \"two-link-paper\"\n";
  CHECK(!ptc_controller_from_toml(bad, strlen(bad), PTC_LAW_PTC, err, sizeof err), "incomplete");
  CHECK(strstr(err, "missing field"), "incomplete scenario: %s", err);
  char *eps = strstr(toml, "epsilon = 1.0");
  CHECK(eps, "the scenario has epsilon = 1.0");
  memcpy(eps, "epsilon = 9e9", 13);
  CHECK(!ptc_controller_from_toml(toml, len, PTC_LAW_PTC, err, sizeof err), "epsilon > tau");
  CHECK(strstr(err, "ptc.switching.epsilon"), "names the field: %s", err);
  memcpy(eps, "epsilon = 1.0", 13);
  CHECK(!ptc_controller_from_toml(toml, len, 7, err, sizeof err) && strstr(err, "law"), "law");
  CHECK(!ptc_controller_from_toml(NULL, 3, PTC_LAW_PTC, err, sizeof err), "NULL text");
  ptc_free(c);
  ptc_free(NULL);

  /* dynamics */
  PtcModel *m = ptc_model_from_toml(toml, len, err, sizeof err);
  CHECK(m, "model: %s", err);
  double mm[4], nle[2];
  ptc_test_state(3, &t, q, dq);
  CHECK(ptc_model_mass_matrix(m, q, mm) == PTC_STATUS_CODE_OK, "M");
  CHECK(ptc_model_nonlinear_effects(m, q, dq, nle) == PTC_STATUS_CODE_OK, "nle");
  printf("model %.17g %.17g %.17g %.17g %.17g %.17g\n", mm[0], mm[1], mm[2], mm[3], nle[0], nle[1]);
  CHECK(ptc_model_mass_matrix(m, nan_q, mm) == PTC_STATUS_CODE_INVALID_ARGUMENT, "NaN q in M");
  /* from parts: PD + g on the model, tau = 20 s, epsilon = 1 s */
  double p[2] = {-0.1, -0.1}, d[2] = {-1.0, -1.0}, goal[2] = {1.5707963267948966, 0.0};
  PtcController *pd = ptc_controller_pd(m, p, d, goal, 1, 20.0, 1.0, 0.0, err, sizeof err);
  CHECK(pd, "pd: %s", err);
  for (int k = 0; k < PTC_TEST_STATES; k += 7) {
    ptc_test_state(k, &t, q, dq);
    CHECK(ptc_torque(pd, t, q, dq, u) == PTC_STATUS_CODE_OK, "pd torque");
    printf("pd %d %.17g %.17g\n", k, u[0], u[1]);
  }
  double bad_p[2] = {-0.1, 0.1};
  CHECK(!ptc_controller_pd(m, bad_p, d, goal, 1, 20.0, 1.0, 0.0, err, sizeof err), "P > 0");
  CHECK(strstr(err, "negative definite"), "P message: %s", err);
  ptc_free(pd);
  ptc_model_free(m);
  free(toml);
  printf("ok\n");
  return 0;
}
