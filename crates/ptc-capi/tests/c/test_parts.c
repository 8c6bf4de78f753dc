/* Controllers from parts through the C ABI, without a scenario file: the Panda PTC of
   scenarios/panda-obstacle.toml (builtin URDF with the fingers locked, PD + g, the URDF's joint
   limits, the sphere and the arm's capsules, eq. 29 with tau = 2 s, switching at 1.9 s) and its
   ITC, and the paper's PTC of scenarios/paper-fig2.toml on the printed two-link model. Their
   torques along fixed states are printed for the Rust test to compare with the scenarios'
   controllers; bad parts must return errors. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ptc.h"
#include "panda_states.h"
#include "states.h"

#define CHECK(cond, ...)                       \
  do {                                         \
    if (!(cond)) {                             \
      fprintf(stderr, "FAILED: " __VA_ARGS__); \
      fprintf(stderr, "\n");                   \
      return 1;                                \
    }                                          \
  } while (0)

static void print_torque(const char *what, int k, const double *u, int n) {
  printf("%s %d", what, k);
  for (int i = 0; i < n; i++) printf(" %.17g", u[i]);
  printf("\n");
}

int main(void) {
  char err[1024] = {0};
  size_t len = 0;
  const char *urdf = ptc_builtin_urdf("panda", &len);
  CHECK(urdf && len > 1000, "builtin panda");
  CHECK(!ptc_builtin_urdf("nao", &len), "unknown builtin");

  /* a model without the fingers locked is refused (the second mimics the first) */
  CHECK(!ptc_model_from_urdf(urdf, len, err, sizeof err), "unlocked mimic joint");
  CHECK(strstr(err, "mimics"), "mimic message: %s", err);
  const char *fingers[2] = {"panda_finger_joint1", "panda_finger_joint2"};
  const double at[2] = {0.02, 0.02};
  const char *nope[1] = {"panda_joint99"};
  CHECK(!ptc_model_from_urdf_locked(urdf, len, nope, at, 1, NULL, err, sizeof err), "bad lock");
  CHECK(strstr(err, "panda_joint99"), "lock message: %s", err);
  const double bad_g[3] = {0.0, NAN, -9.81};
  CHECK(!ptc_model_from_urdf_locked(urdf, len, fingers, at, 2, bad_g, err, sizeof err), "NaN g");
  CHECK(strstr(err, "gravity"), "gravity message: %s", err);
  PtcModel *panda = ptc_model_from_urdf_locked(urdf, len, fingers, at, 2, NULL, err, sizeof err);
  CHECK(panda, "panda: %s", err);
  CHECK(ptc_model_dof(panda) == 7, "7 joints");

  /* the ITC: PD + g, URDF joint limits, the obstacle potential */
  const double p[7] = {-4.0, -5.0, -3.0, -2.0, -0.5, -0.5, -0.2};
  const double d[7] = {-6.0, -7.5, -4.5, -3.0, -0.25, -0.3, -0.08};
  PtcItc *itc = ptc_itc_pd(7, p, d, panda_goal, 1, err, sizeof err);
  CHECK(itc, "itc: %s", err);
  CHECK(ptc_itc_add_urdf_joint_limits(itc, panda, 0.15, 1e-3, err, sizeof err) ==
            PTC_STATUS_CODE_OK,
        "urdf limits: %s", err);
  const PtcLinkSegment segments[6] = {
      {"panda_link2", {0.0, 0.0, 0.0}, {0.0, -0.316, 0.0}, 0.07},
      {"panda_link4", {0.0, 0.0, 0.0}, {-0.0825, 0.384, 0.0}, 0.07},
      {"panda_link6", {0.0, 0.0, 0.0}, {0.088, 0.0, 0.0}, 0.06},
      {"panda_link7", {0.0, 0.0, 0.0}, {0.0, 0.0, 0.107}, 0.05},
      {"panda_hand", {0.0, -0.09, 0.03}, {0.0, 0.09, 0.03}, 0.03},
      {"panda_hand", {0.0, 0.0, 0.03}, {0.0, 0.0, 0.1034}, 0.03},
  };
  const PtcObstacle sphere = {PTC_OBSTACLE_SPHERE, {0.66, 0.0, 0.25}, {0}, 0.08, 0.15, 1e-3};
  /* bad parts leave the ITC unchanged */
  PtcObstacle bad = sphere;
  bad.influence = -1.0;
  CHECK(ptc_itc_set_obstacles(itc, panda, segments, 6, &bad, 1, err, sizeof err) ==
                PTC_STATUS_CODE_INVALID_ARGUMENT &&
            strstr(err, "obstacles[0].influence"),
        "negative influence: %s", err);
  bad = sphere;
  bad.shape = 5;
  CHECK(ptc_itc_set_obstacles(itc, panda, segments, 6, &bad, 1, err, sizeof err) ==
                PTC_STATUS_CODE_INVALID_ARGUMENT &&
            strstr(err, "obstacles[0].shape"),
        "shape: %s", err);
  PtcLinkSegment bad_seg = segments[0];
  bad_seg.link = "panda_link42";
  CHECK(ptc_itc_set_obstacles(itc, panda, &bad_seg, 1, &sphere, 1, err, sizeof err) ==
                PTC_STATUS_CODE_INVALID_ARGUMENT &&
            strstr(err, "segments[0].link"),
        "link: %s", err);
  /* an obstacle whose influence (5 m) covers the whole arm: the goal is no equilibrium */
  PtcItc *probe = ptc_itc_pd(7, p, d, panda_q0, 1, err, sizeof err);
  CHECK(probe, "probe: %s", err);
  PtcObstacle on_start = sphere;
  on_start.a[0] = 0.0;
  on_start.a[1] = 0.0;
  on_start.a[2] = 0.0;
  on_start.influence = 5.0;
  CHECK(ptc_itc_set_obstacles(probe, panda, segments, 6, &on_start, 1, err, sizeof err) ==
                PTC_STATUS_CODE_INVALID_ARGUMENT &&
            strstr(err, "goal"),
        "goal inside the influence: %s", err);
  ptc_itc_free(probe);
  CHECK(ptc_itc_set_obstacles(itc, panda, segments, 6, &sphere, 1, err, sizeof err) ==
            PTC_STATUS_CODE_OK,
        "obstacles: %s", err);
  /* a joint limited twice */
  const size_t j0 = 0;
  const double lo = -1.0, hi = 1.0, rho = 0.1, eta = 1e-3;
  CHECK(ptc_itc_add_joint_limits(itc, 1, &j0, &lo, &hi, &rho, &eta, err, sizeof err) ==
                PTC_STATUS_CODE_INVALID_ARGUMENT &&
            strstr(err, "listed once"),
        "joint limited twice: %s", err);

  /* the PTC: kappa = tau t/(tau - t) (eq. 29, a = tau = 2, b = c = 1), switch at 1.9 s */
  const double k1[3] = {2.0, 1.0, 1.0};
  PtcController *c = ptc_controller_ptc(panda, itc, k1, 1, 2.0, 0.1, NAN, 0.0, err, sizeof err);
  CHECK(c, "ptc: %s", err);
  PtcController *ci = ptc_controller_itc(panda, itc, err, sizeof err);
  CHECK(ci, "itc controller: %s", err);
  ptc_itc_free(itc); /* the controllers hold copies */
  double t, q[7], dq[7], u[7];
  for (int k = 0; k < PANDA_STATES; k++) {
    panda_state(k, &t, q, dq);
    CHECK(ptc_torque(c, t, q, dq, u) == PTC_STATUS_CODE_OK, "panda torque %d", k);
    print_torque("panda", k, u, 7);
    CHECK(ptc_torque(ci, t, q, dq, u) == PTC_STATUS_CODE_OK, "panda ITC torque %d", k);
    print_torque("panda-itc", k, u, 7);
  }
  PtcControllerStatus s;
  CHECK(ptc_status(c, &s) == PTC_STATUS_CODE_OK && s.switched && s.t_switch == 1.9, "switch");
  ptc_free(c);
  ptc_free(ci);

  /* bad maps and switching */
  PtcItc *pd7 = ptc_itc_pd(7, p, d, panda_goal, 1, err, sizeof err);
  CHECK(pd7, "pd7: %s", err);
  const double b2[3] = {2.0, 2.0, 1.0};
  CHECK(!ptc_controller_ptc(panda, pd7, b2, 1, 2.0, 0.1, NAN, 0.0, err, sizeof err), "b = 2");
  CHECK(strstr(err, "terms") && strstr(err, "K1"), "b = 2: %s", err);
  CHECK(!ptc_controller_ptc(panda, pd7, k1, 0, 2.0, 0.1, NAN, 0.0, err, sizeof err), "no term");
  CHECK(strstr(err, "terms"), "no term: %s", err);
  CHECK(!ptc_controller_ptc(panda, pd7, k1, 1, 2.0, 3.0, NAN, 0.0, err, sizeof err), "eps > tau");
  CHECK(strstr(err, "epsilon"), "epsilon: %s", err);
  ptc_itc_free(pd7);

  /* the paper's PTC from parts: the printed two-link model, eq. 36 with joint 2 limited to
     [-3 deg, 3 deg] (eq. 37), eq. 29 with a = 20, b = c = 1, tau = 20 s, switch at 19 s */
  PtcModel *arm = ptc_model_two_link_paper(9.81, err, sizeof err);
  CHECK(arm, "two-link: %s", err);
  CHECK(!ptc_model_two_link_paper(NAN, err, sizeof err) && strstr(err, "g0"), "g0: %s", err);
  const double pp[2] = {-0.1, -0.1}, dd[2] = {-1.0, -1.0}, gg[2] = {1.5707963267948966, 0.0};
  CHECK(!ptc_itc_pd(2, pp, dd, NULL, 1, err, sizeof err) && strstr(err, "goal"), "NULL goal");
  PtcItc *itc2 = ptc_itc_pd(2, pp, dd, gg, 1, err, sizeof err);
  CHECK(itc2, "itc2: %s", err);
  CHECK(ptc_itc_add_urdf_joint_limits(itc2, arm, 0.1, 1e-3, err, sizeof err) ==
                PTC_STATUS_CODE_INVALID_ARGUMENT &&
            strstr(err, "URDF"),
        "URDF limits of the two-link model: %s", err);
  CHECK(!ptc_controller_ptc(panda, itc2, k1, 1, 2.0, 0.1, NAN, 0.0, err, sizeof err), "dof");
  CHECK(strstr(err, "degrees of freedom"), "dof: %s", err);
  const size_t j2 = 1;
  const double lo2 = -0.05235987755982988, hi2 = 0.05235987755982988;
  const double rho2 = 0.008726646259971648, eta2 = 1e-9;
  CHECK(ptc_itc_add_joint_limits(itc2, 1, &j2, &hi2, &lo2, &rho2, &eta2, err, sizeof err) ==
                PTC_STATUS_CODE_INVALID_ARGUMENT &&
            strstr(err, "joint_limits[0].q_max"),
        "q_min > q_max: %s", err);
  CHECK(ptc_itc_add_joint_limits(itc2, 1, &j2, &lo2, &hi2, &rho2, &eta2, err, sizeof err) ==
            PTC_STATUS_CODE_OK,
        "limits: %s", err);
  const double fig2[3] = {20.0, 1.0, 1.0};
  PtcController *c2 = ptc_controller_ptc(arm, itc2, fig2, 1, 20.0, 1.0, NAN, 0.0, err, sizeof err);
  CHECK(c2, "fig2: %s", err);
  ptc_itc_free(itc2);
  double q2[2], dq2[2], u2[2];
  for (int k = 0; k < PTC_TEST_STATES; k++) {
    ptc_test_state(k, &t, q2, dq2);
    CHECK(ptc_torque(c2, t, q2, dq2, u2) == PTC_STATUS_CODE_OK, "fig2 torque %d", k);
    print_torque("fig2", k, u2, 2);
  }
  ptc_free(c2);
  ptc_model_free(arm);
  const PtcTwoLinkParams planar = {1.0, 1.0, 0.5, 0.5, 1.0, 1.0, 0.1, 0.1, 9.81};
  PtcModel *pl = ptc_model_two_link_planar(&planar, err, sizeof err);
  CHECK(pl && ptc_model_dof(pl) == 2, "planar: %s", err);
  ptc_model_free(pl);
  PtcTwoLinkParams bad_planar = planar;
  bad_planar.m2 = -1.0;
  CHECK(!ptc_model_two_link_planar(&bad_planar, err, sizeof err) && strstr(err, "m2"),
        "planar m2: %s", err);
  ptc_model_free(panda);
  printf("ok\n");
  return 0;
}
