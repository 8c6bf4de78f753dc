// ptc: prescribed-time control of Euler-Lagrange systems, a header-only C++20 wrapper of the C ABI
// (ptc.h): RAII handles, std::span arguments, exceptions from constructors, status codes from the
// real-time call.
#ifndef PTC_HPP
#define PTC_HPP

#include <array>
#include <cstddef>
#include <cmath>
#include <memory>
#include <optional>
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
  /// A model from URDF text with joints held at fixed values (name, value; every joint with a
  /// <mimic> must be) and gravity (default [0, 0, -9.81] m/s²).
  static Model from_urdf(std::string_view urdf, std::span<const char *const> lock_joints,
                         std::span<const double> lock_values,
                         std::optional<std::array<double, 3>> gravity = std::nullopt) {
    if (lock_joints.size() != lock_values.size())
      throw Error("lock_joints and lock_values need the same length");
    char err[1024] = {0};
    PtcModel *m = ptc_model_from_urdf_locked(urdf.data(), urdf.size(), lock_joints.data(),
                                             lock_values.data(), lock_joints.size(),
                                             gravity ? gravity->data() : nullptr, err, sizeof err);
    if (!m) throw Error(err);
    return Model(m);
  }
  /// The text of a URDF shipped with the library ("panda", "double-pendulum").
  static std::string_view builtin_urdf(const char *name) {
    std::size_t len = 0;
    const char *text = ptc_builtin_urdf(name, &len);
    if (!text) throw Error(std::string("no built-in URDF named ") + name);
    return {text, len};
  }
  /// The paper's two-link arm as printed (eqs. 33-35).
  static Model two_link_paper(double g0 = 9.81) {
    char err[1024] = {0};
    PtcModel *m = ptc_model_two_link_paper(g0, err, sizeof err);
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

/// An ITC from parts: eq. 36's PD (+ g), eq. 37's joint limits, the obstacle potential.
class Itc {
 public:
  /// Eq. 36 with diagonal gains p, d (negative) and the goal.
  static Itc pd(std::span<const double> p, std::span<const double> d,
                std::span<const double> goal, bool gravity_compensation) {
    if (p.size() != goal.size() || d.size() != goal.size())
      throw Error("p, d and goal need one entry per joint");
    char err[1024] = {0};
    PtcItc *i = ptc_itc_pd(goal.size(), p.data(), d.data(), goal.data(),
                           gravity_compensation ? 1 : 0, err, sizeof err);
    if (!i) throw Error(err);
    return Itc(i);
  }
  /// Eq. 37 for the given joints (0-based).
  Itc &joint_limits(std::span<const std::size_t> joint, std::span<const double> q_min,
                    std::span<const double> q_max, std::span<const double> rho,
                    std::span<const double> eta) {
    std::size_t k = joint.size();
    if (q_min.size() != k || q_max.size() != k || rho.size() != k || eta.size() != k)
      throw Error("joint, q_min, q_max, rho and eta need the same length");
    char err[1024] = {0};
    if (ptc_itc_add_joint_limits(h_.get(), k, joint.data(), q_min.data(), q_max.data(),
                                 rho.data(), eta.data(), err, sizeof err) != PTC_STATUS_CODE_OK)
      throw Error(err);
    return *this;
  }
  /// Eq. 37 with every limit of the URDF model.
  Itc &urdf_joint_limits(const Model &model, double rho, double eta) {
    char err[1024] = {0};
    if (ptc_itc_add_urdf_joint_limits(h_.get(), model.get(), rho, eta, err, sizeof err) !=
        PTC_STATUS_CODE_OK)
      throw Error(err);
    return *this;
  }
  /// The obstacle potential: obstacles acting on link segments of the model.
  Itc &obstacles(const Model &model, std::span<const PtcLinkSegment> segments,
                 std::span<const PtcObstacle> obstacles) {
    char err[1024] = {0};
    if (ptc_itc_set_obstacles(h_.get(), model.get(), segments.data(), segments.size(),
                              obstacles.data(), obstacles.size(), err,
                              sizeof err) != PTC_STATUS_CODE_OK)
      throw Error(err);
    return *this;
  }
  const PtcItc *get() const { return h_.get(); }

 private:
  explicit Itc(PtcItc *i) : h_(i) {}
  struct Free {
    void operator()(PtcItc *i) const { ptc_itc_free(i); }
  };
  std::unique_ptr<PtcItc, Free> h_;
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
  /// Eq. 19 on the ITC and nominal model, eq. 29's terms {a, b, c, ...}, switching at
  /// t0 + τ − ε and/or when ‖[q − q_d; q̇]‖ < σ (NaN: none).
  static Controller ptc(const Model &nominal, const Itc &itc, std::span<const double> terms,
                        double tau, double epsilon, double sigma = NAN, double t0 = 0.0) {
    if (terms.size() % 3 != 0) throw Error("terms: 3 numbers (a, b, c) per term");
    char err[1024] = {0};
    PtcController *c = ptc_controller_ptc(nominal.get(), itc.get(), terms.data(),
                                          terms.size() / 3, tau, epsilon, sigma, t0, err,
                                          sizeof err);
    if (!c) throw Error(err);
    return Controller(c);
  }
  /// The ITC alone on the nominal model.
  static Controller itc(const Model &nominal, const Itc &itc) {
    char err[1024] = {0};
    PtcController *c = ptc_controller_itc(nominal.get(), itc.get(), err, sizeof err);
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
