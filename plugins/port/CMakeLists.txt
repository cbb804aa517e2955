vfkit_add_plugin(port KIND primitive SOURCES port.cpp TEST port_test.cpp
                 TEST_LINK vfkit_test_support)
