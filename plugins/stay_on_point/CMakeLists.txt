vfkit_add_plugin(stay_on_point KIND primitive SOURCES stay_on_point.cpp
                 TEST stay_on_point_test.cpp TEST_LINK vfkit_test_support)
