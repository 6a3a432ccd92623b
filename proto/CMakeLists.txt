# proto/ is the API:
# - rescueplan_proto: the versioned messages and service (rescueplan/v1), generated once.
# - rescueplan_api (proto/api): everything that converts between those messages and core types,
#   the one status mapping, the limits, and the RPC bodies as plain functions. Server and client
#   both link it; it links no server code.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
set(RESCUEPLAN_PROTOS
  ${CMAKE_CURRENT_SOURCE_DIR}/rescueplan/v1/manifest.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/rescueplan/v1/planner.proto)
add_library(rescueplan_proto STATIC ${RESCUEPLAN_PROTOS})
add_library(rescueplan::proto ALIAS rescueplan_proto)
target_link_libraries(rescueplan_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
set(RESCUEPLAN_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${RESCUEPLAN_PROTO_OUT})
target_include_directories(rescueplan_proto PUBLIC ${RESCUEPLAN_PROTO_OUT})
protobuf_generate(TARGET rescueplan_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${RESCUEPLAN_PROTO_OUT})
get_target_property(RESCUEPLAN_GRPC_PLUGIN gRPC::grpc_cpp_plugin LOCATION)
protobuf_generate(TARGET rescueplan_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=${RESCUEPLAN_GRPC_PLUGIN}"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${RESCUEPLAN_PROTO_OUT})

add_library(rescueplan_api STATIC
  api/src/convert.cpp
  api/src/grpc_status.cpp
  api/src/handlers.cpp
  api/src/json.cpp
  api/src/memory_estimate.cpp
  api/src/mission.cpp
  api/src/safe_text.cpp
  api/src/session.cpp
  api/src/upload_assembler.cpp)
add_library(rescueplan::api ALIAS rescueplan_api)
target_include_directories(rescueplan_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/api/include)
target_link_libraries(rescueplan_api PUBLIC rescueplan::core rescueplan::proto)

# A descriptor set with every comment (source info) and its imports, for tools without server
# reflection's gaps: `grpcurl -protoset rescueplan.protoset ... describe` shows the comments
# (reflection carries none). The container installs it as /usr/share/rescueplan/rescueplan.protoset.
set(RESCUEPLAN_PROTOSET ${CMAKE_CURRENT_BINARY_DIR}/rescueplan.protoset CACHE INTERNAL "")
add_custom_command(OUTPUT ${RESCUEPLAN_PROTOSET}
    COMMAND protobuf::protoc --include_source_info --include_imports
      --descriptor_set_out=${RESCUEPLAN_PROTOSET} -I ${CMAKE_CURRENT_SOURCE_DIR} ${RESCUEPLAN_PROTOS}
    DEPENDS ${RESCUEPLAN_PROTOS}
    COMMENT "Writing rescueplan.protoset (descriptors with comments)")
add_custom_target(rescueplan_protoset ALL DEPENDS ${RESCUEPLAN_PROTOSET})
