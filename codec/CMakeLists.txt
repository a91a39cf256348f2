# codec/: math only, never I/O. Three libraries, so that each user links only what it needs:
#   pdeanim_runtime  the closed-form model and the Evaluator (evaluate, basis, motion): what a
#                    game or web runtime links with format/ and the C API. No Eigen.
#   pdeanim_codec    the encoder (curves, parts, grid, fitting with Eigen's QR) and its one
#                    entry point for a file, encodeFile (encode_file.h).
#   pdeanim_paper    the paper's reproduction (codec/paper/: variable-projection fit,
#                    Bezier/B-spline baselines, paper mode), used by `compare` and the bench.
add_library(pdeanim_runtime STATIC evaluate.cpp basis.cpp motion.cpp frame_sampler.cpp)
target_include_directories(pdeanim_runtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pdeanim_runtime PUBLIC pdeanim_format Threads::Threads)
# The spec's binary32/binary64 expressions, evaluated as written: no fused multiply-add even
# when the build targets a CPU that has one (-march=native), so every build gives the same bits.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(pdeanim_runtime PRIVATE -ffp-contract=off)
endif()

if(PDEANIM_RUNTIME_ONLY)
  return()
endif()

add_library(pdeanim_codec STATIC animation.cpp curves.cpp cuts.cpp encode.cpp encode_file.cpp encode_hermite.cpp encode_space.cpp
  encode_util.cpp encode_value.cpp error_stats.cpp grid.cpp lsq.cpp parameterization.cpp parts.cpp triangle_order.cpp)
target_include_directories(pdeanim_codec PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pdeanim_codec PUBLIC pdeanim_runtime pdeanim_format Threads::Threads PRIVATE Eigen3::Eigen meshoptimizer::meshoptimizer)

file(GLOB PDEANIM_PAPER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/paper/*.cpp)
add_library(pdeanim_paper STATIC ${PDEANIM_PAPER_SOURCES})
target_include_directories(pdeanim_paper PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pdeanim_paper PUBLIC pdeanim_codec)
