// Pinocchio's side of `cargo xtask bench`: the same model as our generated code, built from the
// description the xtask writes (one record per line), timed with the same method as
// generated/benches/side_by_side.rs: batches of calls cycling through 16 states, the median over
// repetitions of the time per call.
//
//   pinocchio_bench MODEL.txt chain|freeflyer
//
// Prints "name nanoseconds" lines: crba, nle, crba_nle, aba, rnea, rnea_derivatives,
// aba_derivatives, and for the model's named frames frame_poses (forwardKinematics +
// updateFramePlacements), frame_jacobians (computeFrameJacobian per frame), frame_kinematics
// (forwardKinematics with qdd = 0 + updateFramePlacements + computeJointJacobians +
// getFrameJacobian and getFrameClassicalAcceleration per frame) and com_jacobian
// (jacobianCenterOfMass).

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/constrained-dynamics.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>

#ifdef TWO_PUMA_C_ABI
#include "two_puma.h"
#endif

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace pinocchio;

static Eigen::Matrix3d read_matrix(std::istream& in) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) in >> m(i, j);
  return m;
}

static Eigen::Vector3d read_vector(std::istream& in) {
  Eigen::Vector3d v;
  in >> v[0] >> v[1] >> v[2];
  return v;
}

static JointModel axis_joint(const std::string& kind, const Eigen::Vector3d& axis) {
  if (kind.rfind("helical:", 0) == 0) {
    const double pitch = std::stod(kind.substr(8));
    return JointModel(JointModelHelicalUnaligned(axis, pitch));
  }
  const bool revolute = kind == "revolute";
  if (axis.isApprox(Eigen::Vector3d::UnitX())) return revolute ? JointModel(JointModelRX()) : JointModel(JointModelPX());
  if (axis.isApprox(Eigen::Vector3d::UnitY())) return revolute ? JointModel(JointModelRY()) : JointModel(JointModelPY());
  if (axis.isApprox(Eigen::Vector3d::UnitZ())) return revolute ? JointModel(JointModelRZ()) : JointModel(JointModelPZ());
  return revolute ? JointModel(JointModelRevoluteUnaligned(axis)) : JointModel(JointModelPrismaticUnaligned(axis));
}

// Records: "gravity gx gy gz", "platform mass I(9) euler", "arm mount(3) R(9) carrier" (the
// mount on the link of the carrier-th joint record, or on the platform for -1),
// "joint parent kind axis(3) origin(3) R(9) mass com(3) I(9)" (hanging from the parent-th joint
// record's link, or from its arm's mount for -1), "frame k position(3) R(9)" (on the k-th joint
// record's link, or on the platform for k = -1).
static Model build(const std::string& path, bool freeflyer, std::vector<FrameIndex>& frames) {
  Model model;
  std::vector<JointIndex> joints;
  std::ifstream file(path);
  std::string line;
  JointIndex base = 0, mount_joint = 0;
  SE3 mount = SE3::Identity();
  while (std::getline(file, line)) {
    std::istringstream in(line);
    std::string record;
    in >> record;
    if (record == "gravity") {
      model.gravity.linear(read_vector(in));
    } else if (record == "platform") {
      double mass;
      in >> mass;
      Eigen::Matrix3d inertia = read_matrix(in);
      std::string euler;
      in >> euler;
      if (freeflyer) {
        base = model.addJoint(0, JointModelFreeFlyer(), SE3::Identity(), "base");
      } else {
        JointIndex j = 0;
        const char* prismatic[] = {"x", "y", "z"};
        for (int k = 0; k < 3; ++k) {
          Eigen::Vector3d axis = Eigen::Vector3d::Zero();
          axis[k] = 1.0;
          j = model.addJoint(j, axis_joint("prismatic", axis), SE3::Identity(), std::string("base_p") + prismatic[k]);
        }
        for (char c : euler) {
          Eigen::Vector3d axis = Eigen::Vector3d::Zero();
          axis[c - 'x'] = 1.0;
          j = model.addJoint(j, axis_joint("revolute", axis), SE3::Identity(), std::string("base_r") + c);
        }
        base = j;
      }
      model.appendBodyToJoint(base, Inertia(mass, Eigen::Vector3d::Zero(), inertia), SE3::Identity());
    } else if (record == "arm") {
      Eigen::Vector3d offset = read_vector(in);
      Eigen::Matrix3d rotation = read_matrix(in);
      int carrier;
      in >> carrier;
      mount_joint = carrier < 0 ? base : joints.at(carrier);
      mount = SE3(rotation, offset);
    } else if (record == "joint") {
      int up;
      std::string kind;
      in >> up >> kind;
      Eigen::Vector3d axis = read_vector(in);
      Eigen::Vector3d origin = read_vector(in);
      Eigen::Matrix3d rotation = read_matrix(in);
      double mass;
      in >> mass;
      Eigen::Vector3d com = read_vector(in);
      Eigen::Matrix3d inertia = read_matrix(in);
      const JointIndex parent = up < 0 ? mount_joint : joints.at(up);
      const SE3 placement = up < 0 ? mount * SE3(rotation, origin) : SE3(rotation, origin);
      JointIndex j = model.addJoint(parent, axis_joint(kind, axis), placement, "j" + std::to_string(model.njoints));
      model.appendBodyToJoint(j, Inertia(mass, com, inertia), SE3::Identity());
      joints.push_back(j);
    } else if (record == "frame") {
      int k;
      in >> k;
      Eigen::Vector3d position = read_vector(in);
      Eigen::Matrix3d rotation = read_matrix(in);
      JointIndex on = k < 0 ? base : joints.at(k);
      frames.push_back(model.addFrame(Frame("f" + std::to_string(frames.size()), on, SE3(rotation, position), OP_FRAME)));
    } else if (record == "payload") {
      int k;
      double mass;
      in >> k >> mass;
      Eigen::Vector3d com = read_vector(in);
      Eigen::Matrix3d inertia = read_matrix(in);
      const Frame& frame = model.frames[frames.at(k)];
      model.appendBodyToJoint(frame.parentJoint, Inertia(mass, com, inertia), frame.placement);
    }
  }
  return model;
}

template <typename F>
static double median_ns(F&& f) {
  const int batch = 2000, repetitions = 41;
  for (int i = 0; i < batch; ++i) f(i);  // warm up
  std::vector<double> times;
  for (int r = 0; r < repetitions; ++r) {
    auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < batch; ++i) f(i);
    auto stop = std::chrono::steady_clock::now();
    times.push_back(std::chrono::duration<double, std::nano>(stop - start).count() / batch);
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s MODEL.txt chain|freeflyer\n", argv[0]);
    return 2;
  }
  const bool freeflyer = std::string(argv[2]) == "freeflyer";
  std::vector<FrameIndex> frames;
  Model model = build(argv[1], freeflyer, frames);
  Data data(model);
  // What was built, for a reader to hold against the model file (the coordinates and the mass).
  std::fprintf(stderr, "%s: nv = %d, total mass %.6f kg\n", argv[1], model.nv, computeTotalMass(model));
  const int states = 16;
  std::vector<Eigen::VectorXd> q(states), v(states), a(states), tau(states);
  for (int k = 0; k < states; ++k) {
    q[k] = neutral(model);
    for (int i = 0; i < model.nq; ++i) q[k][i] += 0.3 * std::sin(k + i) + (i == 2 ? 0.55 : 0.0);
    if (freeflyer) q[k].segment<4>(3).normalize();
    v[k] = Eigen::VectorXd::Zero(model.nv);
    a[k] = Eigen::VectorXd::Zero(model.nv);
    tau[k] = Eigen::VectorXd::Constant(model.nv, 10.0);
    for (int i = 0; i < model.nv; ++i) {
      v[k][i] = std::cos(0.7 * k + i);
      a[k][i] = 0.5;
    }
  }
  double sink = 0.0;
  auto report = [&](const char* name, double ns) { std::printf("%s %.1f\n", name, ns); };
  report("crba", median_ns([&](int i) { crba(model, data, q[i % states]); sink += data.M(0, 0); }));
  report("nle", median_ns([&](int i) { nonLinearEffects(model, data, q[i % states], v[i % states]); sink += data.nle[0]; }));
  report("crba_nle", median_ns([&](int i) {
    crba(model, data, q[i % states]);
    nonLinearEffects(model, data, q[i % states], v[i % states]);
    sink += data.M(0, 0) + data.nle[0];
  }));
  report("aba", median_ns([&](int i) { aba(model, data, q[i % states], v[i % states], tau[i % states]); sink += data.ddq[0]; }));
  report("rnea", median_ns([&](int i) { rnea(model, data, q[i % states], v[i % states], a[i % states]); sink += data.tau[0]; }));
  report("rnea_derivatives", median_ns([&](int i) {
    computeRNEADerivatives(model, data, q[i % states], v[i % states], a[i % states]);
    sink += data.dtau_dq(0, 0) + data.dtau_dv(0, 0) + data.M(0, 0);
  }));
  report("aba_derivatives", median_ns([&](int i) {
    computeABADerivatives(model, data, q[i % states], v[i % states], tau[i % states]);
    sink += data.ddq_dq(0, 0) + data.ddq_dv(0, 0) + data.Minv(0, 0);
  }));
  // The frame rows need a frame (the scaling study's family has none).
  if (!frames.empty()) {
    Data::Matrix6x J = Data::Matrix6x::Zero(6, model.nv);
    report("frame_poses", median_ns([&](int i) {
      forwardKinematics(model, data, q[i % states]);
      updateFramePlacements(model, data);
      sink += data.oMf[frames.back()].translation()[0];
    }));
    report("frame_jacobians", median_ns([&](int i) {
      for (FrameIndex f : frames) {
        computeFrameJacobian(model, data, q[i % states], f, LOCAL_WORLD_ALIGNED, J);
        sink += J(0, 0);
      }
    }));
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nv);
    report("frame_kinematics", median_ns([&](int i) {
      forwardKinematics(model, data, q[i % states], v[i % states], zero);
      updateFramePlacements(model, data);
      computeJointJacobians(model, data);
      for (FrameIndex f : frames) {
        J.setZero();
        getFrameJacobian(model, data, f, LOCAL_WORLD_ALIGNED, J);
        Motion a = getFrameClassicalAcceleration(model, data, f, LOCAL_WORLD_ALIGNED);
        sink += J(0, 0) + a.linear()[0] + data.oMf[f].translation()[0];
      }
    }));
  }
  report("regressor", median_ns([&](int i) {
    computeJointTorqueRegressor(model, data, q[i % states], v[i % states], a[i % states]);
    sink += data.jointTorqueRegressor(0, 0);
  }));
  report("com_jacobian", median_ns([&](int i) {
    jacobianCenterOfMass(model, data, q[i % states]);
    sink += data.Jcom(0, 0) + data.com[0][0];
  }));
  if (frames.size() >= 2) {
    // A weld between the first two frames: a loop-closure 6-D constraint, as the runtime's.
    const Frame& fa = model.frames[frames[0]];
    const Frame& fb = model.frames[frames[1]];
    std::vector<RigidConstraintModel> models;
    models.push_back(RigidConstraintModel(CONTACT_6D, model, fa.parentJoint, fa.placement, fb.parentJoint, fb.placement, LOCAL));
    std::vector<RigidConstraintData> datas;
    datas.push_back(RigidConstraintData(models[0]));
    initConstraintDynamics(model, data, models, datas);
    report("constraint_dynamics", median_ns([&](int i) {
      constraintDynamics(model, data, q[i % states], v[i % states], tau[i % states], models, datas);
      sink += data.ddq[0];
    }));
  }
#ifdef TWO_PUMA_C_ABI
  // Our generated functions through their C interface, in the same binary and the same loop
  // (built with -DTWO_PUMA_C_ABI against two_puma's static library): what a C++ user calls.
  // The states are the chain's (ours are exactly its q and v), whichever base Pinocchio has.
  {
    constexpr int n = TWO_PUMA_DOF;
    std::vector<std::vector<double>> oq(states, std::vector<double>(n)), ov = oq, oa = oq, ot = oq;
    for (int k = 0; k < states; ++k) {
      for (int i = 0; i < n; ++i) {
        oq[k][i] = 0.3 * std::sin(k + i) + (i == 2 ? 0.55 : 0.0);
        ov[k][i] = std::cos(0.7 * k + i);
        oa[k][i] = 0.5;
        ot[k][i] = 10.0;
      }
    }
    two_puma_params p;
    two_puma_params_default(&p);
    const double road[TWO_PUMA_CORNERS] = {0.0};
    std::vector<double> h(n * n), c(n), g(n), out(n);
    report("c_dynamics_terms", median_ns([&](int i) {
      two_puma_dynamics_terms(&p, oq[i % states].data(), ov[i % states].data(), road, road, h.data(), c.data(), g.data());
      sink += h[0] + c[0] + g[0];
    }));
    report("c_forward_dynamics", median_ns([&](int i) {
      two_puma_forward_dynamics(&p, oq[i % states].data(), ov[i % states].data(), ot[i % states].data(), road, road, out.data());
      sink += out[0];
    }));
    report("c_inverse_dynamics", median_ns([&](int i) {
      two_puma_inverse_dynamics(&p, oq[i % states].data(), ov[i % states].data(), oa[i % states].data(), road, road, out.data());
      sink += out[0];
    }));
  }
#endif
  std::fprintf(stderr, "nq = %d, nv = %d, checksum %g\n", model.nq, model.nv, sink);
  return 0;
}
