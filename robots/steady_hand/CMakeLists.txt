vfkit_add_plugin(steady_hand KIND robot SOURCES steady_hand.cpp
                 TEST steady_hand_test.cpp TEST_LINK vfkit_test_support)
