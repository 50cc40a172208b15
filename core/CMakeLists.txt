# Two libraries:
# - hairgraph_runtime: graphs, captures, the cache, plugin loading and runs. It links only
#   yaml-cpp, TBB and xxHash, so that `hairgraph run` starts in milliseconds: a no-op rerun
#   never needs the heavy image and grid libraries (OpenCV, OpenImageIO, OpenVDB pull in
#   about 250 shared libraries whose symbol binding alone took 0.3 s per process).
# - hairgraph_core: the data types and their file forms (images, grids, meshes, strands,
#   ...), on top of the runtime; what node plugins and tools link. It reads and writes 8-bit
#   PNG, JPEG and EXR itself (libpng, libjpeg, OpenEXR).
# - hairgraph_oiio: every other image format through OpenImageIO, and hairgraph_vdb: grid
#   files through OpenVDB; modules core loads with dlopen on the first such file
#   (core_module.h). Linked into core, OpenImageIO made each plugin process bind its ~260
#   shared libraries (0.2-0.4 s before the first node could start), and OpenVDB's 60 k
#   relocations cost ~0.1 s in plugins that never touch a grid (segment, orient2d, ...).
# Every other core/*.cpp that is not a *_test.cpp is part of hairgraph_core; every *_test.cpp
# is a test in core_test.
set(_runtime_src cache.cpp capture.cpp fs.cpp graph.cpp params.cpp plugin.cpp runner.cpp)
list(TRANSFORM _runtime_src PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
file(GLOB _core_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
file(GLOB _core_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(REMOVE_ITEM _core_src ${_core_tests} ${_runtime_src} ${CMAKE_CURRENT_SOURCE_DIR}/oiio_module.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/vdb_module.cpp "")

add_library(hairgraph_runtime SHARED ${_runtime_src})
target_include_directories(hairgraph_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                    ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(hairgraph_runtime PUBLIC yaml-cpp TBB::tbb Threads::Threads ${CMAKE_DL_LIBS}
                                        PRIVATE xxhash)

add_library(hairgraph_oiio SHARED oiio_module.cpp)
target_link_libraries(hairgraph_oiio PRIVATE OpenImageIO::OpenImageIO opencv_core opencv_imgproc)
target_include_directories(hairgraph_oiio PRIVATE ${OpenCV_INCLUDE_DIRS})
set_target_properties(hairgraph_oiio PROPERTIES CXX_VISIBILITY_PRESET hidden
                                                VISIBILITY_INLINES_HIDDEN ON)

# OpenEXR's core C library (readOrientMap's scanline read); OpenVDB's FindOpenEXR module,
# which find_package uses here, defines no target for it.
find_library(HAIRGRAPH_OPENEXR_CORE NAMES OpenEXRCore-3_1 OpenEXRCore REQUIRED)
add_library(hairgraph_core SHARED ${_core_src})
target_link_libraries(hairgraph_core PUBLIC
  hairgraph_runtime ${OpenCV_LIBS} OpenMeshCore OpenMeshTools OpenVDB::openvdb Eigen3::Eigen
  PRIVATE xxhash PNG::PNG JPEG::JPEG OpenEXR::OpenEXR ${HAIRGRAPH_OPENEXR_CORE})
# OpenVDB stays in core's interface for nodes that use it directly (hull); core itself does
# not reference it (the linker drops unused libraries), the module does.
add_library(hairgraph_vdb SHARED vdb_module.cpp)
target_link_libraries(hairgraph_vdb PRIVATE hairgraph_core OpenVDB::openvdb xxhash)
# Default visibility, as core had: OpenVDB's templates keep static type names that must be
# the one copy every user of the library shares (hidden, writing a grid crashed).
# The modules are loaded at run time from core's folder: whatever reads images or grids
# depends on them (hairgraph_core_modules), so that building any such target builds them.
add_custom_target(hairgraph_core_modules DEPENDS hairgraph_oiio hairgraph_vdb)
# The names plugins link, in the tree and from the exported build tree (find_package).
add_library(hairgraph::core ALIAS hairgraph_core)
add_library(hairgraph::runtime ALIAS hairgraph_runtime)
set_target_properties(hairgraph_core PROPERTIES EXPORT_NAME core)
set_target_properties(hairgraph_runtime PROPERTIES EXPORT_NAME runtime)
target_compile_features(hairgraph_runtime PUBLIC cxx_std_17)
target_include_directories(hairgraph_core PUBLIC ${OpenCV_INCLUDE_DIRS})
# GCC 12 reports -Wmaybe-uninitialized inside OpenMesh (PropertyT<Vec3d>::push_back of an
# uninitialised VectorT) and Eigen wherever they are inlined; pragmas cannot reach those
# locations, so the false positive is silenced for everyone using the core types.
target_compile_options(hairgraph_core PUBLIC -Wno-maybe-uninitialized)
# Eigen types cross library boundaries: keep one alignment ABI everywhere.
target_compile_definitions(hairgraph_core PUBLIC _USE_MATH_DEFINES)

if(_core_tests)
  add_executable(core_test ${_core_tests})
  target_link_libraries(core_test PRIVATE hairgraph_core OpenImageIO::OpenImageIO GTest::gtest_main)
  add_dependencies(core_test hairgraph_core_modules)
  gtest_discover_tests(core_test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS core)
endif()

# Linked with core alone, as the plugins are: checks OpenImageIO stays out of the process.
add_executable(image_alone_test tests/image_alone_test.cpp)
target_link_libraries(image_alone_test PRIVATE hairgraph_core GTest::gtest_main)
add_dependencies(image_alone_test hairgraph_core_modules)
gtest_discover_tests(image_alone_test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS core)
