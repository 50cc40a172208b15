find_package(dlib REQUIRED)
hairgraph_add_node(NAME landmarks
                   SOURCES landmarks.cpp
                   PLUGIN plugin.cpp
                   TESTS landmarks_test.cpp
                   LIBS dlib::dlib)
add_dependencies(hairgraph_node_landmarks hairgraph_dlib_models)  # loads the decoded detector
add_dependencies(landmarks_test hairgraph_dlib_models)
