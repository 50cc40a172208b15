# docs/plugins.md's worked example is the code in docs/examples/blur (label docs).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME plugins_doc
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/plugins_doc_test.py
                 ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(plugins_doc PROPERTIES LABELS docs TIMEOUT 300)
