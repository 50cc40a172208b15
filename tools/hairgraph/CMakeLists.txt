# The command line: build/bin/hairgraph.
add_executable(hairgraph main.cpp)
target_link_libraries(hairgraph PRIVATE hairgraph_core hairgraph_eval hairgraph_studio)
# Plugins are part of what `hairgraph` needs: build them with it.
get_property(_plugins GLOBAL PROPERTY HAIRGRAPH_PLUGINS)
if(_plugins)
  add_dependencies(hairgraph ${_plugins})
endif()
