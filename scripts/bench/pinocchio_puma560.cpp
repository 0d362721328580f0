// Pinocchio baseline for `armctl bench dynamics --robot puma560`: the same PUMA 560
// (core/data/puma560.toml: standard DH, link inertials, armature Jm G^2) built in Pinocchio,
// timed the same way (64 varied states, batches, median per call). Build and run with
// scripts/bench/pinocchio_baseline.sh (needs `pip install pin` and Eigen headers).
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace pin = pinocchio;

struct Link {
  double a, d, alpha, m, r[3], I[3], Jm, G;
};

// core/data/puma560.toml (inertia products are zero in that file).
static const Link PUMA[6] = {
    {0.0, 0.67183, M_PI / 2, 0.0, {0, 0, 0}, {0.0, 0.35, 0.0}, 0.0002, -62.6111},
    {0.4318, 0.0, 0.0, 17.4, {-0.3638, 0.006, 0.2275}, {0.13, 0.524, 0.539}, 0.0002, 107.815},
    {0.0203, 0.15005, -M_PI / 2, 4.8, {-0.0203, -0.0141, 0.07}, {0.066, 0.086, 0.0125}, 0.0002, -53.7063},
    {0.0, 0.4318, M_PI / 2, 0.82, {0, 0.019, 0}, {0.0018, 0.0013, 0.0018}, 3.3e-05, 76.0364},
    {0.0, 0.0, -M_PI / 2, 0.34, {0, 0, 0}, {0.0003, 0.0004, 0.0003}, 3.3e-05, 71.923},
    {0.0, 0.0, 0.0, 0.09, {0, 0, 0.032}, {0.00015, 0.00015, 4e-05}, 3.3e-05, 76.686},
};

static pin::SE3 dh_fixed(const Link &l) {
  // Tz(d) Tx(a) Rx(alpha)
  Eigen::Matrix3d R = Eigen::AngleAxisd(l.alpha, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return pin::SE3(R, Eigen::Vector3d(l.a, 0.0, l.d));
}

static pin::Model build() {
  pin::Model model;
  model.gravity.linear(Eigen::Vector3d(0, 0, -9.81));
  pin::JointIndex parent = 0;
  pin::SE3 placement = pin::SE3::Identity();
  for (int i = 0; i < 6; ++i) {
    const Link &l = PUMA[i];
    parent = model.addJoint(parent, pin::JointModelRZ(), placement, "j" + std::to_string(i + 1));
    // Link i's inertial is given in DH frame i = joint frame * fixed_i.
    pin::SE3 f = dh_fixed(l);
    Eigen::Matrix3d Ic = Eigen::Vector3d(l.I[0], l.I[1], l.I[2]).asDiagonal();
    Eigen::Vector3d c = f.act(Eigen::Vector3d(l.r[0], l.r[1], l.r[2]));
    Eigen::Matrix3d Ij = f.rotation() * Ic * f.rotation().transpose();
    model.appendBodyToJoint(parent, pin::Inertia(l.m, c, Ij), pin::SE3::Identity());
    model.armature[i] = l.Jm * l.G * l.G;
    placement = f;
  }
  // Tool frame = DH frame 6.
  model.addFrame(pin::Frame("tool", parent, 0, placement, pin::OP_FRAME));
  return model;
}

template <class F> static double median_ns(int nstates, int reps, int batches, F f) {
  for (int r = 0; r < reps; ++r)
    for (int s = 0; s < nstates; ++s) f(s);
  std::vector<double> per;
  for (int b = 0; b < batches; ++b) {
    auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < reps; ++r)
      for (int s = 0; s < nstates; ++s) f(s);
    auto t1 = std::chrono::steady_clock::now();
    per.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / (reps * nstates));
  }
  std::sort(per.begin(), per.end());
  return per[per.size() / 2];
}

int main() {
  pin::Model model = build();
  pin::Data data(model);
  const pin::FrameIndex tool = model.getFrameId("tool");
  const pin::JointIndex last = 6;

  // Equivalence check against roboticstoolbox / armd: gravity at qn.
  Eigen::VectorXd qn(6);
  qn << 0, M_PI / 4, -M_PI, 0, M_PI / 4, 0;
  Eigen::VectorXd g = pin::computeGeneralizedGravity(model, data, qn);
  std::printf("check gravity(qn) = [%.4f %.4f %.4f %.4f %.4f %.4f] (rtb: 0 31.6399 6.0351 0 0.0283 0)\n",
              g[0], g[1], g[2], g[3], g[4], g[5]);
  pin::crba(model, data, qn);
  data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
  std::printf("check M(qn)[0,0] = %.6f (rtb with armature: 3.659375)\n", data.M(0, 0));

  const int N = 64, reps = 8, batches = 41;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::VectorXd> q(N), v(N), a(N), tau(N);
  for (int s = 0; s < N; ++s) {
    q[s] = Eigen::VectorXd(6);
    v[s] = Eigen::VectorXd(6);
    a[s] = Eigen::VectorXd(6);
    tau[s] = Eigen::VectorXd(6);
    for (int i = 0; i < 6; ++i) {
      q[s][i] = 2.5 * u(rng);
      v[s][i] = 2.0 * u(rng);
      a[s][i] = 5.0 * u(rng);
      tau[s][i] = 10.0 * u(rng);
    }
  }
  pin::Data::Matrix6x J(6, 6);
  volatile double sink = 0;
  double rnea = median_ns(N, reps, batches, [&](int s) { sink = pin::rnea(model, data, q[s], v[s], a[s])[0]; });
  double crba = median_ns(N, reps, batches, [&](int s) { sink = pin::crba(model, data, q[s])(0, 0); });
  double aba = median_ns(N, reps, batches, [&](int s) { sink = pin::aba(model, data, q[s], v[s], tau[s])[0]; });
  double jac = median_ns(N, reps, batches, [&](int s) {
    J.setZero();
    pin::computeJointJacobian(model, data, q[s], last, J);
    sink = J(0, 0);
  });
  // What one task-space computed-torque cycle needs: FK, Jacobian, Jdot qd (classical
  // acceleration at qdd = 0), M, C qd and g. computeAllTerms gives FK, all joint Jacobians,
  // M, nle = C qd + g and g; the frame acceleration adds Jdot qd.
  Eigen::VectorXd zero = Eigen::VectorXd::Zero(6);
  double cycle = median_ns(N, reps, batches, [&](int s) {
    pin::computeAllTerms(model, data, q[s], v[s]);
    pin::getFrameJacobian(model, data, tool, pin::LOCAL_WORLD_ALIGNED, J);
    pin::forwardKinematics(model, data, q[s], v[s], zero);
    sink = pin::getFrameClassicalAcceleration(model, data, tool, pin::LOCAL_WORLD_ALIGNED).linear()[0] +
           data.M(0, 0) + data.nle[0] + data.g[0] + J(0, 0);
  });
  double all_terms = median_ns(N, reps, batches, [&](int s) {
    pin::computeAllTerms(model, data, q[s], v[s]);
    sink = data.M(0, 0);
  });
  std::printf("{\"pinocchio\": \"%d.%d.%d\", \"rnea_ns\": %.1f, \"crba_ns\": %.1f, \"aba_ns\": %.1f, "
              "\"jacobian_ns\": %.1f, \"cycle_terms_ns\": %.1f, \"compute_all_terms_ns\": %.1f}\n",
              PINOCCHIO_MAJOR_VERSION, PINOCCHIO_MINOR_VERSION, PINOCCHIO_PATCH_VERSION, rnea, crba, aba, jac,
              cycle, all_terms);
  (void)sink;
  return 0;
}
