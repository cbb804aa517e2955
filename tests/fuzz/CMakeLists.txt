# Fuzz targets (issue 7), one file per target, each defining LLVMFuzzerTestOneInput:
#   fuzz_assembly   fixture-assembly file -> load_assembly -> Controller -> two cycles
#   fuzz_qp_dump    QP dump file -> load_problem -> round trip -> qp solve
#   fuzz_qp_solver  bytes -> small strictly convex QP -> qp (3 settings) and lsi vs an oracle
#   fuzz_nonlinear  bytes -> small convex nonlinear problem -> sqp (several settings), judged
#                   by duality-gap and Farkas certificates
#   fuzz_protocol   bytes -> the serve link's decoder (round trip) -> a ServeSession of a
#                   planar arm: a hold never commands motion, dq is always finite
# With VFKIT_FUZZ (clang) they are libFuzzer programs (tools/fuzz.sh runs them). In the normal
# build the same entry points are linked with replay_main.cpp and ctest replays the seed corpus
# (corpus/<target>/) and every saved crash input (regressions/<target>/) through them (label
# `fuzz`), so an input that once crashed a target stays a test.

set(vfkit_fuzz_targets assembly qp_dump qp_solver nonlinear protocol)

# Every plugin of the tree (folder name = plugin id), for the loader target.
set(vfkit_fuzz_all_plugins "")
foreach(kind_dir plugins solvers robots)
  file(GLOB dirs LIST_DIRECTORIES true "${PROJECT_SOURCE_DIR}/${kind_dir}/*")
  foreach(dir IN LISTS dirs)
    get_filename_component(id "${dir}" NAME)
    if(TARGET ${id})
      list(APPEND vfkit_fuzz_all_plugins ${id})
    endif()
  endforeach()
endforeach()
set(vfkit_fuzz_plugins_assembly ${vfkit_fuzz_all_plugins})
set(vfkit_fuzz_plugins_qp_dump qp)
set(vfkit_fuzz_plugins_qp_solver qp lsi)
set(vfkit_fuzz_sources_qp_solver qp_oracle.cpp)
set(vfkit_fuzz_plugins_nonlinear sqp)
set(vfkit_fuzz_plugins_protocol planar_nlink stay_above_plane follow_input qp)
set(vfkit_fuzz_sources_nonlinear nlp_oracle.cpp)
if(VFKIT_FUZZ)
  # The oracles are not under test: no coverage (their loops would drown the solvers' features
  # and slow libFuzzer tenfold) and no sanitizers.
  set_source_files_properties(qp_oracle.cpp nlp_oracle.cpp PROPERTIES
    COMPILE_OPTIONS "-fno-sanitize=fuzzer-no-link,address,undefined"
    # clang refuses a precompiled header built with other sanitizer flags.
    SKIP_PRECOMPILE_HEADERS ON)
endif()

foreach(target IN LISTS vfkit_fuzz_targets)
  set(exe fuzz_${target})
  if(VFKIT_FUZZ)
    add_executable(${exe} fuzz_${target}.cpp ${vfkit_fuzz_sources_${target}})
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${exe} fuzz_${target}.cpp ${vfkit_fuzz_sources_${target}} replay_main.cpp)
  endif()
  target_link_libraries(${exe} PRIVATE vfkit::core)
  if(target STREQUAL "assembly")
    target_link_libraries(${exe} PRIVATE vfkit::sim)  # its scenario check
  endif()
  add_dependencies(${exe} ${vfkit_fuzz_plugins_${target}})
  if(NOT VFKIT_FUZZ)
    add_test(NAME ${exe}_replay
             COMMAND ${exe} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target})
    set_tests_properties(${exe}_replay PROPERTIES LABELS "fuzz" TIMEOUT 300)
  endif()
endforeach()
