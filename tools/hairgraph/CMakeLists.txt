# The command line: build/bin/hairgraph. It links only the runtime, so that a run starts
# without binding the image libraries; `studio` and `run --eval` live in a module it loads
# for them (build/lib/hairgraph/hairgraph-extras.so).
add_executable(hairgraph main.cpp)
target_link_libraries(hairgraph PRIVATE hairgraph_runtime)
add_dependencies(hairgraph hairgraph_core_modules)  # core loads them at run time
target_include_directories(hairgraph PRIVATE ${CMAKE_SOURCE_DIR}/tools/studio)

add_library(hairgraph_extras MODULE extras.cpp)
target_link_libraries(hairgraph_extras PRIVATE hairgraph_eval hairgraph_studio)
set_target_properties(hairgraph_extras PROPERTIES
  PREFIX "" OUTPUT_NAME "hairgraph-extras" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/hairgraph
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
add_dependencies(hairgraph hairgraph_extras)

# Plugins are part of what `hairgraph` needs: build them with it.
get_property(_plugins GLOBAL PROPERTY HAIRGRAPH_PLUGINS)
if(_plugins)
  add_dependencies(hairgraph ${_plugins})
endif()
