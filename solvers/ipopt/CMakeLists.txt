# Ipopt 3.11 (Debian coinor-libipopt-dev) through pkg-config; its headers are included as
# system headers (they do not build warning-free with -Wextra).
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

vfkit_add_plugin(ipopt KIND solver SOURCES ipopt.cpp LINK PkgConfig::IPOPT
                 TEST ipopt_test.cpp TEST_LINK vfkit_test_support)
# The cross-check against sqp loads that plugin too.
if(TARGET ipopt_test)
  add_dependencies(ipopt_test sqp)
endif()
