# hairgraph-growthmesh: the growth mesh asset (assets/ict/growth_mesh.obj) from the ICT head.
add_library(hairgraph_growthmesh STATIC growth_mesh.cpp)
target_include_directories(hairgraph_growthmesh PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hairgraph_growthmesh PUBLIC hairgraph_core)

add_executable(hairgraph-growthmesh main.cpp)
target_link_libraries(hairgraph-growthmesh PRIVATE hairgraph_growthmesh)

add_executable(growthmesh_test growthmesh_test.cpp)
target_link_libraries(growthmesh_test PRIVATE hairgraph_growthmesh GTest::gtest_main)
gtest_discover_tests(growthmesh_test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS growthmesh)
add_dependencies(hairgraph_growthmesh hairgraph_core_modules)  # loaded at run time by core
