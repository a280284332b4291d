# The C ABI from C++ through the installed CMake package: configured with
#     cmake -S runtime/ffi/tests/cpp -B BUILD -DCMAKE_PREFIX_PATH=PREFIX
# against a prefix that runtime/ffi/install.sh wrote (precompute/cli/tests/ffi_c.rs does).
cmake_minimum_required(VERSION 3.16)
project(deepwarp_cpp_test LANGUAGES CXX)

find_package(deepwarp 0.1 REQUIRED CONFIG)

foreach(kind shared static)
  add_executable(step_${kind} step.cpp)
  target_compile_features(step_${kind} PRIVATE cxx_std_17)
  target_compile_options(step_${kind} PRIVATE -Wall -Wextra -Werror -pedantic)
endforeach()
target_link_libraries(step_shared PRIVATE deepwarp::deepwarp)
target_link_libraries(step_static PRIVATE deepwarp::deepwarp_static)
