# hairgraph_add_node(NAME name
#                    SOURCES a.cpp ...      # the algorithm: a static library hairgraph_<name>
#                                           # (none: the algorithm is in LIBS, e.g. another node's)
#                    PLUGIN plugin.cpp      # the extern "C" entry point: a MODULE in the plugin dir
#                    TESTS a_test.cpp ...   # GoogleTest files, one executable <name>_test
#                    LIBS ...)              # what the algorithm links
#
# In hairgraph's tree the plugin lands in HAIRGRAPH_PLUGIN_DIR (build/lib/hairgraph/plugins);
# outside it (find_package(hairgraph), docs/plugins.md) in HAIRGRAPH_PLUGIN_DIR if the project
# sets it, else <its build dir>/plugins, for HAIRGRAPH_PLUGIN_PATH.
if(NOT DEFINED HAIRGRAPH_PLUGIN_DIR)
  set(HAIRGRAPH_PLUGIN_DIR ${CMAKE_BINARY_DIR}/plugins)
endif()

function(hairgraph_add_node)
  cmake_parse_arguments(N "" "NAME;PLUGIN" "SOURCES;TESTS;LIBS" ${ARGN})
  set(lib hairgraph_${N_NAME})
  if(N_SOURCES)
    add_library(${lib} STATIC ${N_SOURCES})
    target_include_directories(${lib} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${lib} PUBLIC hairgraph::core ${N_LIBS})
    # PIC: the static library is linked into the plugin, a shared module.
    set_target_properties(${lib} PROPERTIES CXX_VISIBILITY_PRESET hidden
                                            VISIBILITY_INLINES_HIDDEN ON POSITION_INDEPENDENT_CODE ON)
  else()
    # A node whose algorithm is another node's library (LIBS): nothing of its own to compile.
    add_library(${lib} INTERFACE)
    target_include_directories(${lib} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${lib} INTERFACE hairgraph::core ${N_LIBS})
  endif()
  if(TARGET hairgraph_core_modules)
    add_dependencies(${lib} hairgraph_core_modules)  # loaded at run time by core
  endif()

  if(N_PLUGIN)
    add_library(hairgraph_node_${N_NAME} MODULE ${N_PLUGIN})
    target_link_libraries(hairgraph_node_${N_NAME} PRIVATE ${lib})
    set_target_properties(hairgraph_node_${N_NAME} PROPERTIES
      PREFIX "" OUTPUT_NAME "${N_NAME}"
      LIBRARY_OUTPUT_DIRECTORY ${HAIRGRAPH_PLUGIN_DIR}
      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
    # Plugins are built before the tests that load them.
    set_property(GLOBAL APPEND PROPERTY HAIRGRAPH_PLUGINS hairgraph_node_${N_NAME})
  endif()

  if(N_TESTS)
    add_executable(${N_NAME}_test ${N_TESTS})
    target_link_libraries(${N_NAME}_test PRIVATE ${lib} GTest::gtest_main)
    gtest_discover_tests(${N_NAME}_test WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                         DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${N_NAME})
  endif()
endfunction()
