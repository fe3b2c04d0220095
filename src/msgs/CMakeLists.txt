# Message types that leave the process (MCAP channels now, DDS topics later), defined once in
# OMG IDL. fastddsgen generates the C++ types at build time; the IDL text itself is compiled
# into the library as the `omgidl` schema data that MCAP files carry.
find_package(fastrtps REQUIRED)

set(ace_msgs_idl BallState BallContact TruthBall TruthRobot TruthEvent BallPositionMeasurement
                  SpinMeasurement TriangulatedBall TrackedBall FrameTiming RobotState
                  CanDiagnostics Command GazeState SpinEstimate SpinTiming)
set(gen_dir ${CMAKE_BINARY_DIR}/generated/ace/msgs)
file(MAKE_DIRECTORY ${gen_dir})

set(gen_sources)
set(gen_pubsub_sources)
set(schema_entries "")
foreach(type IN LISTS ace_msgs_idl)
  set(idl ${CMAKE_CURRENT_SOURCE_DIR}/${type}.idl)
  set(outputs ${gen_dir}/${type}.h ${gen_dir}/${type}.cxx ${gen_dir}/${type}PubSubTypes.h
              ${gen_dir}/${type}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${FASTDDSGEN} -d ${gen_dir} -replace ${idl} > ${gen_dir}/${type}.fastddsgen.log
    DEPENDS ${idl}
    COMMENT "fastddsgen ${type}.idl"
    VERBATIM)
  list(APPEND gen_sources ${gen_dir}/${type}.cxx)
  list(APPEND gen_pubsub_sources ${gen_dir}/${type}PubSubTypes.cxx)
  set_property(SOURCE ${gen_dir}/${type}PubSubTypes.cxx APPEND PROPERTY OBJECT_DEPENDS
               ${gen_dir}/${type}PubSubTypes.h)
  set_property(SOURCE ${gen_dir}/${type}.cxx APPEND PROPERTY OBJECT_DEPENDS ${gen_dir}/${type}.h)
  file(READ ${idl} idl_text)
  string(APPEND schema_entries
         "    {\"ace::msgs::${type}\", R\"ace_idl(${idl_text})ace_idl\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${idl})
endforeach()
configure_file(idl_schemas.cpp.in ${CMAKE_BINARY_DIR}/generated/idl_schemas.cpp @ONLY)

add_library(ace_msgs STATIC ${gen_sources} ${CMAKE_BINARY_DIR}/generated/idl_schemas.cpp)
target_include_directories(ace_msgs PUBLIC ${PROJECT_SOURCE_DIR}/include)
# Generated headers are included as system headers: we do not own their style.
target_include_directories(ace_msgs SYSTEM PUBLIC ${CMAKE_BINARY_DIR}/generated
                           ${CMAKE_BINARY_DIR}/generated/ace/msgs)
get_target_property(fastrtps_includes fastrtps INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(ace_msgs SYSTEM PUBLIC ${fastrtps_includes})
target_link_libraries(ace_msgs PUBLIC fastcdr)
target_link_libraries(ace_msgs PRIVATE ace_sanitizer_flags)
set_target_properties(ace_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The DDS type support of the same messages (Fast DDS's TopicDataType per type), for the daemon's
# telemetry and commands and `ace-tool dds`.
add_library(ace_msgs_dds STATIC ${gen_pubsub_sources})
target_link_libraries(ace_msgs_dds PUBLIC ace_msgs fastrtps)
target_link_libraries(ace_msgs_dds PRIVATE ace_sanitizer_flags)
