# The runtime library with the C API: format/ + the Evaluator (pdeanim_runtime), nothing
# else (no encoder, no Eigen). scripts/test.sh builds it alone (PDEANIM_RUNTIME_ONLY).
add_library(pdeanim_c STATIC pdeanim_capi.cpp)
target_include_directories(pdeanim_c PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pdeanim_c PUBLIC pdeanim_runtime pdeanim_format)

# libpdeanim.so: the same C API as a shared library for hosts that load it at run time
# (the Blender add-on through ctypes). Only the pdeanim_* functions of pdeanim.h are
# exported (pdeanim.map); everything linked in statically stays local to it.
add_library(pdeanim_shared SHARED pdeanim_capi.cpp)
target_include_directories(pdeanim_shared PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pdeanim_shared PRIVATE pdeanim_runtime pdeanim_format)
set_target_properties(pdeanim_shared PROPERTIES
  OUTPUT_NAME pdeanim
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pdeanim.map)
target_link_options(pdeanim_shared PRIVATE "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/pdeanim.map"
                    "LINKER:--exclude-libs,ALL" "LINKER:--no-undefined")
