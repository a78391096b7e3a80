// `alma bench model [--json]`: median microseconds per call for ALMA C (Release builds only).
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <random>

#include "alma/cli/registry.hpp"
#include "alma/model/algorithms.hpp"
#include "alma/model/centroidal_kinematics.hpp"
#include "alma/model/derivatives.hpp"
#include "bullet_check.hpp"

namespace alma::model {
namespace {

/// Median over `batches` of the mean time per call (us) of `calls` consecutive calls.
template <typename F>
double MedianMicroseconds(F f, int batches, int calls) {
  std::vector<double> t;
  for (int b = 0; b < batches; ++b) {
    const auto start = std::chrono::steady_clock::now();
    for (int c = 0; c < calls; ++c) f(c);
    const auto stop = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::micro>(stop - start).count() / calls);
  }
  std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
  return t[t.size() / 2];
}

void AddModelBench(CLI::App& bench) {
  struct Args {
    std::string urdf = DefaultAlmaCUrdf();
    bool json = false;
    int batches = 31;
    int calls = 200;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = bench.add_subcommand("model", "FK + contact Jacobians, CMM, CRBA, RNEA, planner node derivatives");
  cmd->add_option("--urdf", args->urdf, "URDF (default: config/robot/alma_c.urdf)");
  cmd->add_flag("--json", args->json, "Print JSON");
  cmd->add_option("--batches", args->batches, "Batches (the median is reported)")->check(CLI::PositiveNumber);
  cmd->add_option("--calls", args->calls, "Calls per batch")->check(CLI::PositiveNumber);
  cmd->callback([args]() {
    const Model m = Model::FromUrdfFile(args->urdf, ModelOptions::AlmaC());
    const std::vector<std::string> contacts = DefaultContactFrames(m);
    std::vector<int> frames;
    for (const auto& c : contacts) frames.push_back(m.FrameIndex(c));
    Data<double> d(m);
    CentroidalKinematics ck(m, contacts);
    auto out = ck.MakeOutput();
    std::mt19937 rng(1);
    std::vector<Eigen::VectorXd> qs, vs;
    for (int i = 0; i < 16; ++i) {
      qs.push_back(RandomConfiguration(m, rng));
      Eigen::VectorXd v = Eigen::VectorXd::Random(m.nv());
      vs.push_back(v);
    }
    Matrix6X<double> J(6, m.nv());
    double sink = 0.0;
    const int B = args->batches, C = args->calls;
    const double kin = MedianMicroseconds(
        [&](int c) {
          ForwardKinematics(m, d, qs[c % 16]);
          for (int f : frames) {
            FrameJacobian(m, d, f, J);
            sink += J(0, 0);
          }
        },
        B, C);
    const double cmm = MedianMicroseconds([&](int c) { sink += CentroidalMomentumMatrix(m, d, qs[c % 16])(0, 0); }, B, C);
    const double kin_cmm = MedianMicroseconds(
        [&](int c) {
          CentroidalMomentumMatrix(m, d, qs[c % 16]);  // includes forward kinematics
          for (int f : frames) {
            FrameJacobian(m, d, f, J);
            sink += J(0, 0);
          }
        },
        B, C);
    const double crba = MedianMicroseconds([&](int c) { sink += Crba(m, d, qs[c % 16])(0, 0); }, B, C);
    const double rnea =
        MedianMicroseconds([&](int c) { sink += Rnea(m, d, qs[c % 16], vs[c % 16], vs[(c + 1) % 16])[0]; }, B, C);
    const double node = MedianMicroseconds(
        [&](int c) {
          ck.Compute(qs[c % 16], vs[c % 16], out);
          sink += out.dh_dq(0, 0);
        },
        B, C);
    RneaDerivatives rd(m);
    const double rnea_derivatives = MedianMicroseconds(
        [&](int c) {
          rd.Compute(qs[c % 16], vs[c % 16], vs[(c + 1) % 16]);
          sink += rd.dtau_dq(0, 0);
        },
        B, std::max(1, C / 10));
    if (args->json) {
      nlohmann::json j;
      j["robot"] = m.name();
      j["nq"] = m.nq();
      j["nv"] = m.nv();
      j["contact_frames"] = contacts;
      j["us"] = {{"kinematics", kin},
                 {"cmm", cmm},
                 {"crba", crba},
                 {"rnea", rnea},
                 {"planner_node_derivatives", node},
                 {"kinematics_contact_jacobians_and_cmm", kin_cmm},
                 {"rnea_derivatives_ad", rnea_derivatives}};
      std::cout << j.dump(2) << "\n";
    } else {
      std::cout << "alma bench model: " << m.name() << " (nq " << m.nq() << ", nv " << m.nv() << "), median us/call\n"
                << "  FK + " << frames.size() << " contact Jacobians: " << kin << "\n"
                << "  CMM (incl. FK):               " << cmm << "\n"
                << "  FK + Jacobians + CMM:         " << kin_cmm << "\n"
                << "  CRBA (incl. FK):              " << crba << "\n"
                << "  RNEA (incl. FK):              " << rnea << "\n"
                << "  planner node derivatives:     " << node << "\n"
                << "  RNEA derivatives (AD):        " << rnea_derivatives << "\n";
    }
    if (sink == 1234.5678) std::cerr << "";  // keep the results alive
  });
}

ALMA_CLI_COMMAND("bench", AddModelBench);

}  // namespace
}  // namespace alma::model
