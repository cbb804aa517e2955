vfkit_add_plugin(lsi KIND solver
  SOURCES lsi.cpp
  TEST lsi_test.cpp
  TEST_LINK vfkit_test_support)
# The self-check test asks qp for a second opinion.
if(TARGET lsi_test)
  add_dependencies(lsi_test qp)
endif()
