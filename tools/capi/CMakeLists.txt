# The runtime library with the C API: format/ + the Evaluator (pdeanim_runtime), nothing
# else (no encoder, no Eigen). scripts/test.sh builds it alone (PDEANIM_RUNTIME_ONLY).
add_library(pdeanim_c STATIC pdeanim_capi.cpp)
target_include_directories(pdeanim_c PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pdeanim_c PUBLIC pdeanim_runtime pdeanim_format)
