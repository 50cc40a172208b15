# hairgraph-dlibmodels: dlib's face detector and shape predictor converted once at build time
# into forms the segment and landmarks nodes load in milliseconds (hairgraph/dlib_models.h).
find_package(dlib REQUIRED)
add_executable(hairgraph-dlibmodels main.cpp)
target_link_libraries(hairgraph-dlibmodels PRIVATE dlib::dlib)
target_include_directories(hairgraph-dlibmodels PRIVATE ${CMAKE_SOURCE_DIR}/core/include
                                                        ${CMAKE_BINARY_DIR}/generated)

set(_model /usr/share/dlib/shape_predictor_68_face_landmarks.dat)
set(_stamp ${HAIRGRAPH_DATA_DIR}/dlibmodels.stamp)
set(_depends hairgraph-dlibmodels)
if(EXISTS ${_model})
  list(APPEND _depends ${_model})
endif()
add_custom_command(OUTPUT ${_stamp}
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${HAIRGRAPH_DATA_DIR}
                   COMMAND hairgraph-dlibmodels ${HAIRGRAPH_DATA_DIR} ${_model}
                   COMMAND ${CMAKE_COMMAND} -E touch ${_stamp}
                   DEPENDS ${_depends}
                   COMMENT "Converting dlib's face detector and shape predictor once")
add_custom_target(hairgraph_dlib_models ALL DEPENDS ${_stamp})
