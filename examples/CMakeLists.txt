# Example programs double as tests: each must build and run.
foreach(name coil_design)
  add_executable(example_${name} ${name}.c)
  target_link_libraries(example_${name} PRIVATE libfelds)
  add_test(NAME example_${name} COMMAND example_${name})
  set_tests_properties(example_${name} PROPERTIES PASS_REGULAR_EXPRESSION "1100 turns")
endforeach()

add_executable(example_design_optimise design_optimise.c)
target_link_libraries(example_design_optimise PRIVATE libfelds)
add_test(NAME example_design_optimise COMMAND example_design_optimise)
set_tests_properties(example_design_optimise PROPERTIES
  PASS_REGULAR_EXPRESSION "outer radius 59\\.[0-9] mm.*reach 38\\.90 mm" TIMEOUT 300)

add_executable(example_force_table force_table.c)
target_link_libraries(example_force_table PRIVATE libfelds)
add_test(NAME example_force_table COMMAND example_force_table)
set_tests_properties(example_force_table PROPERTIES
  PASS_REGULAR_EXPRESSION "table 51 x 51.*through the table: docked" TIMEOUT 120)

if(FELDS_FEM) # the built-in experiment's pot core needs it
  add_executable(example_capture_probability capture_probability.c)
  target_link_libraries(example_capture_probability PRIVATE libfelds)
  # once afresh, then resumed from the complete checkpoint: the same answer both times (the
  # pot core's table stays in felds-cache/ from the first run on)
  add_test(NAME example_capture_probability
           COMMAND sh -c "rm -f capture.ckpt && $<TARGET_FILE:example_capture_probability> > a.txt && $<TARGET_FILE:example_capture_probability> > b.txt && cmp a.txt b.txt && cat a.txt")
  set_tests_properties(example_capture_probability PROPERTIES
    PASS_REGULAR_EXPRESSION "drop2: docked.*2000 runs: p_docked [01]\\.[0-9]+" TIMEOUT 600)
  add_executable(example_fem_force_curve fem_force_curve.c)
  target_link_libraries(example_fem_force_curve PRIVATE libfelds)
  add_test(NAME example_fem_force_curve COMMAND example_fem_force_curve)
  set_tests_properties(example_fem_force_curve PROPERTIES PASS_REGULAR_EXPRESSION "20.0 " TIMEOUT 300)
endif()

# the examples are the library's use: the unit tier (tests/CMakeLists.txt)
foreach(name coil_design design_optimise force_table capture_probability fem_force_curve)
  if(TEST example_${name})
    set_tests_properties(example_${name} PROPERTIES LABELS unit)
  endif()
endforeach()
