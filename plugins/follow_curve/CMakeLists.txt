vfkit_add_plugin(follow_curve KIND primitive SOURCES follow_curve.cpp curves.cpp
                 TEST follow_curve_test.cpp curves.cpp TEST_LINK vfkit_test_support)
