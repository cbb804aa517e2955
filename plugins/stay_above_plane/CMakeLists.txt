vfkit_add_plugin(stay_above_plane KIND primitive SOURCES stay_above_plane.cpp
                 TEST stay_above_plane_test.cpp TEST_LINK vfkit_test_support)
