// Pinocchio reference benchmark for the ambf-force dynamics library.
//
// Usage: pinocchio_bench MODEL.urdf [N_CALLS]
//
// Loads MODEL.urdf with a fixed base (pinocchio::urdf::buildModel, no root joint), builds a
// pool of 1024 random states (fixed seed: q uniform within the joint limits through
// pinocchio::randomConfiguration, v, a, tau uniform in [-1, 1]), then for every operation does
// 10 000 warm-up calls and 3 timed runs of N calls, and prints one JSON object on stdout:
//
//   {"engine": "pinocchio 4.1.0", "model": PATH, "nv": n, "ns_per_call": {"fk": ..., ...}}
//
// where each value is the median of the 3 runs in nanoseconds per call. Per-run numbers and a
// cross-check vector (RNEA torques and g(q) at pool state 0) go to stderr.
//
// Operations (the JSON keys) and the Pinocchio call that is timed:
//   fk              forwardKinematics(model, data, q)                 placements of all joints
//   jacobian        computeFrameJacobian(model, data, q, f, LOCAL_WORLD_ALIGNED, J)
//                   f = the JOINT frame of the last joint; this overload runs the forward
//                   kinematics over the support of that joint itself (= the whole chain for a
//                   serial arm), i.e. "one frame Jacobian including its FK"
//   rnea            rnea(model, data, q, v, a)
//   gravity         computeGeneralizedGravity(model, data, q)
//   nle             nonLinearEffects(model, data, q, v)
//   crba            crba(model, data, q)     (Pinocchio fills only the UPPER triangle of data.M,
//                                             default convention LOCAL)
//   aba             aba(model, data, q, v, tau)                      (default convention LOCAL)
//   coriolis_matrix computeCoriolisMatrix(model, data, q, v)
//   minverse        computeMinverse(model, data, q)  (upper triangle of data.Minv)
//
// Every call's result is written into a volatile sink so that nothing is optimised away.
// Default N: 1e6 for nv <= 12, scaled by (12/nv)^2 (at least 2e4) for bigger models.
//
// Build: see scripts/bench_pinocchio.sh (it compiles without -march=native on purpose: the
// URDF parser comes from the pin wheel's libpinocchio_parsers.so, compiled for generic x86-64,
// and mixing it with AVX-aligned Eigen types segfaults).

#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/aba.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace pin = pinocchio;

static volatile double g_sink = 0.0;

struct State
{
  Eigen::VectorXd q, v, a, tau;
};

template<typename F>
static double time_op(const char * name, F && f, long n_calls, int pool_size)
{
  const int mask = pool_size - 1;
  for (long i = 0; i < 10000; ++i)
    f(static_cast<int>(i & mask));
  double runs[3];
  for (int r = 0; r < 3; ++r)
  {
    const auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < n_calls; ++i)
      f(static_cast<int>(i & mask));
    const auto t1 = std::chrono::steady_clock::now();
    runs[r] = std::chrono::duration<double, std::nano>(t1 - t0).count() / double(n_calls);
  }
  std::fprintf(stderr, "  %-16s runs %9.1f %9.1f %9.1f ns\n", name, runs[0], runs[1], runs[2]);
  std::sort(runs, runs + 3);
  return runs[1];
}

static std::string json_escape(const std::string & s)
{
  std::string o;
  for (char c : s)
  {
    if (c == '"' || c == '\\')
    {
      o += '\\';
      o += c;
    }
    else if (static_cast<unsigned char>(c) < 0x20)
    {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      o += buf;
    }
    else
      o += c;
  }
  return o;
}

int main(int argc, char ** argv)
{
  if (argc < 2)
  {
    std::fprintf(stderr, "usage: %s MODEL.urdf [N_CALLS]\n", argv[0]);
    return 2;
  }
  const std::string path = argv[1];

  pin::Model model;
  pin::urdf::buildModel(path, model); // fixed base: no root joint
  pin::Data data(model);
  const int nv = model.nv;
  if (model.njoints < 2)
  {
    std::fprintf(stderr, "model has no joints\n");
    return 1;
  }

  long n_calls = 1000000;
  if (nv > 12)
    n_calls = std::max(20000L, static_cast<long>(1e6 * (12.0 / nv) * (12.0 / nv)));
  if (argc >= 3)
    n_calls = std::atol(argv[2]);
  if (n_calls <= 0)
  {
    std::fprintf(stderr, "bad N_CALLS\n");
    return 2;
  }

  // ---- random state pool (fixed seeds) ----
  const int pool_size = 1024; // power of two (index mask)
  std::srand(42);             // pinocchio::randomConfiguration uses rand()
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u11(-1.0, 1.0);
  Eigen::VectorXd lo = model.lowerPositionLimit, hi = model.upperPositionLimit;
  for (Eigen::Index i = 0; i < lo.size(); ++i)
  {
    if (!std::isfinite(lo[i]) || lo[i] < -1e10)
      lo[i] = -M_PI;
    if (!std::isfinite(hi[i]) || hi[i] > 1e10)
      hi[i] = M_PI;
    if (hi[i] < lo[i])
      std::swap(lo[i], hi[i]);
  }
  std::vector<State> pool(pool_size);
  for (auto & s : pool)
  {
    s.q = pin::randomConfiguration(model, lo, hi);
    s.v.resize(nv);
    s.a.resize(nv);
    s.tau.resize(nv);
    for (int i = 0; i < nv; ++i)
      s.v[i] = u11(rng);
    for (int i = 0; i < nv; ++i)
      s.a[i] = u11(rng);
    for (int i = 0; i < nv; ++i)
      s.tau[i] = u11(rng);
  }

  const pin::JointIndex last_joint = static_cast<pin::JointIndex>(model.njoints - 1);
  const std::string & last_joint_name = model.names[last_joint];
  pin::FrameIndex frame_id = model.getFrameId(last_joint_name, pin::JOINT);
  if (frame_id >= model.frames.size())
  {
    std::fprintf(stderr, "no JOINT frame for %s\n", last_joint_name.c_str());
    return 1;
  }
  pin::Data::Matrix6x J = pin::Data::Matrix6x::Zero(6, nv);

  // ---- cross-check values (stderr) ----
  {
    const State & s = pool[0];
    pin::rnea(model, data, s.q, s.v, s.a);
    std::ostringstream os;
    os.precision(12);
    os << "check: q0 = [" << s.q.transpose() << "]\n";
    os << "check: v0 = [" << s.v.transpose() << "]\n";
    os << "check: a0 = [" << s.a.transpose() << "]\n";
    os << "check: rnea(q0,v0,a0) = [" << data.tau.transpose() << "]\n";
    pin::computeGeneralizedGravity(model, data, s.q);
    os << "check: g(q0) = [" << data.g.transpose() << "]\n";
    os << "check: gravity = [" << model.gravity.linear().transpose() << "]\n";
    std::cerr << os.str();
  }

  std::fprintf(
    stderr, "pinocchio %s, %s: nq %d, nv %d, njoints %d, %ld calls x 3 runs, jacobian frame '%s'\n",
    PINOCCHIO_VERSION, path.c_str(), model.nq, nv, model.njoints, n_calls,
    model.frames[frame_id].name.c_str());

  struct Result
  {
    const char * key;
    double ns;
  };
  std::vector<Result> results;
  const int last = nv - 1;

  results.push_back({"fk", time_op("fk", [&](int k) {
                                     pin::forwardKinematics(model, data, pool[k].q);
                                     g_sink = data.oMi[last_joint].translation()[0];
                                   }, n_calls, pool_size)});
  results.push_back({"jacobian", time_op("jacobian", [&](int k) {
                                           pin::computeFrameJacobian(
                                             model, data, pool[k].q, frame_id,
                                             pin::LOCAL_WORLD_ALIGNED, J);
                                           g_sink = J(0, last);
                                         }, n_calls, pool_size)});
  results.push_back({"rnea", time_op("rnea", [&](int k) {
                                       const State & s = pool[k];
                                       pin::rnea(model, data, s.q, s.v, s.a);
                                       g_sink = data.tau[last];
                                     }, n_calls, pool_size)});
  results.push_back({"gravity", time_op("gravity", [&](int k) {
                                          pin::computeGeneralizedGravity(model, data, pool[k].q);
                                          g_sink = data.g[last];
                                        }, n_calls, pool_size)});
  results.push_back({"nle", time_op("nle", [&](int k) {
                                      const State & s = pool[k];
                                      pin::nonLinearEffects(model, data, s.q, s.v);
                                      g_sink = data.nle[last];
                                    }, n_calls, pool_size)});
  results.push_back({"crba", time_op("crba", [&](int k) {
                                       pin::crba(model, data, pool[k].q);
                                       g_sink = data.M(0, last);
                                     }, n_calls, pool_size)});
  results.push_back({"aba", time_op("aba", [&](int k) {
                                      const State & s = pool[k];
                                      pin::aba(model, data, s.q, s.v, s.tau);
                                      g_sink = data.ddq[last];
                                    }, n_calls, pool_size)});
  results.push_back({"coriolis_matrix", time_op("coriolis_matrix", [&](int k) {
                                                  const State & s = pool[k];
                                                  pin::computeCoriolisMatrix(model, data, s.q, s.v);
                                                  g_sink = data.C(last, 0);
                                                }, n_calls, pool_size)});
  results.push_back({"minverse", time_op("minverse", [&](int k) {
                                           pin::computeMinverse(model, data, pool[k].q);
                                           g_sink = data.Minv(0, last);
                                         }, n_calls, pool_size)});

  std::printf(
    "{\"engine\": \"pinocchio %s\", \"model\": \"%s\", \"nv\": %d, \"ns_per_call\": {",
    PINOCCHIO_VERSION, json_escape(path).c_str(), nv);
  for (size_t i = 0; i < results.size(); ++i)
    std::printf("%s\"%s\": %.2f", i ? ", " : "", results[i].key, results[i].ns);
  std::printf("}}\n");
  return 0;
}
