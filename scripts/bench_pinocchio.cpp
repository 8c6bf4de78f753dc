// Reference timings of Pinocchio's rigid-body algorithms, to compare with the project's own kernel.
//
//   bench_pinocchio URDF [rounds=50] [calls=200000]
//
// Loads URDF (reference/panda.urdf: 9 joints, panda_joint1..7 then the two fingers) with
// pinocchio::urdf::buildModel and times, per call:
//   crba      pinocchio::crba with its default convention (Convention::LOCAL, in Pinocchio 3 and
//             later; Convention::WORLD gives the same M), which fills the upper triangle of M,
//             plus copying it into the lower one, since the project's kernel returns all of M
//   nle       pinocchio::nonLinearEffects, C(q, v) v + g(q)
//   crba+nle  both at the same q: the pair that the project's kernel is compared with
//   rnea      pinocchio::rnea, M(q) a + C(q, v) v + g(q)
//   gravity   pinocchio::computeGeneralizedGravity, g(q)
// Call k uses q[k & 1], alternating between two fixed configurations, so no call finds the
// previous one's result in place. Each quantity runs `rounds` rounds of `calls` calls, timed with
// std::chrono::steady_clock; the minimum and the median over rounds of (round time / calls) are
// printed in ns. A checksum of one output entry per call keeps the calls from being optimised
// away. M(q0), nle(q0, v), rnea(q0, v, a) and g(q0) follow with 17 significant digits.
//
// The algorithms are templates compiled into this program with its own flags (this file does not
// define PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION, so the double-precision instantiations shipped
// in libpinocchio_default are not used); only the URDF parser runs from libpinocchio_parsers.
// Built and run by scripts/bench-pinocchio.sh.

// The wheel's libraries are built for the x86-64 baseline, where Eigen aligns to 16 bytes and
// allocates with plain malloc. With AVX (-march=native) Eigen would assume 32-byte alignment and
// allocate through its own over-aligning allocator, and crash on the vectors of the model that the
// URDF parser fills and this program frees. These two keep the wheel's conventions (no change
// without AVX); AVX and FMA are still used, with unaligned loads.
#define EIGEN_MAX_ALIGN_BYTES 16
#define EIGEN_MALLOC_ALREADY_ALIGNED 1

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <string>
#include <vector>

namespace {

using Vec = Eigen::VectorXd;

Vec vec(std::initializer_list<double> values) {
  Vec out(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) out[i++] = x;
  return out;
}

struct Stats {
  double min_ns;
  double median_ns;
};

// `rounds` rounds of `calls` calls of body(k), k = 0, 1, ...; ns per call of each round.
template <typename Body>
Stats time_rounds(int rounds, long calls, Body body) {
  using clock = std::chrono::steady_clock;
  for (long k = 0; k < calls / 10; ++k) body(k);  // warm-up: caches, branch predictors, clock
  std::vector<double> per_call(static_cast<size_t>(rounds));
  for (int r = 0; r < rounds; ++r) {
    const auto start = clock::now();
    for (long k = 0; k < calls; ++k) body(k);
    const auto stop = clock::now();
    per_call[static_cast<size_t>(r)] =
        std::chrono::duration<double, std::nano>(stop - start).count() / static_cast<double>(calls);
  }
  std::sort(per_call.begin(), per_call.end());
  const size_t n = per_call.size();
  const double median = n % 2 ? per_call[n / 2] : 0.5 * (per_call[n / 2 - 1] + per_call[n / 2]);
  return {per_call.front(), median};
}

void print_vector(const char* name, const Vec& x) {
  std::printf("%s = [", name);
  for (Eigen::Index i = 0; i < x.size(); ++i) std::printf("%s%.17g", i ? ", " : "", x[i]);
  std::printf("]\n");
}

void print_matrix(const char* name, const Eigen::MatrixXd& m) {
  std::printf("%s = [\n", name);
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    std::printf("  [");
    for (Eigen::Index j = 0; j < m.cols(); ++j) std::printf("%s%.17g", j ? ", " : "", m(i, j));
    std::printf("]%s\n", i + 1 < m.rows() ? "," : "");
  }
  std::printf("]\n");
}

const char* vector_isa() {
#if defined(__AVX512F__)
  return "AVX-512";
#elif defined(__AVX2__) && defined(__FMA__)
  return "AVX2+FMA";
#elif defined(__AVX__)
  return "AVX";
#else
  return "SSE2 (x86-64 baseline)";
#endif
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 4) {
    std::fprintf(stderr, "usage: %s URDF [rounds=50] [calls=200000]\n", argv[0]);
    return 2;
  }
  const int rounds = argc > 2 ? std::atoi(argv[2]) : 50;
  const long calls = argc > 3 ? std::atol(argv[3]) : 200000;
  if (rounds < 1 || calls < 1) {
    std::fprintf(stderr, "rounds and calls must be positive\n");
    return 2;
  }

  pinocchio::Model model;
  pinocchio::urdf::buildModel(std::string(argv[1]), model);
  pinocchio::Data data(model);

  // q, v and a below are in this joint order
  const std::vector<std::string> joints = {
      "panda_joint1", "panda_joint2", "panda_joint3",        "panda_joint4",       "panda_joint5",
      "panda_joint6", "panda_joint7", "panda_finger_joint1", "panda_finger_joint2"};
  if (model.nq != 9 || model.nv != 9 ||
      std::vector<std::string>(model.names.begin() + 1, model.names.end()) != joints) {
    std::fprintf(stderr, "expected nq = nv = 9 and the joints panda_joint1..7, "
                         "panda_finger_joint1..2; got nq = %d, nv = %d and",
                 model.nq, model.nv);
    for (size_t j = 1; j < model.names.size(); ++j)
      std::fprintf(stderr, " %s", model.names[j].c_str());
    std::fprintf(stderr, "\n");
    return 1;
  }
  const Vec q[2] = {vec({0.1, -0.4, 0.3, -2.0, 0.2, 1.4, 0.5, 0.01, 0.02}),
                    vec({-0.3, 0.6, -0.2, -1.1, -0.5, 2.1, -0.4, 0.03, 0.015})};
  const Vec v = vec({0.5, -1.0, 0.7, 0.2, -0.3, 1.1, -0.8, 0.05, -0.02});
  const Vec a = vec({0.2, 0.1, -0.3, 0.4, -0.1, 0.25, 0.05, 0.0, 0.0});

  std::printf("pinocchio %s, Eigen %d.%d.%d, %s, Eigen alignment %d bytes\n", PINOCCHIO_VERSION,
              EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION, vector_isa(),
              EIGEN_MAX_ALIGN_BYTES);
  std::printf("model %s: nq %d, nv %d, joints", model.name.c_str(), model.nq, model.nv);
  for (size_t j = 1; j < model.names.size(); ++j) std::printf(" %s", model.names[j].c_str());
  std::printf("\n%d rounds x %ld calls, q alternating q0/q1; ns per call\n\n", rounds, calls);

  // crba fills the upper triangle of data.M; the lower one is copied from it.
  auto crba_full = [&](const Vec& qk) {
    pinocchio::crba(model, data, qk);
    data.M.triangularView<Eigen::StrictlyLower>() =
        data.M.transpose().triangularView<Eigen::StrictlyLower>();
  };

  double checksum = 0.0;
  struct Row {
    const char* name;
    Stats stats;
  };
  std::vector<Row> rows;
  rows.push_back({"crba (+ lower triangle)", time_rounds(rounds, calls, [&](long k) {
                    crba_full(q[k & 1]);
                    checksum += data.M(k & 7, 8 - (k & 7));
                  })});
  rows.push_back({"nonLinearEffects", time_rounds(rounds, calls, [&](long k) {
                    pinocchio::nonLinearEffects(model, data, q[k & 1], v);
                    checksum += data.nle[k & 7];
                  })});
  rows.push_back({"crba + nonLinearEffects", time_rounds(rounds, calls, [&](long k) {
                    crba_full(q[k & 1]);
                    pinocchio::nonLinearEffects(model, data, q[k & 1], v);
                    checksum += data.M(k & 7, 8 - (k & 7)) + data.nle[k & 7];
                  })});
  rows.push_back({"rnea", time_rounds(rounds, calls, [&](long k) {
                    pinocchio::rnea(model, data, q[k & 1], v, a);
                    checksum += data.tau[k & 7];
                  })});
  rows.push_back({"computeGeneralizedGravity", time_rounds(rounds, calls, [&](long k) {
                    pinocchio::computeGeneralizedGravity(model, data, q[k & 1]);
                    checksum += data.g[k & 7];
                  })});

  std::printf("%-28s %12s %12s\n", "quantity", "min", "median");
  for (const Row& row : rows)
    std::printf("%-28s %12.1f %12.1f\n", row.name, row.stats.min_ns, row.stats.median_ns);
  std::printf("\nchecksum %.17g\n\n", checksum);

  crba_full(q[0]);
  print_matrix("M(q0)", data.M);
  print_vector("nle(q0, v)", pinocchio::nonLinearEffects(model, data, q[0], v));
  print_vector("rnea(q0, v, a)", pinocchio::rnea(model, data, q[0], v, a));
  print_vector("g(q0)", pinocchio::computeGeneralizedGravity(model, data, q[0]));
  return 0;
}
