add_library(vfkit_test_support STATIC support/allocation_counter.cpp)
target_include_directories(vfkit_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(vfkit_test_support PUBLIC ${CMAKE_DL_LIBS})
