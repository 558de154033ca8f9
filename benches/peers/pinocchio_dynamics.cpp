// Peer of `taskframe-side-by-side dynamics`: pinocchio (C++) RNEA + CRBA +
// frame Jacobian + Λ = (J M⁻¹ Jᵀ)⁻¹ for the LWR 4+ of
// robots/model/urdf/lwr4plus.urdf at the state of
// robots/model/scripts/bench_pinocchio.py. Prints the median over 100
// batches of 1000 calls, µs per call. Built by benches/side_by_side.sh
// against the headers and libraries of `pip install pin` (plus Eigen,
// `apt-get install libeigen3-dev`), with -O3 for baseline x86-64, as the
// taskframe side is built.
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

int main(int argc, char **argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: pinocchio_dynamics URDF\n");
    return 2;
  }
  pinocchio::Model model;
  pinocchio::urdf::buildModel(argv[1], model);
  pinocchio::Data data(model);
  const auto tip = model.getFrameId("lwr_flange");
  Eigen::VectorXd q(7), qd(7), qdd(7);
  q << 0.4, -0.7, 0.3, 1.4, -0.6, 0.9, 0.2;
  qd << 0.5, -0.2, 0.9, -1.0, 0.3, 0.8, -0.4;
  qdd << 1.0, -2.0, 0.5, 0.3, -1.1, 2.2, 0.9;
  pinocchio::Data::Matrix6x J(6, 7);
  Eigen::Matrix<double, 6, 6> lam;
  double sink = 0.0;
  auto once = [&]() {
    pinocchio::rnea(model, data, q, qd, qdd);
    pinocchio::crba(model, data, q);
    J.setZero();
    pinocchio::computeFrameJacobian(model, data, q, tip, pinocchio::LOCAL_WORLD_ALIGNED, J);
    pinocchio::computeMinverse(model, data, q);
    data.Minv.triangularView<Eigen::StrictlyLower>() =
        data.Minv.transpose().triangularView<Eigen::StrictlyLower>();
    Eigen::Matrix<double, 6, 6> a = J * data.Minv * J.transpose();
    lam = a.inverse();
    sink += lam(0, 0) + data.tau(0) + data.M(0, 0);
  };
  for (int k = 0; k < 1000; ++k) once();
  std::vector<double> t;
  for (int b = 0; b < 100; ++b) {
    auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < 1000; ++k) once();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / 1000.0);
  }
  std::sort(t.begin(), t.end());
  std::printf("%.4f\n", 0.5 * (t[49] + t[50]) * 1e6);
  if (sink == 42.0) std::printf("\n");
  return 0;
}
