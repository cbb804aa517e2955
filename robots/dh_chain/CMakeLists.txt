vfkit_add_plugin(dh_chain KIND robot SOURCES dh_chain.cpp
                 TEST dh_chain_test.cpp TEST_LINK vfkit_test_support)
