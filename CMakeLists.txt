cmake_minimum_required(VERSION 3.20)
project(oscillon VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -fno-math-errno -DNDEBUG")
add_compile_options(-Wall -Wextra)

find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PNG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)

execute_process(COMMAND git rev-parse --short HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE OSC_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT OSC_GIT_COMMIT)
  set(OSC_GIT_COMMIT "unknown")
endif()

# The libraries are also linked into the Python module (a shared object), so they are position
# independent; -fno-semantic-interposition keeps calls within a library as direct as in the
# executables (which Debian's compiler builds as PIE anyway).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)

# Dependencies run one way: core <- physics <- events <- sim (the engine);
# core <- analysis; sim <- io (formats, run files, checkpoints);
# {sim, analysis, io} <- output (observers that write a run directory) <- sweep <- app.
add_library(oscillon_core INTERFACE)
target_include_directories(oscillon_core INTERFACE src)
target_link_libraries(oscillon_core INTERFACE fmt::fmt)

file(GLOB ENGINE_SRC CONFIGURE_DEPENDS src/physics/*.cpp src/events/*.cpp src/sim/*.cpp)
add_library(oscillon_engine STATIC ${ENGINE_SRC})
target_link_libraries(oscillon_engine PUBLIC oscillon_core)

file(GLOB ANALYSIS_SRC CONFIGURE_DEPENDS src/analysis/*.cpp)
add_library(oscillon_analysis STATIC ${ANALYSIS_SRC})
target_link_libraries(oscillon_analysis PUBLIC oscillon_core PkgConfig::FFTW3)

file(GLOB IO_SRC CONFIGURE_DEPENDS src/io/*.cpp)
add_library(oscillon_io STATIC ${IO_SRC})
target_include_directories(oscillon_io PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(oscillon_io PUBLIC oscillon_engine tomlplusplus::tomlplusplus
                      nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES} PNG::PNG)
target_compile_definitions(oscillon_io PUBLIC OSC_VERSION="${PROJECT_VERSION}"
                           OSC_GIT_COMMIT="${OSC_GIT_COMMIT}")

file(GLOB OUTPUT_SRC CONFIGURE_DEPENDS src/output/*.cpp)
add_library(oscillon_output STATIC ${OUTPUT_SRC})
target_link_libraries(oscillon_output PUBLIC oscillon_io oscillon_analysis)

# Parameter sweeps (sweep files, point directories, the summary): output <- sweep <- app.
file(GLOB SWEEP_SRC CONFIGURE_DEPENDS src/sweep/*.cpp)
add_library(oscillon_sweep STATIC ${SWEEP_SRC})
target_link_libraries(oscillon_sweep PUBLIC oscillon_output)

# MPI (OpenMPI from Debian: openmpi-bin libopenmpi-dev) is optional: with it `oscillon sweep`
# under mpirun shares the points out across the ranks; without it the binary is the same less that.
option(OSCILLON_WITH_MPI "build oscillon sweep with MPI when an MPI library is found" ON)
if(OSCILLON_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
endif()

# A fixed engine trajectory for callgrind instruction counts (docs/performance.md).
add_executable(bench-callgrind bench/callgrind_trajectory.cpp)
target_link_libraries(bench-callgrind PRIVATE oscillon_io)
# The statistical regression test's reference values over seeds (docs/performance.md).
add_executable(bench-layer-statistics bench/layer_statistics.cpp)
target_link_libraries(bench-layer-statistics PRIVATE oscillon_engine)
target_include_directories(bench-layer-statistics PRIVATE tests/physics)

file(GLOB APP_SRC CONFIGURE_DEPENDS src/app/*.cpp)
if(APP_SRC)
  add_executable(oscillon ${APP_SRC})
  target_link_libraries(oscillon PRIVATE oscillon_sweep CLI11::CLI11 Threads::Threads)
  target_compile_definitions(oscillon PRIVATE OSC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  if(MPI_CXX_FOUND)
    target_link_libraries(oscillon PRIVATE MPI::MPI_CXX)
    target_compile_definitions(oscillon PRIVATE OSC_HAVE_MPI=1)
    message(STATUS "oscillon sweep: with MPI (${MPI_CXX_LIBRARIES})")
  else()
    message(STATUS "oscillon sweep: without MPI (install libopenmpi-dev to share sweeps across ranks)")
  endif()
endif()

# The Python module `oscillon` (pybind11 from Debian: python3-pybind11) for Debian's
# /usr/bin/python3: build/python/oscillon/ holds the package (src/python/oscillon/*.py, the readers of
# python/oscillon_io.py as oscillon.rundir, and the compiled oscillon._oscillon from
# src/python/); PYTHONPATH=build/python imports it, `make install` installs it.
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the module is built for")
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG REQUIRED)
set(OSC_PYTHON_PACKAGE ${CMAKE_BINARY_DIR}/python/oscillon)
pybind11_add_module(_oscillon NO_EXTRAS src/python/module.cpp src/python/simulation.cpp)  # NO_EXTRAS: no LTO
target_link_libraries(_oscillon PRIVATE oscillon_output)
set_target_properties(_oscillon PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${OSC_PYTHON_PACKAGE})
file(GLOB OSC_PYTHON_SOURCES CONFIGURE_DEPENDS src/python/oscillon/*.py)
set(OSC_PYTHON_COPIES)
foreach(src ${OSC_PYTHON_SOURCES} ${CMAKE_SOURCE_DIR}/python/oscillon_io.py)
  get_filename_component(name ${src} NAME)
  if(name STREQUAL "oscillon_io.py")
    set(name rundir.py)
  endif()
  add_custom_command(OUTPUT ${OSC_PYTHON_PACKAGE}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy ${src} ${OSC_PYTHON_PACKAGE}/${name} DEPENDS ${src})
  list(APPEND OSC_PYTHON_COPIES ${OSC_PYTHON_PACKAGE}/${name})
endforeach()
add_custom_target(oscillon_python ALL DEPENDS ${OSC_PYTHON_COPIES})
add_dependencies(_oscillon oscillon_python)

# make install: the binary, and the package where /usr/bin/python3 finds it (its site-packages).
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
                OUTPUT_VARIABLE OSC_PYTHON_SITE OUTPUT_STRIP_TRAILING_WHITESPACE)
set(OSCILLON_PYTHON_INSTALL_DIR ${OSC_PYTHON_SITE} CACHE PATH "where make install puts the oscillon package")
install(DIRECTORY ${OSC_PYTHON_PACKAGE} DESTINATION ${OSCILLON_PYTHON_INSTALL_DIR}
        PATTERN "__pycache__" EXCLUDE)
if(TARGET oscillon)
  install(TARGETS oscillon RUNTIME DESTINATION bin)
endif()

enable_testing()
include(GoogleTest)
# One test executable per file; tests/physics are labelled "physics".
# A test file links only the layer its name starts with (test_engine_*, test_analysis_*,
# test_io_*), so each layer's tests build on their own.
foreach(kind unit physics)
  file(GLOB TEST_SRC CONFIGURE_DEPENDS tests/${kind}/*.cpp)
  foreach(src ${TEST_SRC})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${kind}_${name} ${src})
    if(name MATCHES "^test_analysis_")
      set(layer oscillon_analysis)
    elseif(name MATCHES "^test_io_")
      set(layer oscillon_io)
    elseif(name MATCHES "^test_engine_")
      set(layer oscillon_engine)
    elseif(name MATCHES "^test_sweep_")
      set(layer oscillon_sweep)
    else()
      set(layer oscillon_output)
    endif()
    target_link_libraries(${kind}_${name} PRIVATE ${layer} GTest::gtest_main)
    target_include_directories(${kind}_${name} PRIVATE tests ${HDF5_INCLUDE_DIRS})
    target_compile_definitions(${kind}_${name} PRIVATE OSC_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data")
    gtest_discover_tests(${kind}_${name} PROPERTIES LABELS ${kind} DISCOVERY_TIMEOUT 60)
  endforeach()
endforeach()

# Python unit tests (tests/unit/test_*.py: python/paperlib's helpers, no binary; seconds). They
# need Debian's python3 (numpy, h5py, matplotlib); exit status 77: those are missing (skipped,
# with the missing package printed; under CI=true a failure, tests/unit/paper_module.py). Always
# registered: without the interpreter the test says so and is skipped the same way.
set(PAPER_PYTHON /usr/bin/python3 CACHE FILEPATH "python3 with numpy, h5py and matplotlib")
file(GLOB PY_UNIT_TESTS CONFIGURE_DEPENDS tests/unit/test_*.py)
foreach(t ${PY_UNIT_TESTS})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME unit_${name} COMMAND bash -c
           "if [ -x \"$0\" ]; then exec \"$0\" \"$1\"; fi; echo \"SKIP: $0 not found (apt-get install python3)\"; [ \"$CI\" = true ] && exit 1; exit 77"
           ${PAPER_PYTHON} ${t})
  set_tests_properties(unit_${name} PROPERTIES LABELS unit TIMEOUT 120 SKIP_RETURN_CODE 77
                       ENVIRONMENT "MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
endforeach()

# End-to-end tests run the real binary (tests/e2e/*.sh and *.py).
file(GLOB E2E_TESTS CONFIGURE_DEPENDS tests/e2e/test_*.sh)
foreach(t ${E2E_TESTS})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME e2e_${name} COMMAND bash ${t} $<TARGET_FILE:oscillon> ${CMAKE_SOURCE_DIR})
  # Exit status 77: the test cannot run here (e.g. no mpirun) and is reported as skipped; it
  # says which dependency is missing, and under CI=true fails instead (tests/e2e/lib.sh).
  set_tests_properties(e2e_${name} PROPERTIES LABELS e2e TIMEOUT 900 SKIP_RETURN_CODE 77)
endforeach()
# The Python module's tests (tests/e2e/python/test_*.py, pytest from python3-pytest) with
# /usr/bin/python3, the module from build/python and the binary.
file(GLOB PY_MODULE_TESTS CONFIGURE_DEPENDS tests/e2e/python/test_*.py)
foreach(t ${PY_MODULE_TESTS})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME python_${name} COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/tests/e2e/python)
  set_tests_properties(python_${name} PROPERTIES LABELS e2e TIMEOUT 900 ENVIRONMENT
    "PYTHONPATH=${CMAKE_BINARY_DIR}/python;OSCILLON_BINARY=$<TARGET_FILE:oscillon>;OSCILLON_BUILD=${CMAKE_BINARY_DIR};OSCILLON_SOURCE=${CMAKE_SOURCE_DIR};MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
endforeach()
# The sweep tests run two simulations at once: under ctest -j 2 they take both slots.
foreach(name test_sweep test_sweep_mpi test_sweep_settle test_maps_quick)
  if(TEST e2e_${name})
    set_tests_properties(e2e_${name} PROPERTIES PROCESSORS 2)
  endif()
endforeach()
