# rescueplan_api's tests, linked to the API library only (no server, no client): conversions, the
# status mapping, the RPC bodies, upload assembly.
rescueplan_add_tests(api_tests FILES convert_test.cpp handlers_test.cpp json_test.cpp
  LIBS rescueplan::api LABELS api TIMEOUT 300)
