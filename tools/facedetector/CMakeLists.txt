# hairgraph-facedetector: dlib's face detector decoded once at build time, so that the
# segment and landmarks nodes load it in ~10 ms instead of decoding it in every process.
find_package(dlib REQUIRED)
add_executable(hairgraph-facedetector main.cpp)
target_link_libraries(hairgraph-facedetector PRIVATE dlib::dlib)

set(_data ${HAIRGRAPH_DATA_DIR}/frontal_face_detector.dat)
add_custom_command(OUTPUT ${_data}
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${HAIRGRAPH_DATA_DIR}
                   COMMAND hairgraph-facedetector ${_data}
                   DEPENDS hairgraph-facedetector
                   COMMENT "Decoding dlib's face detector once")
add_custom_target(hairgraph_face_detector_data ALL DEPENDS ${_data})
