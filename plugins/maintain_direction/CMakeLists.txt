vfkit_add_plugin(maintain_direction KIND primitive SOURCES maintain_direction.cpp
                 TEST maintain_direction_test.cpp TEST_LINK vfkit_test_support)
