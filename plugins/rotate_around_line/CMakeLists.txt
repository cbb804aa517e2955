vfkit_add_plugin(rotate_around_line KIND primitive SOURCES rotate_around_line.cpp
                 TEST rotate_around_line_test.cpp TEST_LINK vfkit_test_support)
