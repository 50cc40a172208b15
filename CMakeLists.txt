cmake_minimum_required(VERSION 3.20)
project(hairgraph VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Everything a user runs lands in build/bin, plugins in build/lib/hairgraph/plugins.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(HAIRGRAPH_PLUGIN_DIR ${CMAKE_BINARY_DIR}/lib/hairgraph/plugins)
set(HAIRGRAPH_DATA_DIR ${CMAKE_BINARY_DIR}/share/hairgraph)
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)
set(CMAKE_BUILD_RPATH "${CMAKE_BINARY_DIR}/lib")

add_compile_options(-Wall -Wextra)

list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB ${CMAKE_SOURCE_DIR}/cmake)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(OpenImageIO REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(Boost REQUIRED COMPONENTS iostreams)
find_package(OpenVDB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(TBB REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)

enable_testing()
include(GoogleTest)
include(HairgraphNode)

# Where the sources know the shared assets and samples are.
get_filename_component(HAIRGRAPH_SHARED_DIR ${CMAKE_SOURCE_DIR}/../shared ABSOLUTE)
# They go in a generated header rather than on every command line, so that a compiler cache
# (ccache with CCACHE_BASEDIR) shares objects between checkouts in different folders.
configure_file(core/paths.h.in ${CMAKE_BINARY_DIR}/generated/hairgraph/paths.h @ONLY)

add_subdirectory(core)

# The build tree is a CMake package, so that node plugins can be built outside it
# (docs/plugins.md): find_package(hairgraph) with -Dhairgraph_DIR=<this build folder>.
export(TARGETS hairgraph_runtime hairgraph_core NAMESPACE hairgraph::
       FILE ${CMAKE_BINARY_DIR}/hairgraphTargets.cmake)
configure_file(cmake/hairgraphConfig.cmake.in ${CMAKE_BINARY_DIR}/hairgraphConfig.cmake @ONLY)

# Every folder under nodes/ with a CMakeLists.txt is a node plugin.
file(GLOB _node_dirs LIST_DIRECTORIES true ${CMAKE_SOURCE_DIR}/nodes/*)
list(SORT _node_dirs)
foreach(_d ${_node_dirs})
  if(EXISTS ${_d}/CMakeLists.txt)
    add_subdirectory(${_d})
  endif()
endforeach()

foreach(_d tools tests bench docs/examples)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${_d}/CMakeLists.txt)
    add_subdirectory(${_d})
  endif()
endforeach()
