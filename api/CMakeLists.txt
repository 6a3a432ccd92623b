# rescueplan_api: everything that converts between the rescueplan.v1 messages (proto/) and core
# types, the one status mapping, the limits, and the RPC bodies as plain functions. Server and
# client both link it; it links no server code.
add_library(rescueplan_api STATIC
  src/convert.cpp
  src/grpc_status.cpp
  src/handlers.cpp
  src/json.cpp
  src/memory_estimate.cpp
  src/mission.cpp
  src/safe_text.cpp
  src/session.cpp
  src/upload_assembler.cpp)
add_library(rescueplan::api ALIAS rescueplan_api)
target_include_directories(rescueplan_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rescueplan_api PUBLIC rescueplan::core rescueplan::proto)
