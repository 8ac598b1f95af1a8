# A project outside bipedmc that uses its installed CMake package (tests/install_test.sh):
# find_package(bipedmc) and one closed-loop simulation through bipedmc::sim (the study read by
# bipedmc::io).
cmake_minimum_required(VERSION 3.20)
project(bipedmc_install_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(bipedmc 0.1 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE bipedmc::sim bipedmc::io)
