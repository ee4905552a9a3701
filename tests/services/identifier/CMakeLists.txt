# IdentifierCore and the identification reports, without DDS.
flexarm_add_test(NAME identifier_core_tests
  SOURCES identifier_core_test.cpp identification_report_test.cpp
  LIBS flexarm_identifier_core
  LABELS unit)
