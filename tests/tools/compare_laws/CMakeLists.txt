# The comparison of the learning laws: its convergence judgement, the experiment per law, and
# flexarm-compare-laws as a user runs it.
flexarm_add_test(NAME compare_laws_tests
  SOURCES law_comparison_test.cpp compare_laws_tool_test.cpp
  LIBS flexarm_compare_laws flexarm_e2e_support
  LABELS unit)
add_dependencies(compare_laws_tests flexarm-compare-laws)
