# The recorder's DDS-free units: what it refuses (recorder_checks), the attempts and trial
# rows (attempt_book, no database) and RecorderCore on temporary SQLite files.
flexarm_add_test(NAME recorder_core_tests
  SOURCES recorder_core_test.cpp
  LIBS flexarm_recorder_core
  LABELS unit)
flexarm_add_test(NAME recorder_units_tests
  SOURCES attempt_book_test.cpp recorder_checks_test.cpp
  LIBS flexarm_recorder_core
  LABELS unit)
# The MCAP writer read back by the test reader (mcap_test_reader.hpp, from the specification);
# zstd and lz4 to decompress the chunks, zlib's crc32 to check the CRCs.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
flexarm_add_test(NAME mcap_writer_tests
  SOURCES mcap_writer_test.cpp
  LIBS flexarm_mcap_writer GTest::gmock PkgConfig::ZSTD PkgConfig::LZ4 PkgConfig::ZLIB
  LABELS unit)
# The recorder's run.mcap (McapRecording), read back by the same reader: schemas, channels,
# the samples' CDR bytes, a full disk.
flexarm_add_test(NAME mcap_recording_tests
  SOURCES mcap_recording_test.cpp
  LIBS flexarm_mcap_recording GTest::gmock PkgConfig::ZSTD PkgConfig::LZ4 PkgConfig::ZLIB
  LABELS unit)
