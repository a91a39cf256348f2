# codec/: the encoder, math only, never I/O (the runtime it verifies with is runtime/). Two
# libraries, so that each user links only what it needs:
#   pdeanim_codec    the encoder (curves, parts, grid, fitting with Eigen's QR) and its one
#                    entry point for a file, encodeFile (encode_file.h).
#   pdeanim_paper    the paper's reproduction (codec/paper/: variable-projection fit,
#                    Bezier/B-spline baselines, paper mode), used by `compare` and the bench.
add_library(pdeanim_codec STATIC animation.cpp curves.cpp cuts.cpp encode.cpp encode_file.cpp encode_hermite.cpp encode_space.cpp
  encode_util.cpp encode_value.cpp error_stats.cpp frame_source.cpp grid.cpp lsq.cpp parameterization.cpp parts.cpp plan.cpp
  triangle_order.cpp)
target_include_directories(pdeanim_codec PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pdeanim_codec PUBLIC pdeanim_runtime pdeanim_format Threads::Threads PRIVATE Eigen3::Eigen meshoptimizer::meshoptimizer)

file(GLOB PDEANIM_PAPER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/paper/*.cpp)
add_library(pdeanim_paper STATIC ${PDEANIM_PAPER_SOURCES})
target_include_directories(pdeanim_paper PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pdeanim_paper PUBLIC pdeanim_codec)
