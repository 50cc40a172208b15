# hairgraph_core: the data types, their file forms, and the runtime (graphs, cache, runner).
# Every core/*.cpp that is not a *_test.cpp is part of the library; every *_test.cpp is a
# test in core_test.
file(GLOB _core_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB _core_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(REMOVE_ITEM _core_src ${_core_tests} "")

add_library(hairgraph_core SHARED ${_core_src})
target_include_directories(hairgraph_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                 ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(hairgraph_core PUBLIC
  ${OpenCV_LIBS} OpenImageIO::OpenImageIO OpenMeshCore OpenMeshTools OpenVDB::openvdb
  Eigen3::Eigen TBB::tbb yaml-cpp Threads::Threads ${CMAKE_DL_LIBS}
  PRIVATE xxhash)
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
