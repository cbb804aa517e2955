vfkit_add_plugin(planar_nlink KIND robot SOURCES planar_nlink.cpp
                 TEST planar_nlink_test.cpp TEST_LINK vfkit_test_support)
