# libFuzzer targets for the two readers of user files: the experiment YAML
# (parseExperimentConfig) and the identification CSV (parseIdentificationCsv).
#
# They exist only in a clang configuration (tools/lab fuzz configures build-fuzz/ with
# CC=clang CXX=clang++): each target compiles the reader's sources itself with
# -fsanitize=fuzzer,address, so the main g++ build is untouched. The g++ build gets the ctest
# test `fuzz_short` (label fuzz), which runs tools/fuzz/run_fuzz.sh for a few seconds per
# target in its own clang build tree, and is skipped with a message when clang++ is absent.
set(src ${PROJECT_SOURCE_DIR}/common)

if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  function(flexarm_fuzz_target name)
    add_executable(${name} ${ARGN})
    target_include_directories(${name} PRIVATE ${src})
    target_link_libraries(${name} PRIVATE yaml-cpp Eigen3::Eigen)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address -g -O1)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  endfunction()
  flexarm_fuzz_target(fuzz_config fuzz_config.cpp ${src}/config/experiment_config.cpp
    ${src}/identification/identification_data.cpp ${src}/reference/s_curve.cpp)
  flexarm_fuzz_target(fuzz_csv fuzz_csv.cpp ${src}/identification/io_data.cpp
    ${src}/identification/identification_data.cpp)
  add_custom_target(fuzzers DEPENDS fuzz_config fuzz_csv)
else()
  add_test(NAME fuzz_short
    COMMAND ${PROJECT_SOURCE_DIR}/tools/fuzz/run_fuzz.sh --seconds 10
      --build-dir ${CMAKE_BINARY_DIR}/fuzz-build)
  set_tests_properties(fuzz_short PROPERTIES LABELS fuzz SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()
