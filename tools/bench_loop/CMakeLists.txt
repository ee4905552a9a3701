# flexarm-bench-loop: the realtime loop against a bare Fast DDS ping-pong (tools/lab bench-loop).
add_library(flexarm_bench_loop_lib STATIC latency_stats.cpp ping_pong.cpp)
target_include_directories(flexarm_bench_loop_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_bench_loop_lib
  PUBLIC flexarm_plant_core flexarm_dds
  PRIVATE flexarm_warnings)

add_executable(flexarm-bench-loop main.cpp)
target_link_libraries(flexarm-bench-loop PRIVATE flexarm_bench_loop_lib flexarm_run_lib
  flexarm_node flexarm_common yaml-cpp CLI11::CLI11 nlohmann_json::nlohmann_json flexarm_warnings)
