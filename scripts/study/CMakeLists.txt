# Measurement studies (not part of the normal build or CI): build on demand, e.g.
#   cmake --build build --target pdeanim_skinning_study
add_executable(pdeanim_skinning_study EXCLUDE_FROM_ALL skinning_study.cpp)
target_link_libraries(pdeanim_skinning_study PRIVATE pdeanim_tools pdeanim_codec Eigen3::Eigen)
# 'TOPO' methods x triangle orders (format 2.2): README.md "TOPO study".
add_executable(pdeanim_topo_study EXCLUDE_FROM_ALL topo_study.cpp)
target_link_libraries(pdeanim_topo_study PRIVATE pdeanim_tools pdeanim_format PkgConfig::ZSTD)
