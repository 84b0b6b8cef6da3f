cmake_minimum_required(VERSION 3.20)
project(felds VERSION 0.1.0 DESCRIPTION "Electromagnetic soft docking in microgravity" LANGUAGES C)

option(FELDS_WERROR "Treat warnings as errors" OFF)
option(FELDS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FELDS_FUZZ "Build the fuzz targets with libFuzzer (clang; scripts/fuzz.sh)" OFF)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(YAML REQUIRED IMPORTED_TARGET yaml-0.1)
pkg_check_modules(FFTW REQUIRED IMPORTED_TARGET fftw3)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
pkg_check_modules(CMOCKA IMPORTED_TARGET cmocka)
# Optional parts, on by default: without them libfelds builds and runs, and the calls that
# need them return FELDS_ERR_UNSUPPORTED.
option(FELDS_PLOT "Figures (PNG, SVG, PDF) through PLplot's cairo driver" ON)
option(FELDS_FEM "The FEM for iron-core magnets through Gmsh and CHOLMOD" ON)
option(FELDS_MEDIA "Images and videos through libpng, libtiff and FFmpeg's libraries" ON)
if(FELDS_PLOT)
  pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
endif()
if(FELDS_MEDIA)
  pkg_check_modules(MEDIA REQUIRED IMPORTED_TARGET libpng libtiff-4 libavformat libavcodec
    libswscale libavutil)
endif()
if(FELDS_FEM)
  # The FEM's mesher (Gmsh's C API) and sparse Cholesky (SuiteSparse CHOLMOD): Debian's
  # libgmsh-dev and libsuitesparse-dev, which ship no pkg-config files.
  find_path(GMSH_INCLUDE_DIR gmshc.h REQUIRED)
  find_library(GMSH_LIBRARY gmsh REQUIRED)
  find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
  find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
endif()
find_package(OpenMP COMPONENTS C)
option(FELDS_MPI "Build felds montecarlo with MPI when Open MPI is found" ON)
if(FELDS_MPI)
  find_package(MPI COMPONENTS C)
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
if(FELDS_WERROR)
  add_compile_options(-Werror)
endif()
if(FELDS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FELDS_FUZZ) # the library instrumented for the fuzzer's coverage and checked by the sanitizers
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# The built-in experiment: data/felds2014.yaml compiled into the library as a string.
set(FELDS_BUILTIN_YAML ${CMAKE_SOURCE_DIR}/data/felds2014.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${FELDS_BUILTIN_YAML})
file(READ ${FELDS_BUILTIN_YAML} FELDS_YAML_HEX HEX)
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," FELDS_YAML_BYTES "${FELDS_YAML_HEX}")
configure_file(src/builtin.c.in ${CMAKE_BINARY_DIR}/generated/builtin.c @ONLY)

set(FELDS_SOURCES
  src/status.c src/units.c src/config.c src/coil.c src/elliptic.c src/quadrature.c src/field.c
  src/probe.c src/magnet.c src/surrogate.c src/table.c src/launcher.c src/impact.c src/sec.c src/ode.c src/flight.c src/study.c src/reach.c src/fieldmap.c src/internal.c src/textin.c src/series.c src/cache.c src/campaign.c src/fem.c src/contour.c src/output.c src/plot.c src/module.c src/format.c src/camera.c src/yamlin.c src/recordings.c src/render.c src/media.c src/loadcell.c src/synth.c src/dsp.c src/track.c src/calib.c src/smooth.c src/fit.c src/report.c src/design.c
  ${CMAKE_BINARY_DIR}/generated/builtin.c)

add_library(libfelds SHARED ${FELDS_SOURCES})
# The sphere's surface projection and the field's stand-in are the force tables' inner loops,
# the integrator, the flight's forces, the table's look-up and the SEC's contact a Monte
# Carlo's, the renderer's pixel loop a recording's, the detector's gradient a frame's: -O3
# vectorises their element-wise sums and unrolls their short loops (no sum is reordered:
# the numbers stay the same).
set_source_files_properties(src/probe.c src/surrogate.c src/ode.c src/flight.c src/table.c
  src/sec.c src/render.c src/track.c PROPERTIES COMPILE_OPTIONS -O3)
set_target_properties(libfelds PROPERTIES OUTPUT_NAME felds VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR} C_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_include_directories(libfelds PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(libfelds PRIVATE PkgConfig::YAML PkgConfig::GSL PkgConfig::FFTW
  PkgConfig::NLOPT m)
target_link_libraries(libfelds PRIVATE ${CMAKE_DL_LIBS})

# The heavy dependencies live in modules that libfelds loads when a call first needs them
# (felds/module.h): felds-NAME.so in felds-modules/ beside the library.
set(FELDS_MODULE_DIR ${CMAKE_BINARY_DIR}/felds-modules)
function(felds_module name)
  add_library(felds-${name} MODULE ${ARGN})
  set_target_properties(felds-${name} PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${FELDS_MODULE_DIR} INSTALL_RPATH "${CMAKE_INSTALL_FULL_LIBDIR}")
  target_link_libraries(felds-${name} PRIVATE libfelds m)
  install(TARGETS felds-${name} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/felds-modules)
endfunction()
if(FELDS_PLOT)
  felds_module(plot src/mod_plot.c)
  target_link_libraries(felds-plot PRIVATE PkgConfig::PLPLOT)
  target_compile_definitions(libfelds PRIVATE FELDS_HAVE_PLOT)
endif()
if(FELDS_MEDIA)
  felds_module(media src/mod_media.c)
  target_link_libraries(felds-media PRIVATE PkgConfig::MEDIA)
  target_compile_definitions(libfelds PRIVATE FELDS_HAVE_MEDIA)
endif()
if(FELDS_FEM)
  felds_module(fem src/mod_fem.c src/internal.c)
  target_link_libraries(felds-fem PRIVATE ${GMSH_LIBRARY} ${CHOLMOD_LIBRARY})
  target_include_directories(felds-fem PRIVATE ${GMSH_INCLUDE_DIR} ${CHOLMOD_INCLUDE_DIR})
  target_compile_definitions(libfelds PRIVATE FELDS_HAVE_FEM)
endif()
if(OpenMP_C_FOUND)
  target_link_libraries(libfelds PRIVATE OpenMP::OpenMP_C)
endif()
target_compile_definitions(libfelds PRIVATE FELDS_VERSION="${PROJECT_VERSION}")

add_executable(felds cli/main.c cli/cli.c cli/values.c cli/json.c cli/progress.c
  cli/cmd_config.c cli/cmd_coil.c cli/cmd_demo.c cli/cmd_field.c
  cli/cmd_table.c cli/cmd_bench.c cli/cmd_gun.c cli/cmd_sec.c cli/points.c cli/cmd_fly.c cli/cmd_campaign.c cli/cmd_sweep.c cli/cmd_fem.c cli/cmd_synth.c cli/cmd_loadcell.c cli/cmd_track.c cli/cmd_fit.c cli/cmd_report.c
  cli/cmd_design.c)
target_link_libraries(felds PRIVATE libfelds m)
if(OpenMP_C_FOUND)
  target_link_libraries(felds PRIVATE OpenMP::OpenMP_C)
endif()
if(MPI_C_FOUND)
  felds_module(mpi cli/mod_mpi.c)
  target_link_libraries(felds-mpi PRIVATE MPI::MPI_C)
  target_compile_definitions(felds PRIVATE FELDS_HAVE_MPI)
endif()
target_compile_definitions(felds PRIVATE FELDS_VERSION="${PROJECT_VERSION}")
foreach(m plot fem mpi media)
  if(TARGET felds-${m})
    add_dependencies(felds felds-${m}) # the CLI is whole only with them
  endif()
endforeach()
set_target_properties(felds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}
  INSTALL_RPATH "${CMAKE_INSTALL_FULL_LIBDIR}")

configure_file(felds.pc.in ${CMAKE_BINARY_DIR}/felds.pc @ONLY)
install(TARGETS libfelds felds
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/felds DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_BINARY_DIR}/felds.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(FILES data/felds2014.yaml DESTINATION ${CMAKE_INSTALL_DATADIR}/felds/examples)

# the yardstick for felds field --points (bench/run.sh)
add_executable(loop_points bench/loop_points.c)
target_link_libraries(loop_points PRIVATE libfelds)
set_target_properties(loop_points PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)

enable_testing()
add_subdirectory(tests)
add_subdirectory(fuzz)
add_subdirectory(examples)
