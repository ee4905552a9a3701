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
