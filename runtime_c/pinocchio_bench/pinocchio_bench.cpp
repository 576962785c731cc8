// pinocchio_bench.cpp -- Pinocchio's C++ rnea, crba, regressor, tip kinematics and the
// derivatives of rnea and aba, timed like ctgen_bench times the generated functions (best of 5
// repetitions of `calls` calls at one state).
//
// The model comes from ctgen as text (model_text.hpp, written by
// gen/analysis/pinocchio_reference.py, write_model_text): Pinocchio's own joint types, so the
// C++ model is the Python one exactly, and one state q, v, a.
// Output: "pinocchio_rnea,ns,calls", "pinocchio_regressor,ns,calls" (computeJointTorqueRegressor),
// "pinocchio_crba,ns,calls", "pinocchio_rnea_tau0,value,0",
// "pinocchio_fk_J,ns,calls" (computeJointJacobians + updateFramePlacements + getFrameJacobian
// LOCAL_WORLD_ALIGNED: the tip's pose and Jacobian) and "pinocchio_J00,value,0";
// then "pinocchio_rnea_derivatives,ns,calls" (computeRNEADerivatives at q, v, a: dtau_dq, dtau_dv
// and M), "pinocchio_aba_derivatives,ns,calls" (computeABADerivatives at q, v and tau = rnea(q, v, a),
// so ddq = a: ddq_dq, ddq_dv and Minv) and their dq partials, "value,pinocchio_dtau_dq,v1 v2 ..."
// and "value,pinocchio_ddq_dq,v1 v2 ..." (column-major, as ctgen_bench prints an output).
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include "model_text.hpp"
#include "pinocchio/algorithm/aba-derivatives.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/regressor.hpp"
#include "pinocchio/algorithm/rnea-derivatives.hpp"
#include "pinocchio/algorithm/rnea.hpp"

namespace pin = pinocchio;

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

// "value,NAME,v1 v2 ...": the matrix column-major, as ctgen_bench prints its outputs.
static void print_values(const char *name, const Eigen::MatrixXd &m)
{
    std::cout << "value," << name << ",";
    for (Eigen::Index k = 0; k < m.size(); ++k) std::cout << (k ? " " : "") << m.data()[k];
    std::cout << "\n";
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        std::cerr << "usage: pinocchio_bench MODEL.txt CALLS\n";
        return 2;
    }
    std::ifstream in(argv[1]);
    long calls = std::atol(argv[2]);
    ctgen_model_text::ModelText text;
    try {
        text = ctgen_model_text::read_model_text(in);
    } catch (const std::exception &e) {
        std::cerr << "pinocchio_bench: " << argv[1] << ": " << e.what() << "\n";
        return 2;
    }
    const pin::Model &model = text.model;
    const pin::FrameIndex tip = text.tip;
    const Eigen::VectorXd &q = text.q, &v = text.v, &a = text.a;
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
    std::cout.precision(6);
    double rnea_derivatives = best_ns([&] {
        pin::computeRNEADerivatives(model, data, q, v, a);
        sink = sink + data.dtau_dq(0, 0);
    }, calls);
    const Eigen::MatrixXd dtau_dq = data.dtau_dq;
    const Eigen::VectorXd tau = pin::rnea(model, data, q, v, a);
    double aba_derivatives = best_ns([&] {
        pin::computeABADerivatives(model, data, q, v, tau);
        sink = sink + data.ddq_dq(0, 0);
    }, calls);
    const Eigen::MatrixXd ddq_dq = data.ddq_dq;
    std::cout << "pinocchio_rnea_derivatives," << rnea_derivatives << "," << calls << "\n";
    std::cout << "pinocchio_aba_derivatives," << aba_derivatives << "," << calls << "\n";
    std::cout.precision(17);
    print_values("pinocchio_dtau_dq", dtau_dq);
    print_values("pinocchio_ddq_dq", ddq_dq);
    return 0;
}
