vfkit_add_plugin(qp KIND solver
  SOURCES qp.cpp dual_active_set.cpp
  TEST qp_test.cpp dual_active_set.cpp
  TEST_LINK vfkit_test_support)
