# flexarm-inject: publishes malformed samples on every topic of a running experiment (the
# bad-input test of tests/integration/badinput_e2e_test.cpp).
add_executable(flexarm-inject main.cpp)
target_link_libraries(flexarm-inject PRIVATE flexarm_node flexarm_protocol flexarm_warnings)
