# The results report: flexarm-design's report keys (unit) and, label report, the figures,
# report.html (headless Chromium where installed), the CSV export, tools/lab's wiring and the
# estimator study and the comparison of the learning laws, each case of test_report.py on its
# own DDS domain (191-199).
flexarm_add_test(NAME design_report_keys_tests
  SOURCES design_report_keys_test.cpp
  LIBS flexarm_common
  LABELS unit)
add_dependencies(design_report_keys_tests flexarm-design)

set(FLEXARM_REPORT_TEST ${CMAKE_CURRENT_SOURCE_DIR}/test_report.py)
foreach(case_domain Figures:191 ReportHtmlChromium:192 Export:193 LabRun:194 Study:195
    SkipIdentify:196 Attempts:197 ManyRigs:198 CompareLaws:199)
  string(REPLACE ":" ";" pair ${case_domain})
  list(GET pair 0 case)
  list(GET pair 1 domain)
  add_test(NAME report_${case} COMMAND /usr/bin/python3 ${FLEXARM_REPORT_TEST} ${case})
  set_tests_properties(report_${case} PROPERTIES
    LABELS report
    TIMEOUT 900
    ENVIRONMENT "FLEXARM_SOURCE_DIR=${PROJECT_SOURCE_DIR};FLEXARM_BIN_DIR=${CMAKE_BINARY_DIR}/bin;FLEXARM_TEST_DOMAIN=${domain}"
    SKIP_REGULAR_EXPRESSION "skipped: Debian's chromium is not installed")
endforeach()
