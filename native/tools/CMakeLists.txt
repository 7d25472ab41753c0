# Developer tools for authoring test fixtures.  Not part of the default build:
#  - from the top-level project: configure with -DPOLYPIPE_BUILD_TOOLS=ON
#  - stand-alone: cmake -S native/tools -B build-tools && cmake --build build-tools
cmake_minimum_required(VERSION 3.18)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(PolyPipeTools LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
  endif()
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  find_package(CGAL REQUIRED)
endif()

add_executable(suggest_skeleton suggest_skeleton.cpp)
target_link_libraries(suggest_skeleton PRIVATE CGAL::CGAL Eigen3::Eigen)
target_compile_definitions(suggest_skeleton PRIVATE CGAL_EIGEN3_ENABLED)
