// ptc: prescribed-time control of Euler-Lagrange systems, a header-only C++20 wrapper of the C ABI
// (ptc.h): RAII handles, std::span arguments, exceptions from constructors, status codes from the
// real-time call.
#ifndef PTC_HPP
#define PTC_HPP

#include <cstddef>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "ptc.h"

namespace ptc {

/// A build error (the message names the field and what is allowed).
struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The dynamics of a model: M(q) and C(q̇, q)q̇ + g(q).
class Model {
 public:
  /// The [plant] of a scenario (TOML text).
  static Model from_toml(std::string_view toml) {
    char err[1024] = {0};
    PtcModel *m = ptc_model_from_toml(toml.data(), toml.size(), err, sizeof err);
    if (!m) throw Error(err);
    return Model(m);
  }
  /// A model from URDF text.
  static Model from_urdf(std::string_view urdf) {
    char err[1024] = {0};
    PtcModel *m = ptc_model_from_urdf(urdf.data(), urdf.size(), err, sizeof err);
    if (!m) throw Error(err);
    return Model(m);
  }
  std::size_t dof() const { return ptc_model_dof(h_.get()); }
  /// M(q), row-major n × n.
  PtcStatusCode mass_matrix(std::span<const double> q, std::span<double> m) {
    if (q.size() != dof() || m.size() != dof() * dof()) return PTC_STATUS_CODE_INVALID_ARGUMENT;
    return ptc_model_mass_matrix(h_.get(), q.data(), m.data());
  }
  /// C(q̇, q)q̇ + g(q).
  PtcStatusCode nonlinear_effects(std::span<const double> q, std::span<const double> dq,
                                  std::span<double> out) {
    if (q.size() != dof() || dq.size() != dof() || out.size() != dof())
      return PTC_STATUS_CODE_INVALID_ARGUMENT;
    return ptc_model_nonlinear_effects(h_.get(), q.data(), dq.data(), out.data());
  }
  const PtcModel *get() const { return h_.get(); }

 private:
  explicit Model(PtcModel *m) : h_(m) {}
  struct Free {
    void operator()(PtcModel *m) const { ptc_model_free(m); }
  };
  std::unique_ptr<PtcModel, Free> h_;
};

/// A controller: build it outside the real-time loop, call torque() in it.
class Controller {
 public:
  /// The PTC (or, with PTC_LAW_ITC, the ITC) of a scenario (TOML text).
  static Controller from_toml(std::string_view toml, int law = PTC_LAW_PTC) {
    char err[1024] = {0};
    PtcController *c = ptc_controller_from_toml(toml.data(), toml.size(), law, err, sizeof err);
    if (!c) throw Error(err);
    return Controller(c);
  }
  /// Eq. 36's PD (+ g) with diagonal gains, κ(t) = τt/(τ − t), switching at t0 + τ − ε.
  static Controller pd(const Model &nominal, std::span<const double> p, std::span<const double> d,
                       std::span<const double> goal, bool gravity_compensation, double tau,
                       double epsilon, double t0 = 0.0) {
    std::size_t n = ptc_model_dof(nominal.get());
    if (p.size() != n || d.size() != n || goal.size() != n)
      throw Error("p, d and goal need one entry per joint");
    char err[1024] = {0};
    PtcController *c = ptc_controller_pd(nominal.get(), p.data(), d.data(), goal.data(),
                                         gravity_compensation ? 1 : 0, tau, epsilon, t0, err,
                                         sizeof err);
    if (!c) throw Error(err);
    return Controller(c);
  }
  std::size_t dof() const { return ptc_controller_dof(h_.get()); }
  /// u = h(q̇, q, t): no allocation, no exceptions.
  PtcStatusCode torque(double t, std::span<const double> q, std::span<const double> dq,
                       std::span<double> u) noexcept {
    if (q.size() != dof() || dq.size() != dof() || u.size() != dof())
      return PTC_STATUS_CODE_INVALID_ARGUMENT;
    return ptc_torque(h_.get(), t, q.data(), dq.data(), u.data());
  }
  PtcControllerStatus status() const noexcept {
    PtcControllerStatus s{};
    ptc_status(h_.get(), &s);
    return s;
  }
  /// A new manoeuvre from t0 (e.g. the activation time).
  PtcStatusCode reset(double t0) noexcept { return ptc_reset(h_.get(), t0); }
  std::string last_error() const {
    char buf[512] = {0};
    ptc_last_error(h_.get(), buf, sizeof buf);
    return buf;
  }

 private:
  explicit Controller(PtcController *c) : h_(c) {}
  struct Free {
    void operator()(PtcController *c) const { ptc_free(c); }
  };
  std::unique_ptr<PtcController, Free> h_;
};

}  // namespace ptc

#endif  // PTC_HPP
