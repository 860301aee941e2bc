// Pinocchio reference benchmark for the ambf-force dynamics library.
//
// Usage: pinocchio_bench MODEL.urdf [N_CALLS] [--cpu-clock]  (build with the URDF parser)
//        pinocchio_bench --dump MODEL.urdf > M.pinmodel       (same build: write the model)
//        pinocchio_bench M.pinmodel [N_CALLS] [--cpu-clock]   (any build, incl. native)
//
// --cpu-clock times with this thread's CPU clock (CLOCK_THREAD_CPUTIME_ID) instead of the
// wall clock, like `ambf-force bench --cpu-clock`: robust to other processes competing for
// the cores (it does not see their cache or frequency effects).
//
// Two builds are made by scripts/bench_pinocchio.sh:
//   * "generic": -O3, no -march, with PINOCCHIO_WITH_URDFDOM, linked against the pin wheel's
//     libpinocchio_parsers.so (itself compiled for generic x86-64);
//   * "native": -O3 -march=native, header-only, WITHOUT the URDF parser. Mixing -march=native
//     code (AVX, 32/64-byte Eigen alignment) with the wheel's parser .so segfaults, so the
//     native build reads a plain-text dump of the model that the generic build wrote with
//     --dump: per joint its parent, type, placement, axis, inertia and limits, printed with
//     17 significant digits, and rebuilt with Model::addJoint / appendBodyToJoint /
//     addJointFrame. Both builds print the same cross-check torques.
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
//   regressor       computeJointTorqueRegressor(model, data, q, v, a)   (nv x 10 njoints)
//   minverse        computeMinverse(model, data, q)  (upper triangle of data.Minv)
//
// Every call's result is written into a volatile sink so that nothing is optimised away.
// Default N: 1e6 for nv <= 12, scaled by (12/nv)^2 (at least 2e4) for bigger models.
//

#include <pinocchio/multibody.hpp>
#ifdef PINOCCHIO_WITH_URDFDOM
  #include <pinocchio/parsers/urdf.hpp>
#endif
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/regressor.hpp>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace pin = pinocchio;

static volatile double g_sink = 0.0;
static bool g_cpu_clock = false;

// Nanoseconds on the clock chosen by --cpu-clock.
static double now_ns()
{
  if (g_cpu_clock)
  {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) * 1e9 + double(ts.tv_nsec);
  }
  return std::chrono::duration<double, std::nano>(
           std::chrono::steady_clock::now().time_since_epoch())
    .count();
}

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
    const double t0 = now_ns();
    for (long i = 0; i < n_calls; ++i)
      f(static_cast<int>(i & mask));
    runs[r] = (now_ns() - t0) / double(n_calls);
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

// ---- plain-text model dump (see the header comment) ----
static const char * DUMP_MAGIC = "ambf-pinocchio-model-dump 1";

static void dump_model(const pin::Model & model, std::ostream & os)
{
  os.precision(17);
  os << DUMP_MAGIC << "\n" << model.njoints - 1 << "\n";
  for (pin::JointIndex i = 1; i < static_cast<pin::JointIndex>(model.njoints); ++i)
  {
    const auto & jm = model.joints[i];
    const std::string type = jm.shortname();
    Eigen::Vector3d axis = Eigen::Vector3d::Zero();
    const auto & var = jm.toVariant();
    if (type == "JointModelRevoluteUnaligned")
      axis = boost::get<pin::JointModelRevoluteUnaligned>(var).axis;
    else if (type == "JointModelPrismaticUnaligned")
      axis = boost::get<pin::JointModelPrismaticUnaligned>(var).axis;
    else if (type == "JointModelRevoluteUnboundedUnaligned")
      axis = boost::get<pin::JointModelRevoluteUnboundedUnaligned>(var).axis;
    const pin::SE3 & M = model.jointPlacements[i];
    const pin::Inertia & I = model.inertias[i];
    os << model.names[i] << "\n" << type << " " << model.parents[i] << " " << jm.nq() << "\n";
    os << M.translation().transpose() << "\n";
    for (int r = 0; r < 3; ++r)
      os << M.rotation().row(r) << (r < 2 ? " " : "\n");
    os << axis.transpose() << "\n";
    os << I.mass() << " " << I.lever().transpose() << " " << I.inertia().data().transpose() << "\n";
    os << model.lowerPositionLimit.segment(jm.idx_q(), jm.nq()).transpose() << " "
       << model.upperPositionLimit.segment(jm.idx_q(), jm.nq()).transpose() << "\n";
  }
}

static void load_dump(const std::string & path, pin::Model & model)
{
  std::ifstream is(path);
  std::string line;
  if (!std::getline(is, line) || line != DUMP_MAGIC)
    throw std::runtime_error(path + ": not a model dump (expected '" + DUMP_MAGIC + "')");
  int n = 0;
  is >> n;
  for (int k = 0; k < n; ++k)
  {
    std::string name, type;
    long parent = 0;
    int nq = 0;
    is >> std::ws;
    std::getline(is, name);
    is >> type >> parent >> nq;
    Eigen::Vector3d t, axis, com;
    Eigen::Matrix3d R;
    double mass;
    Eigen::Matrix<double, 6, 1> Isym;
    is >> t[0] >> t[1] >> t[2];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        is >> R(r, c);
    is >> axis[0] >> axis[1] >> axis[2] >> mass >> com[0] >> com[1] >> com[2];
    for (int j = 0; j < 6; ++j)
      is >> Isym[j];
    Eigen::VectorXd lo(nq), hi(nq);
    for (int j = 0; j < nq; ++j)
      is >> lo[j];
    for (int j = 0; j < nq; ++j)
      is >> hi[j];
    if (!is)
      throw std::runtime_error(path + ": truncated dump at joint " + std::to_string(k + 1));
    pin::JointModel jm;
    if (type == "JointModelRX") jm = pin::JointModelRX();
    else if (type == "JointModelRY") jm = pin::JointModelRY();
    else if (type == "JointModelRZ") jm = pin::JointModelRZ();
    else if (type == "JointModelPX") jm = pin::JointModelPX();
    else if (type == "JointModelPY") jm = pin::JointModelPY();
    else if (type == "JointModelPZ") jm = pin::JointModelPZ();
    else if (type == "JointModelRUBX") jm = pin::JointModelRUBX();
    else if (type == "JointModelRUBY") jm = pin::JointModelRUBY();
    else if (type == "JointModelRUBZ") jm = pin::JointModelRUBZ();
    else if (type == "JointModelRevoluteUnaligned") jm = pin::JointModelRevoluteUnaligned(axis);
    else if (type == "JointModelPrismaticUnaligned") jm = pin::JointModelPrismaticUnaligned(axis);
    else if (type == "JointModelRevoluteUnboundedUnaligned")
      jm = pin::JointModelRevoluteUnboundedUnaligned(axis);
    else
      throw std::runtime_error(path + ": joint type " + type + " not supported by the dump loader");
    const pin::JointIndex jid = model.addJoint(
      static_cast<pin::JointIndex>(parent), jm, pin::SE3(R, t), name);
    model.lowerPositionLimit.segment(model.joints[jid].idx_q(), nq) = lo;
    model.upperPositionLimit.segment(model.joints[jid].idx_q(), nq) = hi;
    model.addJointFrame(jid);
    model.appendBodyToJoint(
      jid, pin::Inertia(mass, com, pin::Symmetric3(Isym)), pin::SE3::Identity());
  }
}

static bool ends_with(const std::string & s, const std::string & suffix)
{
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

static void load_model(const std::string & path, pin::Model & model)
{
  if (ends_with(path, ".urdf") || ends_with(path, ".URDF"))
  {
#ifdef PINOCCHIO_WITH_URDFDOM
    pin::urdf::buildModel(path, model); // fixed base: no root joint
#else
    throw std::runtime_error(
      "this build has no URDF parser (native, header-only); give it a --dump file");
#endif
  }
  else
    load_dump(path, model);
}

int main(int argc, char ** argv)
{
  // --cpu-clock may come anywhere; the other arguments are positional.
  int kept = 1;
  for (int i = 1; i < argc; ++i)
  {
    if (std::string(argv[i]) == "--cpu-clock")
      g_cpu_clock = true;
    else
      argv[kept++] = argv[i];
  }
  argc = kept;
  if (argc >= 3 && std::string(argv[1]) == "--dump")
  {
    pin::Model model;
    load_model(argv[2], model);
    dump_model(model, std::cout);
    return 0;
  }
  if (argc < 2)
  {
    std::fprintf(stderr, "usage: %s MODEL.urdf|MODEL.pinmodel [N_CALLS] [--cpu-clock] | --dump MODEL.urdf\n", argv[0]);
    return 2;
  }
  const std::string path = argv[1];

  pin::Model model;
  load_model(path, model);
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
  results.push_back({"regressor", time_op("regressor", [&](int k) {
                                            const State & s = pool[k];
                                            pin::computeJointTorqueRegressor(model, data, s.q, s.v, s.a);
                                            g_sink = data.jointTorqueRegressor(last, 0);
                                          }, n_calls, pool_size)});
  results.push_back({"minverse", time_op("minverse", [&](int k) {
                                           pin::computeMinverse(model, data, pool[k].q);
                                           g_sink = data.Minv(0, last);
                                         }, n_calls, pool_size)});

#ifdef __AVX2__
  const char * build = "native";
#else
  const char * build = "generic";
#endif
  std::printf(
    "{\"engine\": \"pinocchio %s\", \"build\": \"%s\", \"clock\": \"%s\", \"model\": \"%s\", "
    "\"nv\": %d, \"ns_per_call\": {",
    PINOCCHIO_VERSION, build, g_cpu_clock ? "thread-cpu" : "wall", json_escape(path).c_str(), nv);
  for (size_t i = 0; i < results.size(); ++i)
    std::printf("%s\"%s\": %.2f", i ? ", " : "", results[i].key, results[i].ns);
  std::printf("}}\n");
  return 0;
}
