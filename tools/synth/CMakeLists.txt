# tools/synth: hairgraph-synth and the library hairgraph_synth (tests and tools call it).
add_library(hairgraph_synth STATIC synth.cpp hairstyles.cpp render.cpp)
target_include_directories(hairgraph_synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hairgraph_synth PUBLIC hairgraph_core OpenImageIO::OpenImageIO embree TBB::tbb
                                             yaml-cpp)

add_executable(hairgraph-synth main.cpp)
target_link_libraries(hairgraph-synth PRIVATE hairgraph_synth)

add_executable(synth_test synth_test.cpp)
target_link_libraries(synth_test PRIVATE hairgraph_synth GTest::gtest_main)
gtest_discover_tests(synth_test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS synth)
add_dependencies(hairgraph_synth hairgraph_core_modules)  # loaded at run time by core
