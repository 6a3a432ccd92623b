# rescueplan_proto: the versioned API, generated once into one library that server and client link.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
file(GLOB RESCUEPLAN_PROTOS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/rescueplan/v1/*.proto)
if(RESCUEPLAN_PROTOS)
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
endif()
