# Fuzz targets for felds's readers (docs/errors.md). With FELDS_FUZZ (clang) each is a
# libFuzzer program (scripts/fuzz.sh runs them); in every build each is also a replay program
# that ctest runs over its seed corpus, so that what was found once stays fixed.
set(FELDS_FUZZ_TARGETS config quantity tables checkpoint loadcell tracking image detect)
foreach(name ${FELDS_FUZZ_TARGETS})
  if(FELDS_FUZZ)
    add_executable(fuzz_${name} ${name}.c input.c)
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  else()
    add_executable(fuzz_${name} ${name}.c input.c replay.c)
  endif()
  target_link_libraries(fuzz_${name} PRIVATE libfelds)
  if(name STREQUAL image AND TARGET felds-media) # PNG and TIFF are read by the module
    add_dependencies(fuzz_${name} felds-media)
  endif()
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  if(NOT FELDS_FUZZ)
    add_test(NAME fuzz_corpus_${name} COMMAND fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    set_tests_properties(fuzz_corpus_${name} PROPERTIES LABELS unit)
  endif()
endforeach()
