if(NOT CMOCKA_FOUND)
  message(WARNING "cmocka not found: unit tests are not built (install libcmocka-dev)")
  return()
endif()

set(unit_tests units format config coil field magnetics probe table launcher sec ode flight study
  camera loadcell dsp track detect fit design report)
if(FELDS_PLOT)
  list(APPEND unit_tests output) # its figures
endif()
if(FELDS_FEM)
  list(APPEND unit_tests fem)
endif()
if(FELDS_MEDIA)
  list(APPEND unit_tests media image)
endif()
foreach(name ${unit_tests})
  add_executable(test_${name} test_${name}.c)
  target_link_libraries(test_${name} PRIVATE libfelds PkgConfig::CMOCKA PkgConfig::GSL m)
  target_compile_definitions(test_${name} PRIVATE FELDS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_test(NAME ${name} COMMAND test_${name})
  set_tests_properties(${name} PROPERTIES LABELS unit)
endforeach()

if(FELDS_MEDIA) # clips and images written by the tests with FFmpeg's, libpng's, libtiff's own
  target_link_libraries(test_detect PRIVATE PkgConfig::MEDIA)
  target_link_libraries(test_image PRIVATE PkgConfig::MEDIA)
  target_compile_definitions(test_detect PRIVATE FELDS_TEST_VIDEO=1)
endif()

if(OpenMP_C_FOUND) # the stand-in built on one thread and on two
  target_link_libraries(test_magnetics PRIVATE OpenMP::OpenMP_C)
endif()

add_test(NAME exported_symbols COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/symbols.sh
         $<TARGET_FILE:libfelds> ${CMAKE_SOURCE_DIR})
set_tests_properties(exported_symbols PROPERTIES LABELS unit)
if(NOT FELDS_SANITIZE) # the example is built without the sanitizer runtime
  add_test(NAME install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install.sh ${CMAKE_BINARY_DIR}
         ${CMAKE_SOURCE_DIR})
  set_tests_properties(install PROPERTIES LABELS unit)
endif()
# The CLI tests and the answer files are of the whole felds, with figures and the FEM.
# The CLI's cache (the pot core's force table) is the build's own, filled once by the first
# test, so that the others find it there instead of each making it at once.
set(test_cache "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-cache")
if(FELDS_PLOT AND FELDS_FEM)
  add_test(NAME cache COMMAND $<TARGET_FILE:felds> fly --json)
  set_tests_properties(cache PROPERTIES ENVIRONMENT "${test_cache}" FIXTURES_SETUP cache
                       TIMEOUT 600 LABELS cli)
  # The CLI tests, one ctest entry per part (label cli), each bounded in time.
  set(cli_parts basics options magnetics launcher_sec flight studies design fem demo)
  if(FELDS_MEDIA)
    list(APPEND cli_parts sensors track fit report)
  endif()
  foreach(part ${cli_parts})
    add_test(NAME cli_${part} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/${part}.sh
             $<TARGET_FILE:felds> ${CMAKE_SOURCE_DIR})
    set_tests_properties(cli_${part} PROPERTIES LABELS cli TIMEOUT 600 ENVIRONMENT "${test_cache}"
                         FIXTURES_REQUIRED cache)
  endforeach()
  # The answer files hold the ordinary build's last digits (the sanitizer build's code differs in
  # them, e.g. in the SEC's eigenvalues); tests/cli/ runs the same commands under the sanitizers.
  # The whole demo records and analyses a drop: minutes under the sanitizers, whose run of
  # tests/cli/report.sh covers that code on a short recording.
  # So does the tutorial's: its commands, in order (docs/tutorial.md); and the round trip of
  # the whole recorded campaign through felds report (tests/cli/roundtrip.sh).
  if(FELDS_MEDIA AND NOT FELDS_SANITIZE)
    foreach(part story tutorial roundtrip)
      add_test(NAME cli_${part} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/${part}.sh
               $<TARGET_FILE:felds> ${CMAKE_SOURCE_DIR})
      set_tests_properties(cli_${part} PROPERTIES LABELS cli TIMEOUT 900
                           ENVIRONMENT "${test_cache}" FIXTURES_REQUIRED cache)
    endforeach()
  endif()
  if(NOT FELDS_SANITIZE)
    add_test(NAME golden COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/golden.sh $<TARGET_FILE:felds>
             ${CMAKE_SOURCE_DIR})
    set_tests_properties(golden PROPERTIES LABELS cli TIMEOUT 300 ENVIRONMENT "${test_cache}"
                         FIXTURES_REQUIRED cache)
  endif()
endif()
if(NOT FELDS_PLOT AND NOT FELDS_FEM)
  add_test(NAME cli_minimal COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/minimal.sh
           $<TARGET_FILE:felds> ${CMAKE_SOURCE_DIR})
  set_tests_properties(cli_minimal PROPERTIES LABELS cli TIMEOUT 300 ENVIRONMENT "${test_cache}")
endif()

# The tiers: `ctest -L unit` is the library's own tests (about a minute on two cores, the
# local loop), `-L cli` the felds command's, and `-L slow` those of them that take over half
# a minute (the whole campaign's round trip, the demo's story, the tutorial, the design
# studies, every option's check); the README's command runs them all.
foreach(name cli_roundtrip cli_story cli_tutorial cli_design cli_options)
  if(TEST ${name})
    set_tests_properties(${name} PROPERTIES LABELS "cli;slow")
  endif()
endforeach()
