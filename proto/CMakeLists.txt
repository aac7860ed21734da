# Generated headers include as "snowpile/v1/....pb.h" because IMPORT_DIRS is this
# folder and outputs land relative to it (DESIGN.md, build notes).
set(SNOWPILE_PROTOS
  snowpile/v1/spec.proto
  snowpile/v1/result.proto
)
add_library(snowpile_proto STATIC ${SNOWPILE_PROTOS})
target_link_libraries(snowpile_proto PUBLIC protobuf::libprotobuf)
target_include_directories(snowpile_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET snowpile_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(snowpile_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The service: messages and gRPC stubs, kept apart so the DEM core and the jobs
# layer never link gRPC.
add_library(snowpile_service_proto STATIC snowpile/v1/service.proto)
target_link_libraries(snowpile_service_proto PUBLIC snowpile_proto PkgConfig::GRPCPP)
target_include_directories(snowpile_service_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET snowpile_service_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
protobuf_generate(TARGET snowpile_service_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=${GRPC_CPP_PLUGIN}"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})

# Python messages and stubs for the tests that drive the daemon from grpcio
# (tests/integration/*.py): build/python/snowpile/v1/*_pb2*.py.
find_program(GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(GRPC_PYTHON_PLUGIN)
  set(SNOWPILE_PYTHON_OUT ${PROJECT_BINARY_DIR}/python)
  set(python_outputs)
  foreach(proto ${SNOWPILE_PROTOS} snowpile/v1/service.proto)
    string(REPLACE ".proto" "_pb2.py" out ${proto})
    list(APPEND python_outputs ${SNOWPILE_PYTHON_OUT}/${out})
  endforeach()
  list(APPEND python_outputs ${SNOWPILE_PYTHON_OUT}/snowpile/v1/service_pb2_grpc.py)
  add_custom_command(
    OUTPUT ${python_outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${SNOWPILE_PYTHON_OUT}
    COMMAND protobuf::protoc -I ${CMAKE_CURRENT_SOURCE_DIR} --python_out=${SNOWPILE_PYTHON_OUT}
            --grpc_out=${SNOWPILE_PYTHON_OUT} --plugin=protoc-gen-grpc=${GRPC_PYTHON_PLUGIN}
            ${SNOWPILE_PROTOS} snowpile/v1/service.proto
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    DEPENDS ${SNOWPILE_PROTOS} snowpile/v1/service.proto
    COMMENT "Python stubs of the snowpile protos")
  add_custom_target(snowpile_python_stubs ALL DEPENDS ${python_outputs})
endif()
