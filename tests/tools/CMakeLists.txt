# The design tool as a user runs it.
flexarm_add_test(NAME design_tool_tests
  SOURCES design_tool_test.cpp
  LIBS Eigen3::Eigen
  LABELS unit)
add_dependencies(design_tool_tests flexarm-design)
