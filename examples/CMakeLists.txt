# Example programs double as tests: each must build and run.
foreach(name coil_design)
  add_executable(example_${name} ${name}.c)
  target_link_libraries(example_${name} PRIVATE libfelds)
  add_test(NAME example_${name} COMMAND example_${name})
  set_tests_properties(example_${name} PROPERTIES PASS_REGULAR_EXPRESSION "1100 turns")
endforeach()
