# The studio: the HTTP server behind `hairgraph studio` (a library the CLI links), its API
# tests, and the browser tests of the web app (label studio).
# Debian's libcpp-httplib-dev is the compiled form: a shared library and its flags (which
# change the classes' layout, so they must be the library's own).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(OpenSSL REQUIRED)  # the self-signed certificate of --https (tls.cpp)
add_library(hairgraph_studio STATIC studio.cpp guide.cpp tls.cpp)
target_include_directories(hairgraph_studio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hairgraph_studio PUBLIC hairgraph_core PkgConfig::HTTPLIB OpenSSL::SSL
                                              OpenSSL::Crypto)

add_executable(studio_test studio_test.cpp)
target_link_libraries(studio_test PRIVATE hairgraph_studio GTest::gtest_main)
add_dependencies(studio_test hairgraph)  # the plugins the runs load
gtest_discover_tests(studio_test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS studio TIMEOUT 600)

# The web app in headless Chromium (playwright-core from web/node_modules, npm ci). Skips
# (77) only when node or Chromium is absent.
add_test(NAME studio_browser COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/web/test/run.sh ${CMAKE_BINARY_DIR})
set_tests_properties(studio_browser PROPERTIES LABELS studio SKIP_RETURN_CODE 77 TIMEOUT 900)
add_test(NAME studio_web_unit COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/web/test/run.sh ${CMAKE_BINARY_DIR} unit)
set_tests_properties(studio_web_unit PROPERTIES LABELS studio SKIP_RETURN_CODE 77 TIMEOUT 60)
add_dependencies(hairgraph_studio hairgraph_core_modules)  # loaded at run time by core
