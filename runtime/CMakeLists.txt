# runtime/: what a player links with format/ (spec §12): the closed-form model and the
# Evaluator (evaluate, basis, motion), and the C API (pdeanim.h). No Eigen, no encoder, no I/O
# but the C API's pdeanim_open_file.
#   pdeanim_runtime  the Evaluator (C++; the encoder verifies its bound with it)
#   pdeanim_c        the C API over it
#   pdeanim_shared / pdeanim_static  the installable libpdeanim.so / .a (format + runtime + C API)
# The Evaluator's sources, also compiled by tests/fuzz (with coverage) and web/build.sh.
set(PDEANIM_RUNTIME_SOURCES evaluate.cpp evaluate_static.cpp evaluate_resolve.cpp evaluate_kernel.cpp evaluate_grid.cpp
  evaluate_motion.cpp basis.cpp motion.cpp frame_sampler.cpp decoder.cpp)
list(TRANSFORM PDEANIM_RUNTIME_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
set(PDEANIM_RUNTIME_SOURCES ${PDEANIM_RUNTIME_SOURCES} PARENT_SCOPE)
add_library(pdeanim_runtime STATIC ${PDEANIM_RUNTIME_SOURCES})
target_include_directories(pdeanim_runtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pdeanim_runtime PUBLIC pdeanim_format Threads::Threads)
# The spec's binary32/binary64 expressions, evaluated as written: no fused multiply-add even
# when the build targets a CPU that has one (-march=native), so every build gives the same bits.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(pdeanim_runtime PRIVATE -ffp-contract=off)
endif()

# pdeanim.h's PDEANIM_VERSION_MAJOR/MINOR/PATCH are the project's version (it is installed
# as it is, not configured): a mismatch fails the configure step.
foreach(part MAJOR MINOR PATCH)
  file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/pdeanim.h line REGEX "^#define PDEANIM_VERSION_${part} ")
  string(REGEX REPLACE "^#define PDEANIM_VERSION_${part} +([0-9]+).*" "\\1" value "${line}")
  if(NOT value STREQUAL "${PROJECT_VERSION_${part}}")
    message(FATAL_ERROR "runtime/pdeanim.h: PDEANIM_VERSION_${part} is '${value}', the project's version is ${PROJECT_VERSION}")
  endif()
endforeach()

# The C API: format/ + the Evaluator (pdeanim_runtime), nothing
# else (no encoder, no Eigen). scripts/test.sh builds it alone (PDEANIM_RUNTIME_ONLY).
add_library(pdeanim_c STATIC pdeanim_capi.cpp)
target_include_directories(pdeanim_c PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pdeanim_c PUBLIC pdeanim_runtime pdeanim_format)

# The installable runtime: format/ + the Evaluator + the C API in one library, shared
# (libpdeanim.so, exporting only the pdeanim_* functions of pdeanim.h, versioned by
# pdeanim.map) and static (libpdeanim.a). The C API is the only interface they promise.
set(PDEANIM_RUNTIME_OBJECTS $<TARGET_OBJECTS:pdeanim_format> $<TARGET_OBJECTS:pdeanim_runtime>
  $<TARGET_OBJECTS:pdeanim_c>)
add_library(pdeanim_shared SHARED ${PDEANIM_RUNTIME_OBJECTS})
add_library(pdeanim_static STATIC ${PDEANIM_RUNTIME_OBJECTS})
foreach(t pdeanim_shared pdeanim_static)
  set_target_properties(${t} PROPERTIES OUTPUT_NAME pdeanim LINKER_LANGUAGE CXX
    ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
  target_include_directories(${t} INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
endforeach()
set_target_properties(pdeanim_shared PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pdeanim.map)
target_link_options(pdeanim_shared PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/pdeanim.map
  -Wl,--no-undefined)
target_link_libraries(pdeanim_shared PRIVATE PkgConfig::ZSTD PkgConfig::XXHASH meshoptimizer::meshoptimizer
  Threads::Threads)
# A static consumer links what the objects need (find_dependency in pdeanimConfig.cmake),
# the C++ runtime included, so that a C program can link it.
target_link_libraries(pdeanim_static INTERFACE $<BUILD_INTERFACE:PkgConfig::ZSTD> $<BUILD_INTERFACE:PkgConfig::XXHASH>
  $<INSTALL_INTERFACE:zstd> $<INSTALL_INTERFACE:xxhash> meshoptimizer::meshoptimizer Threads::Threads stdc++ m)

install(TARGETS pdeanim_shared pdeanim_static EXPORT pdeanimTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES pdeanim.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT pdeanimTargets NAMESPACE pdeanim:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pdeanim)
include(CMakePackageConfigHelpers)
configure_package_config_file(pdeanimConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/pdeanimConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pdeanim)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pdeanimConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pdeanimConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/pdeanimConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pdeanim)
file(RELATIVE_PATH PDEANIM_PC_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
configure_file(pdeanim.pc.in ${CMAKE_CURRENT_BINARY_DIR}/pdeanim.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pdeanim.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
