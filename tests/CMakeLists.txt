# Runtime tests (label "runtime"): graph parsing and validation, captures, plugins, the
# cache and whole runs of the hairgraph CLI on toy nodes.

# Toy nodes live in their own plugin folder so that `hairgraph nodes` does not list them;
# the tests put it on HAIRGRAPH_PLUGIN_PATH.
set(HAIRGRAPH_TOY_PLUGIN_DIR ${CMAKE_BINARY_DIR}/tests/plugins)
set(HAIRGRAPH_BAD_PLUGIN_DIR ${CMAKE_BINARY_DIR}/tests/badplugins)
set(_toys)
foreach(_toy toy_scale toy_threshold toy_sum toy_slow toy_badabi)
  add_library(${_toy} MODULE toynodes/${_toy}.cpp)
  target_link_libraries(${_toy} PRIVATE hairgraph_core OpenImageIO::OpenImageIO)
  set(_dir ${HAIRGRAPH_TOY_PLUGIN_DIR})
  if(_toy STREQUAL toy_badabi)
    set(_dir ${HAIRGRAPH_BAD_PLUGIN_DIR})
  endif()
  set_target_properties(${_toy} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${_dir}
                        CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  list(APPEND _toys ${_toy})
endforeach()

# toy_scale rebuilt as version 2, for the tests of a changed plugin file.
set(HAIRGRAPH_TOY_V2_PLUGIN_DIR ${CMAKE_BINARY_DIR}/tests/plugins_v2)
add_library(toy_scale_v2 MODULE toynodes/toy_scale.cpp)
target_link_libraries(toy_scale_v2 PRIVATE hairgraph_core OpenImageIO::OpenImageIO)
target_compile_definitions(toy_scale_v2 PRIVATE TOY_SCALE_VERSION=2)
set_target_properties(toy_scale_v2 PROPERTIES PREFIX "" OUTPUT_NAME toy_scale
                      LIBRARY_OUTPUT_DIRECTORY ${HAIRGRAPH_TOY_V2_PLUGIN_DIR}
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
list(APPEND _toys toy_scale_v2)

file(GLOB _runtime_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/runtime/*.cpp)
add_executable(runtime_test ${_runtime_tests})
target_link_libraries(runtime_test PRIVATE hairgraph_core OpenImageIO::OpenImageIO GTest::gtest_main)
target_compile_definitions(runtime_test PRIVATE
  HAIRGRAPH_TOY_PLUGIN_DIR="${HAIRGRAPH_TOY_PLUGIN_DIR}"
  HAIRGRAPH_BAD_PLUGIN_DIR="${HAIRGRAPH_BAD_PLUGIN_DIR}"
  HAIRGRAPH_TOY_V2_PLUGIN_DIR="${HAIRGRAPH_TOY_V2_PLUGIN_DIR}"
  HAIRGRAPH_CLI="$<TARGET_FILE:hairgraph>")
add_dependencies(runtime_test ${_toys} hairgraph)
gtest_discover_tests(runtime_test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS runtime TIMEOUT 300)
add_subdirectory(e2e)
add_subdirectory(docs)

# Style (label "style"): every tracked C++ file as .clang-format formats it
# (`bash tools/format.sh` fixes what this lists).
find_program(HAIRGRAPH_CLANG_FORMAT clang-format)
if(HAIRGRAPH_CLANG_FORMAT)
  add_test(NAME clang_format COMMAND bash ${CMAKE_SOURCE_DIR}/tools/format.sh --check
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(clang_format PROPERTIES LABELS style)
endif()
