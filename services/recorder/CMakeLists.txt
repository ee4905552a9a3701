# flexarm-recorder: stores a run in SQLite (protocol step 8). The logic is the DDS-free
# flexarm_recorder_core (tested in tests/services/recorder): recorder_checks (what is
# refused), attempt_book (attempts, statuses, trial rows), recorder_core (dispatch and the
# live/record merge); the process wires it to DDS.
add_library(flexarm_recorder_core STATIC recorder_checks.cpp attempt_book.cpp recorder_core.cpp)
target_include_directories(flexarm_recorder_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_recorder_core PUBLIC flexarm_recorder_db flexarm_protocol
  flexarm_common flexarm_idl PRIVATE flexarm_warnings)

# The MCAP writer (run.mcap): no DDS, no logging; chunks compressed with zstd or lz4.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
add_library(flexarm_mcap_writer STATIC mcap_writer.cpp)
target_include_directories(flexarm_mcap_writer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_mcap_writer PRIVATE PkgConfig::ZSTD PkgConfig::LZ4 flexarm_warnings)

# The recorder's run.mcap: the IDL's schemas, one channel per topic, samples serialized with
# their PubSubTypes (services/recorder/mcap_recording.hpp).
add_library(flexarm_mcap_recording STATIC mcap_recording.cpp)
target_include_directories(flexarm_mcap_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_mcap_recording PUBLIC flexarm_mcap_writer flexarm_dds flexarm_idl
  PRIVATE flexarm_warnings)

add_executable(flexarm-recorder main.cpp recorder_node.cpp)
target_link_libraries(flexarm-recorder
  PRIVATE flexarm_recorder_core flexarm_mcap_recording flexarm_node flexarm_warnings)
