# The `rescueplan` command-line client. Everything but main.cpp goes into rescueplan_client_lib so
# tests can call the subcommands and readers in-process. client/experiment/ holds the paper's
# experiments (the `experiment` subcommand), built into the same library.
find_package(CLI11 CONFIG REQUIRED)
find_package(gRPC CONFIG REQUIRED)
file(GLOB RESCUEPLAN_CLIENT_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/experiment/*.cpp)
list(REMOVE_ITEM RESCUEPLAN_CLIENT_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(rescueplan_client_lib STATIC ${RESCUEPLAN_CLIENT_SOURCES})
target_include_directories(rescueplan_client_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# --local runs the server's own RPC bodies from rescueplan_api (proto/api), so a local report is
# exactly what the server would send. No server target is linked.
target_link_libraries(rescueplan_client_lib PUBLIC rescueplan::api rescueplan::core
  rescueplan::proto gRPC::grpc++ CLI11::CLI11)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  add_executable(rescueplan main.cpp)
  target_link_libraries(rescueplan PRIVATE rescueplan_client_lib)
endif()
