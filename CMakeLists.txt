cmake_minimum_required(VERSION 3.18)
project(pdeanim VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_C_STANDARD 99)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(PDEANIM_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(PDEANIM_WERROR "Treat compiler warnings as errors (scripts/test.sh sets it)" OFF)
option(PDEANIM_BUILD_TOOLS "Build the CLI and tools/ (needs tinygltf, CLI11)" ON)
option(PDEANIM_BUILD_BENCH "Build the baselines and bench, bench-decode, demo (needs Draco)" ON)
option(PDEANIM_BUILD_TESTS "Build the tests" ON)
# Only what a game or web runtime links: format/, the Evaluator and the C API. Finds no
# Eigen and builds no encoder; its one test evaluates the golden files through the C API.
option(PDEANIM_RUNTIME_ONLY "Build only the runtime (format + Evaluator + C API), without Eigen" OFF)

include(GNUInstallDirs)
add_compile_options(-Wall -Wextra)
if(PDEANIM_WERROR)
  add_compile_options(-Werror)
endif()
if(PDEANIM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(NOT PDEANIM_RUNTIME_ONLY)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
find_package(Threads REQUIRED)
# format/ ('TOPO' "Topology_Method" 1, format 2.2): also in the runtime-only build.
find_package(meshoptimizer REQUIRED)

add_subdirectory(format)
add_subdirectory(runtime)
if(PDEANIM_RUNTIME_ONLY)
  enable_testing()
  add_executable(pdeanim_runtime_smoke tests/runtime/capi/runtime_smoke.c)
  set_target_properties(pdeanim_runtime_smoke PROPERTIES LINKER_LANGUAGE CXX)
  target_link_libraries(pdeanim_runtime_smoke PRIVATE pdeanim_c m)
  set(GOLDEN ${PROJECT_SOURCE_DIR}/tests/data)
  add_test(NAME runtime_only_golden COMMAND pdeanim_runtime_smoke ${GOLDEN}/v2.2/chains-raw.pdeanim
    ${GOLDEN}/v2.1/tiny-coded-raw.pdeanim
    ${GOLDEN}/v2.1/tiny.pdeanim ${GOLDEN}/v2.1/motion.pdeanim ${GOLDEN}/v2.1/grid-raw.pdeanim
    ${GOLDEN}/v2.0/motion.pdeanim ${GOLDEN}/v2.0/tiny.pdeanim ${GOLDEN}/v1.0/tiny.pdeanim
    ${GOLDEN}/v2.2/topo-raw.pdeanim)
  set_tests_properties(runtime_only_golden PROPERTIES LABELS runtime)
  return()
endif()
add_subdirectory(codec)
if(PDEANIM_BUILD_TOOLS)
  add_subdirectory(tools)
  add_subdirectory(blender)  # the Blender add-on's installable zip
endif()
if(PDEANIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
