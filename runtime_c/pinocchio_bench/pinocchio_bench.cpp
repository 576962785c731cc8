// pinocchio_bench.cpp -- Pinocchio's C++ rnea and crba, timed like ctgen_bench times the
// generated functions (best of 5 repetitions of `calls` calls at one state).
//
// The model comes from ctgen as text (gen/pinocchio_reference.py, write_model_text), joint by
// joint with Pinocchio's own joint types, so the C++ model is the Python one exactly:
//   line 1: njoints gx gy gz
//   per joint: type ax ay az  R(9, row-major) p(3)  mass cx cy cz  I(9)  armature
// then "frame PARENT R(9, row-major) p(3)": the tip frame on joint PARENT (1-based),
// then one line with q (nq values), v, a (nv values each).
// Output: "pinocchio_rnea,ns,calls", "pinocchio_regressor,ns,calls" (computeJointTorqueRegressor),
// "pinocchio_crba,ns,calls", "pinocchio_rnea_tau0,value,0",
// "pinocchio_fk_J,ns,calls" (computeJointJacobians + updateFramePlacements + getFrameJacobian
// LOCAL_WORLD_ALIGNED: the tip's pose and Jacobian) and "pinocchio_J00,value,0".
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include "pinocchio/multibody.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/regressor.hpp"
#include "pinocchio/algorithm/rnea.hpp"

namespace pin = pinocchio;

static pin::JointIndex add_joint(pin::Model &model, pin::JointIndex parent, const std::string &type,
                                 const Eigen::Vector3d &axis, const pin::SE3 &placement,
                                 const std::string &name)
{
    if (type == "JointModelRX") return model.addJoint(parent, pin::JointModelRX(), placement, name);
    if (type == "JointModelRY") return model.addJoint(parent, pin::JointModelRY(), placement, name);
    if (type == "JointModelRZ") return model.addJoint(parent, pin::JointModelRZ(), placement, name);
    if (type == "JointModelPX") return model.addJoint(parent, pin::JointModelPX(), placement, name);
    if (type == "JointModelPY") return model.addJoint(parent, pin::JointModelPY(), placement, name);
    if (type == "JointModelPZ") return model.addJoint(parent, pin::JointModelPZ(), placement, name);
    if (type == "JointModelRUBX") return model.addJoint(parent, pin::JointModelRUBX(), placement, name);
    if (type == "JointModelRUBY") return model.addJoint(parent, pin::JointModelRUBY(), placement, name);
    if (type == "JointModelRUBZ") return model.addJoint(parent, pin::JointModelRUBZ(), placement, name);
    if (type == "JointModelRevoluteUnaligned")
        return model.addJoint(parent, pin::JointModelRevoluteUnaligned(axis), placement, name);
    if (type == "JointModelPrismaticUnaligned")
        return model.addJoint(parent, pin::JointModelPrismaticUnaligned(axis), placement, name);
    std::cerr << "pinocchio_bench: unsupported joint type " << type << "\n";
    std::exit(2);
}

template <typename F>
static double best_ns(F f, long calls)
{
    double best = 1e300;
    for (int r = 0; r < 5; ++r) {
        auto start = std::chrono::steady_clock::now();
        for (long k = 0; k < calls; ++k) f();
        double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count();
        if (ns / (double)calls < best) best = ns / (double)calls;
    }
    return best;
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        std::cerr << "usage: pinocchio_bench MODEL.txt CALLS\n";
        return 2;
    }
    std::ifstream in(argv[1]);
    long calls = std::atol(argv[2]);
    int njoints;
    Eigen::Vector3d gravity;
    in >> njoints >> gravity[0] >> gravity[1] >> gravity[2];
    pin::Model model;
    Eigen::VectorXd armature(njoints);
    pin::JointIndex parent = 0;
    for (int i = 0; i < njoints; ++i) {
        std::string type;
        Eigen::Vector3d axis, p, com;
        Eigen::Matrix3d R, I;
        double mass;
        in >> type >> axis[0] >> axis[1] >> axis[2];
        for (int k = 0; k < 9; ++k) in >> R(k / 3, k % 3);
        in >> p[0] >> p[1] >> p[2] >> mass >> com[0] >> com[1] >> com[2];
        for (int k = 0; k < 9; ++k) in >> I(k / 3, k % 3);
        in >> armature[i];
        parent = add_joint(model, parent, type, axis, pin::SE3(R, p), "j" + std::to_string(i));
        model.appendBodyToJoint(parent, pin::Inertia(mass, com, I), pin::SE3::Identity());
    }
    model.armature = armature;
    model.gravity.linear(gravity);
    std::string tag;
    int frame_parent;
    Eigen::Matrix3d frame_R;
    Eigen::Vector3d frame_p;
    in >> tag >> frame_parent;
    for (int k = 0; k < 9; ++k) in >> frame_R(k / 3, k % 3);
    in >> frame_p[0] >> frame_p[1] >> frame_p[2];
    if (tag != "frame") {
        std::cerr << "pinocchio_bench: expected the tip frame line\n";
        return 2;
    }
    const pin::FrameIndex tip = model.addFrame(pin::Frame("tip", (pin::JointIndex)frame_parent,
                                                          pin::SE3(frame_R, frame_p), pin::OP_FRAME));
    Eigen::VectorXd q(model.nq), v(model.nv), a(model.nv);
    for (int k = 0; k < model.nq; ++k) in >> q[k];
    for (int k = 0; k < model.nv; ++k) in >> v[k];
    for (int k = 0; k < model.nv; ++k) in >> a[k];
    if (!in) {
        std::cerr << "pinocchio_bench: cannot read " << argv[1] << "\n";
        return 2;
    }
    pin::Data data(model);
    volatile double sink = 0;
    double rnea = best_ns([&] { sink = sink + pin::rnea(model, data, q, v, a)[0]; }, calls);
    double crba = best_ns([&] { sink = sink + pin::crba(model, data, q)(0, 0); }, calls);
    pin::Data::Matrix6x J(6, model.nv);
    J.setZero();
    double fk_J = best_ns([&] {
        pin::computeJointJacobians(model, data, q);
        pin::updateFramePlacements(model, data);
        pin::getFrameJacobian(model, data, tip, pin::LOCAL_WORLD_ALIGNED, J);
        sink = sink + J(0, 0) + data.oMf[tip].translation()[0];
    }, calls);
    double regressor = best_ns(
        [&] { sink = sink + pin::computeJointTorqueRegressor(model, data, q, v, a)(0, 0); }, calls);
    std::cout << "pinocchio_rnea," << rnea << "," << calls << "\n";
    std::cout << "pinocchio_regressor," << regressor << "," << calls << "\n";
    std::cout << "pinocchio_crba," << crba << "," << calls << "\n";
    std::cout.precision(17);
    std::cout << "pinocchio_rnea_tau0," << pin::rnea(model, data, q, v, a)[0] << ",0\n";
    std::cout << "pinocchio_fk_J," << fk_J << "," << calls << "\n";
    std::cout << "pinocchio_J00," << J(0, 0) << ",0\n";
    return 0;
}
