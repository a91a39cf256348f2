# pdeanim research: studies, their scripts and results. Its own CMake project over the
# product's libraries; the product's build and its test command never build it.
#   cmake -S research -B build-research -DCMAKE_BUILD_TYPE=Release
#   cmake --build build-research -j2 --target pdeanim_time_study
cmake_minimum_required(VERSION 3.18)
project(pdeanim_research LANGUAGES C CXX)

set(PDEANIM_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)  # the study programs, as research/README.md names them
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/.. pdeanim)
# Imported targets are visible only where they were found.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
find_package(draco REQUIRED)
find_package(meshoptimizer REQUIRED)

# Rigid parts vs blended frames (README.md "Skinning study").
add_executable(pdeanim_skinning_study skinning_study.cpp)
target_link_libraries(pdeanim_skinning_study PRIVATE pdeanim_tools pdeanim_codec Eigen3::Eigen)
# 'TOPO' methods x triangle orders (README.md "TOPO study").
add_executable(pdeanim_topo_study topo_study.cpp)
target_link_libraries(pdeanim_topo_study PRIVATE pdeanim_tools pdeanim_codec pdeanim_format PkgConfig::ZSTD
  meshoptimizer::meshoptimizer)
# Value-only and part-shared knots vs value + slope (README.md "Time-model study").
add_executable(pdeanim_time_study time_study.cpp)
target_link_libraries(pdeanim_time_study PRIVATE pdeanim_tools pdeanim_codec Eigen3::Eigen)
# Evaluator speed A/B between builds (README.md "Evaluator speed"). Links only the runtime.
add_executable(pdeanim_eval_bench eval_bench.cpp)
target_link_libraries(pdeanim_eval_bench PRIVATE pdeanim_runtime)

add_executable(pdeanim_decoder_load_bench decoder_load_bench.cpp)
target_link_libraries(pdeanim_decoder_load_bench PRIVATE pdeanim_runtime)
# Positions between source frames: closed form vs frame samples vs linear (README.md "Between frames").
add_executable(pdeanim_between_frames between_frames.cpp)
target_link_libraries(pdeanim_between_frames PRIVATE pdeanim_tools pdeanim_codec)
# Draco anchor study (bench/README.md "Draco anchor study"): libdraco only.
add_executable(pdeanim_draco_study draco_study.cpp)
target_link_libraries(pdeanim_draco_study PRIVATE draco::draco)
# q_study.cpp and streams_study.cpp measured the context variants of the 'SEGM' q values
# and the 'MOTN' stream; the product keeps only the format's contexts, so they build
# against the tree they were written for (README.md "Stream coding studies").
# Coders of the 'SEGR' q values, independent pages and 'MOTN' blocks (README.md "Page and coder study").
add_executable(pdeanim_page_study page_study.cpp)
target_link_libraries(pdeanim_page_study PRIVATE pdeanim_format PkgConfig::ZSTD)

# The scale benchmark's large inputs, written frame by frame (scripts/bench_scale.sh -g).
add_executable(pdeanim_scale_source scale_source.cpp)
target_link_libraries(pdeanim_scale_source PRIVATE pdeanim_tools pdeanim_codec)
# Segment and 'MOTN' load speed A/B between builds (README.md "Segment load speed"). Links only the format.
add_executable(pdeanim_load_bench load_bench.cpp)
target_link_libraries(pdeanim_load_bench PRIVATE pdeanim_format)
# The q values alone: the reference range decoder against the fast path (README.md "Segment load speed").
add_executable(pdeanim_q_decode_ab q_decode_ab.cpp)
target_link_libraries(pdeanim_q_decode_ab PRIVATE pdeanim_format)
# The format's "Q_Rans" and "Motion_Rans" class frequencies from finished files (README.md "The rANS codings of 2.4").
add_executable(pdeanim_q_table_train q_table_train.cpp)
target_link_libraries(pdeanim_q_table_train PRIVATE pdeanim_format)
