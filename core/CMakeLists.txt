# Two libraries:
# - hairgraph_runtime: graphs, captures, the cache, plugin loading and runs. It links only
#   yaml-cpp, TBB and xxHash, so that `hairgraph run` starts in milliseconds: a no-op rerun
#   never needs the heavy image and grid libraries (OpenCV, OpenImageIO, OpenVDB pull in
#   about 250 shared libraries whose symbol binding alone took 0.3 s per process).
# - hairgraph_core: the data types and their file forms (images, grids, meshes, strands,
#   ...), on top of the runtime; what node plugins and tools link.
# Every other core/*.cpp that is not a *_test.cpp is part of hairgraph_core; every *_test.cpp
# is a test in core_test.
set(_runtime_src cache.cpp capture.cpp fs.cpp graph.cpp params.cpp plugin.cpp runner.cpp)
list(TRANSFORM _runtime_src PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
file(GLOB _core_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB _core_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(REMOVE_ITEM _core_src ${_core_tests} ${_runtime_src} "")

add_library(hairgraph_runtime SHARED ${_runtime_src})
target_include_directories(hairgraph_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                    ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(hairgraph_runtime PUBLIC yaml-cpp TBB::tbb Threads::Threads ${CMAKE_DL_LIBS}
                                        PRIVATE xxhash)

add_library(hairgraph_core SHARED ${_core_src})
target_link_libraries(hairgraph_core PUBLIC
  hairgraph_runtime ${OpenCV_LIBS} OpenImageIO::OpenImageIO OpenMeshCore OpenMeshTools
  OpenVDB::openvdb Eigen3::Eigen PRIVATE xxhash)
target_include_directories(hairgraph_core PUBLIC ${OpenCV_INCLUDE_DIRS})
# GCC 12 reports -Wmaybe-uninitialized inside OpenMesh (PropertyT<Vec3d>::push_back of an
# uninitialised VectorT) and Eigen wherever they are inlined; pragmas cannot reach those
# locations, so the false positive is silenced for everyone using the core types.
target_compile_options(hairgraph_core PUBLIC -Wno-maybe-uninitialized)
# Eigen types cross library boundaries: keep one alignment ABI everywhere.
target_compile_definitions(hairgraph_core PUBLIC _USE_MATH_DEFINES)

if(_core_tests)
  add_executable(core_test ${_core_tests})
  target_link_libraries(core_test PRIVATE hairgraph_core GTest::gtest_main)
  gtest_discover_tests(core_test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS core)
endif()
