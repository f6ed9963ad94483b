# basintwin::proto: the one contract between server, CLI and other clients. Generated C++
# (messages and gRPC stubs) from proto/basintwin/v1/*.proto, and google.rpc's Status and
# BadRequest (proto/google/rpc: the error details every error naming a field carries).
set(BASINTWIN_PROTOS
  google/rpc/status.proto
  google/rpc/error_details.proto
  basintwin/v1/calibration.proto
  basintwin/v1/catalog.proto
  basintwin/v1/runs.proto
  basintwin/v1/worker.proto
)

add_library(basintwin_proto STATIC)
add_library(basintwin::proto ALIAS basintwin_proto)
target_sources(basintwin_proto PRIVATE ${BASINTWIN_PROTOS})
target_compile_features(basintwin_proto PUBLIC cxx_std_20)
set(BASINTWIN_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${BASINTWIN_PROTO_OUT})
target_include_directories(basintwin_proto PUBLIC ${BASINTWIN_PROTO_OUT})
target_link_libraries(basintwin_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

protobuf_generate(TARGET basintwin_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${BASINTWIN_PROTO_OUT})
protobuf_generate(TARGET basintwin_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=\$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${BASINTWIN_PROTO_OUT})

basintwin_add_test(proto_contract LABEL unit DEPS basintwin::proto)
