# The libFuzzer target for format/'s readers and the runtime Evaluator. Built only with Clang when it supports
# -fsanitize=fuzzer (scripts/fuzz.sh configures such a build); GCC builds skip it.
# The corpus in corpus/ is also replayed by tests/format/test_format_fuzz_replay.cpp in every build.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  return()
endif()

include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer")
check_cxx_source_compiles([[
#include <cstddef>
#include <cstdint>
extern "C" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }
]] PDEANIM_HAVE_LIBFUZZER)
unset(CMAKE_REQUIRED_FLAGS)
if(NOT PDEANIM_HAVE_LIBFUZZER)
  message(STATUS "pdeanim: clang without libFuzzer, tests/fuzz skipped")
  return()
endif()

# format/ compiled again with coverage instrumentation (fuzzer-no-link) and the
# sanitizers, so libFuzzer is guided by the reader's own branches.
set(PDEANIM_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g)
file(GLOB PDEANIM_FUZZ_FORMAT_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/format/*.cpp)
add_library(pdeanim_format_fuzz STATIC ${PDEANIM_FUZZ_FORMAT_SOURCES})
target_include_directories(pdeanim_format_fuzz PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(pdeanim_format_fuzz PRIVATE ${PDEANIM_FUZZ_FLAGS})
target_link_libraries(pdeanim_format_fuzz PRIVATE PkgConfig::ZSTD PkgConfig::XXHASH meshoptimizer::meshoptimizer)
# Checksums are not compared in this build (format/chunks.cpp), so mutations get past
# them into the payload decoders. The replay test repairs checksums instead.
target_compile_definitions(pdeanim_format_fuzz PRIVATE FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)

# The runtime Evaluator (runtime/'s PDEANIM_RUNTIME_SOURCES: no Eigen, no I/O), so that
# accepted inputs are also evaluated and checked for finite output.
add_library(pdeanim_eval_fuzz STATIC ${PDEANIM_RUNTIME_SOURCES})
target_include_directories(pdeanim_eval_fuzz PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(pdeanim_eval_fuzz PRIVATE ${PDEANIM_FUZZ_FLAGS})
target_link_libraries(pdeanim_eval_fuzz PUBLIC pdeanim_format_fuzz Threads::Threads)

add_executable(pdeanim_fuzz_reader fuzz_reader.cpp)
target_compile_options(pdeanim_fuzz_reader PRIVATE ${PDEANIM_FUZZ_FLAGS})
target_link_options(pdeanim_fuzz_reader PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(pdeanim_fuzz_reader PRIVATE pdeanim_eval_fuzz pdeanim_format_fuzz)
