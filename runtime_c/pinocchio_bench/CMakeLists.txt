# Pinocchio's C++ rnea and crba timed on a model written by ctgen (ctgen bench).
# Built against the headers and libraries of the `pin` wheel through its CMake config:
#   cmake -S . -B BUILD -DCMAKE_PREFIX_PATH=<site-packages>/cmeel.prefix -DCMAKE_BUILD_TYPE=Release
cmake_minimum_required(VERSION 3.16)
project(ctgen_pinocchio_bench CXX)
find_package(pinocchio REQUIRED CONFIG)
add_executable(pinocchio_bench pinocchio_bench.cpp)
target_link_libraries(pinocchio_bench PRIVATE pinocchio::pinocchio)
# The wheel's headers are preprocessed for these limits (see shared/notes/pinocchio-wheel.md).
target_compile_definitions(pinocchio_bench PRIVATE BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30
                           BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS BOOST_FUSION_INVOKE_MAX_ARITY=12)
target_compile_options(pinocchio_bench PRIVATE -O3)
set_target_properties(pinocchio_bench PROPERTIES BUILD_RPATH "${pinocchio_DIR}/../../")
