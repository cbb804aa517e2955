vfkit_add_plugin(move_along_line KIND primitive SOURCES move_along_line.cpp
                 TEST move_along_line_test.cpp TEST_LINK vfkit_test_support)
