// The C++ wrapper (ptc.hpp): the same torques as the C program, RAII and exceptions.
#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "panda_states.h"
#include "ptc.hpp"
#include "states.h"

int main(int argc, char **argv) {
  if (argc != 2) return 2;
  std::ifstream f(argv[1]);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string toml = ss.str();
  auto c = ptc::Controller::from_toml(toml);
  std::array<double, 2> q{}, dq{}, u{};
  for (int k = 0; k < PTC_TEST_STATES; k++) {
    double t;
    ptc_test_state(k, &t, q.data(), dq.data());
    if (c.torque(t, q, dq, u) != PTC_STATUS_CODE_OK) return 1;
    std::printf("torque %d %.17g %.17g\n", k, u[0], u[1]);
  }
  std::array<double, 3> wrong{};
  if (c.torque(0.0, wrong, dq, u) != PTC_STATUS_CODE_INVALID_ARGUMENT) return 1;
  try {
    ptc::Controller::from_toml("name = 1");
    return 1;
  } catch (const ptc::Error &e) {
    std::printf("error %s\n", e.what());
  }
  auto m = ptc::Model::from_toml(toml);
  std::array<double, 4> mm{};
  if (m.mass_matrix(q, mm) != PTC_STATUS_CODE_OK) return 1;
  // the Panda PTC of panda-obstacle from parts
  const std::array<const char *, 2> fingers{"panda_finger_joint1", "panda_finger_joint2"};
  const std::array<double, 2> held{0.02, 0.02};
  auto panda = ptc::Model::from_urdf(ptc::Model::builtin_urdf("panda"), fingers, held);
  const std::array<double, 7> p{-4.0, -5.0, -3.0, -2.0, -0.5, -0.5, -0.2};
  const std::array<double, 7> d{-6.0, -7.5, -4.5, -3.0, -0.25, -0.3, -0.08};
  const std::array<PtcLinkSegment, 6> segments{{
      {"panda_link2", {0.0, 0.0, 0.0}, {0.0, -0.316, 0.0}, 0.07},
      {"panda_link4", {0.0, 0.0, 0.0}, {-0.0825, 0.384, 0.0}, 0.07},
      {"panda_link6", {0.0, 0.0, 0.0}, {0.088, 0.0, 0.0}, 0.06},
      {"panda_link7", {0.0, 0.0, 0.0}, {0.0, 0.0, 0.107}, 0.05},
      {"panda_hand", {0.0, -0.09, 0.03}, {0.0, 0.09, 0.03}, 0.03},
      {"panda_hand", {0.0, 0.0, 0.03}, {0.0, 0.0, 0.1034}, 0.03},
  }};
  const std::array<PtcObstacle, 1> sphere{
      {{PTC_OBSTACLE_SPHERE, {0.66, 0.0, 0.25}, {0.0, 0.0, 0.0}, 0.08, 0.15, 1e-3}}};
  auto itc = ptc::Itc::pd(p, d, panda_goal, true);
  itc.urdf_joint_limits(panda, 0.15, 1e-3).obstacles(panda, segments, sphere);
  const std::array<double, 3> k1{2.0, 1.0, 1.0};
  auto pc = ptc::Controller::ptc(panda, itc, k1, 2.0, 0.1);
  std::array<double, 7> q7{}, dq7{}, u7{};
  for (int k = 0; k < PANDA_STATES; k++) {
    double t;
    panda_state(k, &t, q7.data(), dq7.data());
    if (pc.torque(t, q7, dq7, u7) != PTC_STATUS_CODE_OK) return 1;
    std::printf("panda %d", k);
    for (double x : u7) std::printf(" %.17g", x);
    std::printf("\n");
  }
  try {
    itc.urdf_joint_limits(panda, 0.15, 1e-3);  // the same joints twice
    return 1;
  } catch (const ptc::Error &e) {
    std::printf("error %s\n", e.what());
  }
  std::printf("ok\n");
  return 0;
}
