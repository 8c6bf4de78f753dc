// The C++ wrapper (ptc.hpp): the same torques as the C program, RAII and exceptions.
#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>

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
  std::printf("ok\n");
  return 0;
}
