// pinocchio_casadi.cpp -- Pinocchio's own code-generation route for `ctgen bench --pinocchio-casadi`:
// its algorithms templated on casadi::SX, run once on symbols, saved as CasADi functions that
// ctgen turns into C (gen/analysis/pinocchio_casadi.py) and times beside its own.
//
//   pinocchio_casadi MODEL.txt OUTDIR
//
// MODEL.txt is the text model_text.hpp reads (numbers and Pinocchio's joint type names only).
// Every function takes ctgen's joint vectors: a continuous joint's angle q enters Pinocchio's
// configuration as (cos q, sin q), the other joints' q directly. Written to OUTDIR, by
// casadi::Function::save (loaded by casadi.Function.load in Python, same CasADi version):
//   id.casadi     (q, dq, ddq) -> tau           rnea
//   M.casadi      (q) -> M                      crba, upper triangle mirrored (crba fills only it)
//   fd.casadi     (q, dq, tau) -> ddq           aba
//   N.casadi      (q, dq) -> N                  nonLinearEffects
//   ct_pd.casadi  (q, dq, qr, dqr, ddqr, kp, kv) -> tau = rnea(q, dq, ddqr + kv.*(dqr-dq) + kp.*(qr-q))
// The function names are fixed here: nothing from the model text becomes a name or code.
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "pinocchio/autodiff/casadi.hpp"  // before the algorithms (Pinocchio's rule)
#include "model_text.hpp"
#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/rnea.hpp"

namespace pin = pinocchio;
using SX = casadi::SX;
using ADModel = pin::ModelTpl<SX>;
using ADData = pin::DataTpl<SX>;

// An Eigen vector of SX entries from an nv x 1 symbol.
static ADModel::TangentVectorType tangent(const SX &x)
{
    ADModel::TangentVectorType out(x.size1());
    for (casadi_int i = 0; i < x.size1(); ++i) out[i] = x(i);
    return out;
}

// Pinocchio's configuration for ctgen's joint angles: (cos q, sin q) for a 2-entry joint.
static ADModel::ConfigVectorType configuration(const pin::Model &model, const SX &q)
{
    ADModel::ConfigVectorType out(model.nq);
    for (pin::JointIndex j = 1; j < (pin::JointIndex)model.njoints; ++j) {
        const int iq = model.joints[j].idx_q(), iv = model.joints[j].idx_v();
        if (model.joints[j].nq() == 2) {
            out[iq] = cos(q(iv));
            out[iq + 1] = sin(q(iv));
        } else {
            out[iq] = q(iv);
        }
    }
    return out;
}

template <typename Derived>
static SX to_sx(const Eigen::MatrixBase<Derived> &m)
{
    SX out(m.rows(), m.cols());
    pin::casadi::copy(m, out);
    return out;
}

static void save(const casadi::Function &f, const std::string &folder, const std::string &name)
{
    f.save(folder + "/" + name + ".casadi");
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        std::cerr << "usage: pinocchio_casadi MODEL.txt OUTDIR\n";
        return 2;
    }
    std::ifstream in(argv[1]);
    ctgen_model_text::ModelText text;
    try {
        text = ctgen_model_text::read_model_text(in);
    } catch (const std::exception &e) {
        std::cerr << "pinocchio_casadi: " << argv[1] << ": " << e.what() << "\n";
        return 2;
    }
    const pin::Model &model = text.model;
    const ADModel ad_model = model.cast<SX>();
    ADData data(ad_model);
    const casadi_int n = model.nv;
    const SX q = SX::sym("q", n), dq = SX::sym("dq", n), v3 = SX::sym("v3", n);
    const SX dqr = SX::sym("dqr", n), ddqr = SX::sym("ddqr", n), kp = SX::sym("kp", n), kv = SX::sym("kv", n);
    const std::string folder = argv[2];
    const ADModel::ConfigVectorType x = configuration(model, q);
    const ADModel::TangentVectorType v = tangent(dq), third = tangent(v3);

    pin::rnea(ad_model, data, x, v, third);
    save(casadi::Function("pinocchio_casadi_id", {q, dq, v3}, {to_sx(data.tau)}, {"q", "dq", "ddq"}, {"tau"}),
         folder, "id");

    pin::crba(ad_model, data, x);
    data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
    save(casadi::Function("pinocchio_casadi_M", {q}, {to_sx(data.M)}, {"q"}, {"M"}), folder, "M");

    pin::aba(ad_model, data, x, v, third);
    save(casadi::Function("pinocchio_casadi_fd", {q, dq, v3}, {to_sx(data.ddq)}, {"q", "dq", "tau"}, {"ddq"}),
         folder, "fd");

    pin::nonLinearEffects(ad_model, data, x, v);
    save(casadi::Function("pinocchio_casadi_N", {q, dq}, {to_sx(data.nle)}, {"q", "dq"}, {"N"}), folder, "N");

    // the computed-torque law: qr is the third input, as in ctgen's ct_pd
    const SX u = ddqr + kv * (dqr - dq) + kp * (v3 - q);
    pin::rnea(ad_model, data, x, v, tangent(u));
    save(casadi::Function("pinocchio_casadi_ct_pd", {q, dq, v3, dqr, ddqr, kp, kv}, {to_sx(data.tau)},
                          {"q", "dq", "qr", "dqr", "ddqr", "kp", "kv"}, {"tau"}),
         folder, "ct_pd");
    return 0;
}
