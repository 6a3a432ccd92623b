# proto/ is the versioned API: rescueplan_proto holds the messages and service (rescueplan/v1),
# generated once. The library that converts them to core types and serves the RPC bodies is
# rescueplan_api (api/).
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
