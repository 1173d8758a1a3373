# selfloc::service: the live localization service (gRPC) and the robot layer that streams into it
# (issue 17). C++ code generated from selfloc.proto (and the client side of grpc.health.v1) with
# protoc + grpc_cpp_plugin; the Python stubs of the same .proto for the example client.
find_program(SELFLOC_PROTOC protoc REQUIRED)
find_program(SELFLOC_GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
find_program(SELFLOC_GRPC_PYTHON_PLUGIN grpc_python_plugin)

set(_gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(_out ${_gen}/robot/service)
set(_protos selfloc health)
set(_generated)
foreach(p ${_protos})
  list(APPEND _generated ${_out}/${p}.pb.cc ${_out}/${p}.pb.h ${_out}/${p}.grpc.pb.cc ${_out}/${p}.grpc.pb.h)
endforeach()
add_custom_command(
  OUTPUT ${_generated}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_gen}
  COMMAND ${SELFLOC_PROTOC} -I ${PROJECT_SOURCE_DIR} --cpp_out=${_gen} --grpc_out=${_gen}
          --plugin=protoc-gen-grpc=${SELFLOC_GRPC_CPP_PLUGIN}
          robot/service/selfloc.proto robot/service/health.proto
  DEPENDS selfloc.proto health.proto
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  COMMENT "protoc: robot/service/selfloc.proto, health.proto -> C++"
  VERBATIM)

add_library(selfloc_service_proto STATIC ${_generated})
target_include_directories(selfloc_service_proto PUBLIC ${_gen})
target_link_libraries(selfloc_service_proto PUBLIC ${SELFLOC_GRPCPP} ${SELFLOC_PROTOBUF})
# Generated code: not ours to warn about.
target_compile_options(selfloc_service_proto PRIVATE -w)

add_library(selfloc_service
  service_map.cpp
  localization_session.cpp
  latency_stats.cpp
  frame_convert.cpp
  localization_server.cpp
  replay_client.cpp
  ../cli/serve_command.cpp
  ../cli/replay_command.cpp
)
add_library(selfloc::service ALIAS selfloc_service)
target_link_libraries(selfloc_service PUBLIC selfloc::robot selfloc_service_proto Threads::Threads)

if(SELFLOC_GRPC_PYTHON_PLUGIN)
  set(_py ${CMAKE_BINARY_DIR}/python)
  add_custom_command(
    OUTPUT ${_py}/selfloc_pb2.py ${_py}/selfloc_pb2_grpc.py ${_py}/health_pb2.py ${_py}/health_pb2_grpc.py
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_py}
    COMMAND ${SELFLOC_PROTOC} -I ${CMAKE_CURRENT_SOURCE_DIR} --python_out=${_py} --grpc_python_out=${_py}
            --plugin=protoc-gen-grpc_python=${SELFLOC_GRPC_PYTHON_PLUGIN} selfloc.proto health.proto
    DEPENDS selfloc.proto health.proto
    COMMENT "protoc: robot/service/selfloc.proto -> Python stubs in ${_py}"
    VERBATIM)
  add_custom_target(service_python_stubs ALL DEPENDS ${_py}/selfloc_pb2.py ${_py}/selfloc_pb2_grpc.py)
endif()
