// model_text.hpp -- read the model ctgen writes as text (gen/analysis/pinocchio_reference.py,
// write_model_text) into a Pinocchio model, joint by joint with Pinocchio's own joint types, so
// the C++ model is the Python one exactly. Shared by pinocchio_bench and pinocchio_casadi.
//   line 1: njoints gx gy gz
//   per joint: type ax ay az  R(9, row-major) p(3)  mass cx cy cz  I(9)  armature
// then "frame PARENT R(9, row-major) p(3)": the tip frame on joint PARENT (1-based),
// then one line with q (nq values), v, a (nv values each).
// The text carries numbers and Pinocchio's joint type names only: an unknown type is an error.
#ifndef CTGEN_PINOCCHIO_MODEL_TEXT_HPP
#define CTGEN_PINOCCHIO_MODEL_TEXT_HPP

#include <istream>
#include <stdexcept>
#include <string>

#include "pinocchio/multibody.hpp"

namespace ctgen_model_text {

namespace pin = pinocchio;

struct ModelText {
    pin::Model model;
    pin::FrameIndex tip = 0;
    Eigen::VectorXd q, v, a;  // the state of the last line
};

inline pin::JointIndex add_joint(pin::Model &model, pin::JointIndex parent, const std::string &type,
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
    throw std::runtime_error("unsupported joint type " + type);
}

// The model, its tip frame and the state; throws std::runtime_error on malformed text.
inline ModelText read_model_text(std::istream &in)
{
    ModelText out;
    pin::Model &model = out.model;
    int njoints = 0;
    Eigen::Vector3d gravity;
    in >> njoints >> gravity[0] >> gravity[1] >> gravity[2];
    if (!in || njoints < 1) throw std::runtime_error("expected the joint count and gravity");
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
        if (!in) throw std::runtime_error("cannot read joint " + std::to_string(i + 1));
        parent = add_joint(model, parent, type, axis, pin::SE3(R, p), "j" + std::to_string(i));
        model.appendBodyToJoint(parent, pin::Inertia(mass, com, I), pin::SE3::Identity());
    }
    model.armature = armature;
    model.gravity.linear(gravity);
    std::string tag;
    int frame_parent = 0;
    Eigen::Matrix3d frame_R;
    Eigen::Vector3d frame_p;
    in >> tag >> frame_parent;
    for (int k = 0; k < 9; ++k) in >> frame_R(k / 3, k % 3);
    in >> frame_p[0] >> frame_p[1] >> frame_p[2];
    if (!in || tag != "frame" || frame_parent < 0 || frame_parent > njoints)
        throw std::runtime_error("expected the tip frame line");
    out.tip = model.addFrame(pin::Frame("tip", (pin::JointIndex)frame_parent, pin::SE3(frame_R, frame_p),
                                        pin::OP_FRAME));
    out.q.resize(model.nq);
    out.v.resize(model.nv);
    out.a.resize(model.nv);
    for (int k = 0; k < model.nq; ++k) in >> out.q[k];
    for (int k = 0; k < model.nv; ++k) in >> out.v[k];
    for (int k = 0; k < model.nv; ++k) in >> out.a[k];
    if (!in) throw std::runtime_error("cannot read the state line");
    return out;
}

}  // namespace ctgen_model_text

#endif
