# Runtime tests (label "runtime"): graph parsing and validation, captures, plugins, the
# cache and whole runs of the hairgraph CLI on toy nodes.

# Toy nodes live in their own plugin folder so that `hairgraph nodes` does not list them;
# the tests put it on HAIRGRAPH_PLUGIN_PATH.
set(HAIRGRAPH_TOY_PLUGIN_DIR ${CMAKE_BINARY_DIR}/tests/plugins)
set(HAIRGRAPH_BAD_PLUGIN_DIR ${CMAKE_BINARY_DIR}/tests/badplugins)
set(_toys)
foreach(_toy toy_scale toy_threshold toy_sum toy_slow toy_badabi)
  add_library(${_toy} MODULE toynodes/${_toy}.cpp)
  target_link_libraries(${_toy} PRIVATE hairgraph_core)
  set(_dir ${HAIRGRAPH_TOY_PLUGIN_DIR})
  if(_toy STREQUAL toy_badabi)
    set(_dir ${HAIRGRAPH_BAD_PLUGIN_DIR})
  endif()
  set_target_properties(${_toy} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${_dir}
                        CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  list(APPEND _toys ${_toy})
endforeach()

file(GLOB _runtime_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/runtime/*.cpp)
add_executable(runtime_test ${_runtime_tests})
target_link_libraries(runtime_test PRIVATE hairgraph_core GTest::gtest_main)
target_compile_definitions(runtime_test PRIVATE
  HAIRGRAPH_TOY_PLUGIN_DIR="${HAIRGRAPH_TOY_PLUGIN_DIR}"
  HAIRGRAPH_BAD_PLUGIN_DIR="${HAIRGRAPH_BAD_PLUGIN_DIR}"
  HAIRGRAPH_CLI="$<TARGET_FILE:hairgraph>")
add_dependencies(runtime_test ${_toys} hairgraph)
gtest_discover_tests(runtime_test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS runtime TIMEOUT 300)
add_subdirectory(e2e)

# Style (label "style"): every tracked C++ file as .clang-format formats it
# (`bash tools/format.sh` fixes what this lists).
find_program(HAIRGRAPH_CLANG_FORMAT clang-format)
if(HAIRGRAPH_CLANG_FORMAT)
  add_test(NAME clang_format COMMAND bash ${CMAKE_SOURCE_DIR}/tools/format.sh --check
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(clang_format PROPERTIES LABELS style)
endif()
