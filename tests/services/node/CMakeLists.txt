flexarm_add_test(NAME command_log_tests
  SOURCES command_log_test.cpp
  LIBS flexarm_node
  LABELS unit)
