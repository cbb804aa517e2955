# NLopt's CMake package: the C library is NLopt::nlopt (Debian: libnlopt-dev, pulled in by
# libnlopt-cxx-dev, whose own package exports NLopt::nlopt_cxx). The plugin uses the C API.
find_package(NLopt 2.7 CONFIG REQUIRED)
if(TARGET NLopt::nlopt)
  set(vfkit_sqp_nlopt NLopt::nlopt)
else()
  set(vfkit_sqp_nlopt NLopt::nlopt_cxx)
endif()

vfkit_add_plugin(sqp KIND solver SOURCES sqp.cpp answer_check.cpp LINK ${vfkit_sqp_nlopt}
                 TEST sqp_test.cpp TEST_LINK vfkit_test_support)
# The end-to-end tests drive a controller with these plugins, and cross-check against ipopt.
if(TARGET sqp_test)
  add_dependencies(sqp_test ipopt planar_nlink stay_on_point follow_input)
endif()
