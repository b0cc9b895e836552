# A C++ controller of two_puma through the C interface of its generated crate.
#   cargo xtask gen models/two_puma.toml --crate /path/to/two_puma_dynamics
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/path/to/two_puma_dynamics/cmake && cmake --build build
cmake_minimum_required(VERSION 3.13)
project(computed_torque CXX)

find_package(two_puma_dynamics 0.1 REQUIRED)
add_executable(computed_torque computed_torque.cpp)
target_link_libraries(computed_torque PRIVATE two_puma_dynamics::two_puma_dynamics)

set_target_properties(computed_torque PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_compile_options(computed_torque PRIVATE -Wall -Wextra -pedantic -Werror)
