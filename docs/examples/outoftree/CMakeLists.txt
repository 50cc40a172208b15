# The blur example built outside hairgraph's tree, as a plugin author's own project would be
# (docs/plugins.md, "Building a plugin outside the tree"; tests/docs checks it builds and runs):
#   cmake -S docs/examples/outoftree -B /tmp/blur-build -G Ninja -Dhairgraph_DIR=$PWD/build
#   cmake --build /tmp/blur-build
#   HAIRGRAPH_PLUGIN_PATH=/tmp/blur-build/plugins build/bin/hairgraph run \
#       docs/examples/blur/graph.yaml --capture samples/bob --out /tmp/blurred
cmake_minimum_required(VERSION 3.20)
project(blur_plugin LANGUAGES CXX)
find_package(hairgraph REQUIRED)
enable_testing()
add_compile_options(-Wall -Wextra)
add_subdirectory(../blur blur)
