vfkit_add_plugin(follow_input KIND primitive SOURCES follow_input.cpp
                 TEST follow_input_test.cpp TEST_LINK vfkit_test_support)
