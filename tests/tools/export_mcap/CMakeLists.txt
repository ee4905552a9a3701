# flexarm-export-mcap's export, on small run databases, read back with the recorder tests'
# independent MCAP reader.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
flexarm_add_test(NAME run_db_export_tests
  SOURCES run_db_export_test.cpp
  LIBS flexarm_export_mcap flexarm_recorder_db PkgConfig::ZSTD PkgConfig::LZ4 PkgConfig::ZLIB
  LABELS unit)
target_include_directories(run_db_export_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/services/recorder)
