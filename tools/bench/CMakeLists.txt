# flexarm-bench: Google Benchmark programs for the ILC solvers, the learner and the
# identification
# (tools/lab bench [--filter REGEX] [--json]).
find_package(benchmark REQUIRED)
add_executable(flexarm-bench ilc_bench.cpp identification_bench.cpp)
target_link_libraries(flexarm-bench PRIVATE flexarm_common flexarm_learner_core benchmark::benchmark
  flexarm_warnings)
