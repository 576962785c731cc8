# Pinocchio templated on casadi::SX, writing its rnea, crba, aba, nonLinearEffects and an
# rnea-based computed-torque law as CasADi functions (ctgen bench --pinocchio-casadi).
# Built against the `pin` wheel's CMake config and the `casadi` wheel's headers and library:
#   cmake -S . -B BUILD -DCMAKE_PREFIX_PATH=<site-packages>/cmeel.prefix -DCASADI_DIR=<site-packages>/casadi
# The program only builds graphs once per model, so it is compiled at -O0: Pinocchio's templates
# on casadi::SX take minutes and GBs to compile, and optimising them would add to both.
cmake_minimum_required(VERSION 3.16)
project(ctgen_pinocchio_casadi CXX)
find_package(pinocchio REQUIRED CONFIG)
set(CASADI_DIR "" CACHE PATH "the casadi wheel's package folder (include/, libcasadi.so)")
add_executable(pinocchio_casadi pinocchio_casadi.cpp)
target_include_directories(pinocchio_casadi PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../pinocchio_bench
                           ${CASADI_DIR}/include)
target_link_directories(pinocchio_casadi PRIVATE ${CASADI_DIR})
target_link_libraries(pinocchio_casadi PRIVATE pinocchio::pinocchio casadi)
# The wheel's headers are preprocessed for these limits (see shared/notes/pinocchio-wheel.md).
target_compile_definitions(pinocchio_casadi PRIVATE BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30
                           BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS BOOST_FUSION_INVOKE_MAX_ARITY=12)
target_compile_options(pinocchio_casadi PRIVATE -O0)
set_target_properties(pinocchio_casadi PROPERTIES BUILD_RPATH "${pinocchio_DIR}/../../;${CASADI_DIR}")
