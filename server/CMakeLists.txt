# rescueplan-server: the gRPC planning service. Everything but main.cpp goes into
# rescueplan_server_lib so the in-process tests (tests/server) run the very same service. The RPC
# bodies and conversions are rescueplan_api's (api/); this folder holds the transport, by concern:
# - src/rpc/: PlannerService and its reactors, the worker pool, the replan cache, session events;
# - src/store/: the session stores (memory, SQLite, Redis), their codec and factory;
# - src/http/: the HTTP gateway, its routes and event stream, the embedded browser console;
# - src/security/: bearer tokens and tenants, TLS;
# - src/: flags (config), the memory budget, the server that wires them, main.
# Headers are under include/rescueplan/server/ with the same subfolders.
find_package(gRPC CONFIG REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(HIREDIS REQUIRED IMPORTED_TARGET hiredis)
# cpp-httplib from Debian, through pkg-config so its build's defines (OpenSSL, zlib, brotli
# support) match the library's.
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

add_library(rescueplan_server_lib STATIC
  src/config.cpp
  src/memory_budget.cpp
  src/server.cpp
  src/http/http_api.cpp
  src/http/http_call.cpp
  src/http/http_connections.cpp
  src/http/http_events.cpp
  src/http/http_gateway.cpp
  src/rpc/planner_service.cpp
  src/rpc/planner_service_mission.cpp
  src/rpc/replan_cache.cpp
  src/rpc/session_events.cpp
  src/rpc/upload_reactor.cpp
  src/rpc/worker_pool.cpp
  src/security/auth.cpp
  src/security/tls.cpp
  src/store/memory_session_store.cpp
  src/store/redis_session_store.cpp
  src/store/session_codec.cpp
  src/store/sqlite_session_store.cpp
  src/store/store_common.cpp
  src/store/store_factory.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto)
# Only the descriptor of grpc.health.v1 is needed (for reflection; see health.proto).
set(RESCUEPLAN_SERVER_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${RESCUEPLAN_SERVER_GEN})
protobuf_generate(TARGET rescueplan_server_lib LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${RESCUEPLAN_SERVER_GEN})
target_include_directories(rescueplan_server_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${RESCUEPLAN_SERVER_GEN})
target_link_libraries(rescueplan_server_lib PUBLIC
  rescueplan::api rescueplan::core rescueplan::proto gRPC::grpc++ gRPC::grpc++_reflection
  spdlog::spdlog CLI11::CLI11 Threads::Threads OpenSSL::Crypto OpenSSL::SSL
  PkgConfig::CPP_HTTPLIB
  PRIVATE PkgConfig::SQLITE3 PkgConfig::HIREDIS)
# The version string comes from project(VERSION) in the top-level CMakeLists.txt, nowhere else.
target_compile_definitions(rescueplan_server_lib PRIVATE
  RESCUEPLAN_VERSION="${PROJECT_VERSION}")

# The console's files become byte arrays in console_assets.cpp (rebuilt when any file changes).
set(RESCUEPLAN_CONSOLE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src/http/console)
file(GLOB RESCUEPLAN_CONSOLE_FILES CONFIGURE_DEPENDS ${RESCUEPLAN_CONSOLE_DIR}/*)
add_custom_command(OUTPUT ${RESCUEPLAN_SERVER_GEN}/console_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DDIR=${RESCUEPLAN_CONSOLE_DIR}
    -DOUT=${RESCUEPLAN_SERVER_GEN}/console_assets.cpp
    -P ${CMAKE_CURRENT_SOURCE_DIR}/src/http/embed_console.cmake
  DEPENDS ${RESCUEPLAN_CONSOLE_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/src/http/embed_console.cmake
  COMMENT "Embedding the browser console")
target_sources(rescueplan_server_lib PRIVATE ${RESCUEPLAN_SERVER_GEN}/console_assets.cpp)

add_executable(rescueplan-server src/main.cpp)
target_link_libraries(rescueplan-server PRIVATE rescueplan_server_lib)
