# Measurement studies (not part of the normal build or CI): build on demand, e.g.
#   cmake --build build --target pdeanim_skinning_study
add_executable(pdeanim_skinning_study EXCLUDE_FROM_ALL skinning_study.cpp)
target_link_libraries(pdeanim_skinning_study PRIVATE pdeanim_tools pdeanim_codec Eigen3::Eigen)
# 'TOPO' methods x triangle orders (format 2.2): README.md "TOPO study".
add_executable(pdeanim_topo_study EXCLUDE_FROM_ALL topo_study.cpp)
target_link_libraries(pdeanim_topo_study PRIVATE pdeanim_tools pdeanim_format PkgConfig::ZSTD)
# Time-model study (issue #8 item 4): value-only and part-shared knots vs value + slope.
#   cmake --build build --target pdeanim_time_study
add_executable(pdeanim_time_study EXCLUDE_FROM_ALL time_study.cpp)
target_link_libraries(pdeanim_time_study PRIVATE pdeanim_tools pdeanim_codec Eigen3::Eigen)
# Evaluator speed A/B between builds (README.md "Evaluator speed"): CPU time per evaluation
# and a hash of the decoded positions. Links only the runtime.
add_executable(pdeanim_eval_bench EXCLUDE_FROM_ALL eval_bench.cpp)
target_link_libraries(pdeanim_eval_bench PRIVATE pdeanim_runtime)
