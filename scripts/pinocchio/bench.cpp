// Pinocchio C++ timing of Baxter left-arm dynamics, to compare with
// plant/model/benches/dynamics.rs (same q, v, a; tau = rnea(q,v,a)). Built and run by run.sh.
//
// Usage: bench <urdf> [blocks] [iters_per_block]
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/cholesky.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

using namespace pinocchio;

template <class T> static inline void do_not_optimize(T const &value) {
  asm volatile("" : : "r,m"(value) : "memory");
}
static inline void clobber() { asm volatile("" : : : "memory"); }

struct Result {
  double median, min;
};

template <class F> static Result time_it(F &&f, int blocks, long iters) {
  for (long i = 0; i < iters; ++i) f();  // warm-up
  std::vector<double> per;
  per.reserve(blocks);
  for (int b = 0; b < blocks; ++b) {
    auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < iters; ++i) {
      f();
      clobber();
    }
    auto t1 = std::chrono::steady_clock::now();
    per.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / iters);
  }
  std::sort(per.begin(), per.end());
  double med = (blocks % 2) ? per[blocks / 2] : 0.5 * (per[blocks / 2 - 1] + per[blocks / 2]);
  return {med, per.front()};
}

int main(int argc, char **argv) {
  std::string urdf_path = argc > 1 ? argv[1] : "config/robots/baxter/baxter.urdf";
  int blocks = argc > 2 ? std::atoi(argv[2]) : 20;
  long iters = argc > 3 ? std::atol(argv[3]) : 100000;

  Model full;
  pinocchio::urdf::buildModel(urdf_path, full);
  const std::vector<std::string> keep = {"left_s0", "left_s1", "left_e0", "left_e1",
                                         "left_w0", "left_w1", "left_w2"};
  std::vector<JointIndex> lock;
  for (JointIndex j = 1; j < (JointIndex)full.njoints; ++j)
    if (std::find(keep.begin(), keep.end(), full.names[j]) == keep.end()) lock.push_back(j);
  Eigen::VectorXd q0 = neutral(full);
  Model model = buildReducedModel(full, lock, q0);
  Data data(model);

  std::printf("pinocchio %s; full nq=%d njoints=%d; reduced nq=%d nv=%d joints:", PINOCCHIO_VERSION,
              (int)full.nq, (int)full.njoints, (int)model.nq, (int)model.nv);
  for (JointIndex j = 1; j < (JointIndex)model.njoints; ++j) std::printf(" %s", model.names[j].c_str());
  std::printf("\ngravity: %g %g %g\n", model.gravity.linear()[0], model.gravity.linear()[1],
              model.gravity.linear()[2]);
  if (model.nv != 7) {
    std::fprintf(stderr, "reduced model must have 7 dofs\n");
    return 1;
  }
  const FrameIndex fid = model.getFrameId("left_gripper");
  if (fid >= (FrameIndex)model.nframes) {
    std::fprintf(stderr, "frame left_gripper not found\n");
    return 1;
  }

  Eigen::VectorXd q(7), v(7), a(7);
  q << 0.3, -0.5, 0.2, 1.0, -0.4, 0.8, 0.1;
  v.setConstant(0.1);
  a.setConstant(0.2);

  // ---- sanity values ----
  Eigen::VectorXd tau = rnea(model, data, q, v, a);
  crba(model, data, q, Convention::WORLD);
  Eigen::MatrixXd M = data.M;
  M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
  Eigen::VectorXd qdd = aba(model, data, q, v, tau);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, 7);
  J.setZero();
  computeFrameJacobian(model, data, q, fid, LOCAL_WORLD_ALIGNED, J);
  const SE3 oMf = data.oMf[fid];
  std::cout.precision(15);
  std::cout << "tau = " << tau.transpose() << "\n";
  std::cout << "M =\n" << M << "\n";
  std::cout << "aba(q,v,rnea(q,v,a)) = " << qdd.transpose() << "\n";
  std::cout << "left_gripper p = " << oMf.translation().transpose() << "\n";
  std::cout << "left_gripper R =\n" << oMf.rotation() << "\n";
  std::cout << "J (LOCAL_WORLD_ALIGNED) =\n" << J << "\n";

  // ---- timings ----
  Eigen::VectorXd tmp(7);
  struct Row {
    const char *name;
    Result r;
  };
  std::vector<Row> rows;
  auto add = [&](const char *name, Result r) { rows.push_back({name, r}); };

  add("rnea", time_it([&] {
        rnea(model, data, q, v, a);
        do_not_optimize(data.tau.data());
      }, blocks, iters));
  add("crba_LOCAL(default)", time_it([&] {
        crba(model, data, q);
        do_not_optimize(data.M.data());
      }, blocks, iters));
  add("crba_WORLD", time_it([&] {
        crba(model, data, q, Convention::WORLD);
        do_not_optimize(data.M.data());
      }, blocks, iters));
  add("crba_LOCAL+symmetrize", time_it([&] {
        crba(model, data, q);
        data.M.triangularView<Eigen::StrictlyLower>() =
            data.M.transpose().triangularView<Eigen::StrictlyLower>();
        do_not_optimize(data.M.data());
      }, blocks, iters));
  add("aba_LOCAL(default)", time_it([&] {
        aba(model, data, q, v, tau);
        do_not_optimize(data.ddq.data());
      }, blocks, iters));
  add("aba_WORLD", time_it([&] {
        aba(model, data, q, v, tau, Convention::WORLD);
        do_not_optimize(data.ddq.data());
      }, blocks, iters));
  // Same algorithm as our forward_dynamics_crba_cholesky: M via CRBA, bias via RNEA(a=0),
  // sparse Cholesky (Featherstone LTDL) and solve.
  add("crba+nle+cholesky", time_it([&] {
        crba(model, data, q);
        nonLinearEffects(model, data, q, v);
        cholesky::decompose(model, data);
        tmp = tau - data.nle;
        cholesky::solve(model, data, tmp);
        do_not_optimize(tmp.data());
      }, blocks, iters));
  add("fk(forwardKinematics)", time_it([&] {
        forwardKinematics(model, data, q);
        do_not_optimize(data.oMi.back());
      }, blocks, iters));
  add("fk+updateFramePlacement", time_it([&] {
        forwardKinematics(model, data, q);
        updateFramePlacement(model, data, fid);
        do_not_optimize(data.oMf[fid]);
      }, blocks, iters));
  add("computeFrameJacobian_LWA", time_it([&] {
        computeFrameJacobian(model, data, q, fid, LOCAL_WORLD_ALIGNED, J);
        do_not_optimize(J.data());
        do_not_optimize(data.oMf[fid]);
      }, blocks, iters));

  std::printf("\n%-28s %12s %12s   (blocks=%d x iters=%ld)\n", "function", "median_ns", "min_ns",
              blocks, iters);
  for (auto &r : rows) std::printf("%-28s %12.1f %12.1f\n", r.name, r.r.median, r.r.min);
  return 0;
}
