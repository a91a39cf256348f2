find_package(GTest REQUIRED)
include(GoogleTest)

# One test program per room, each with its source list (a new test file is added here):
#   format/   the container: chunks, codings, golden files, corruption, the corpus replay
#   runtime/  the Evaluator and the C API
#   encoder/  the encoder and the paper's fit
#   cli/      the CLI, file I/O, bench, simulator
# The "safe" programs need neither tools/ nor Draco: scripts/test.sh also runs them under
# AddressSanitizer + UBSan (label safe, target pdeanim_safe_tests builds them all).
set(PDEANIM_TEST_DEFS PDEANIM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  PDEANIM_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus")
function(pdeanim_test_program name label)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE ${PDEANIM_TEST_DEFS})
  gtest_discover_tests(${name} PROPERTIES LABELS "${label}" DISCOVERY_TIMEOUT 60)
endfunction()

pdeanim_test_program(pdeanim_format_tests safe LIBS pdeanim_runtime pdeanim_format SOURCES
  format/test_format_chains.cpp format/test_format_codec_agreement.cpp format/test_format_corruption.cpp
  format/test_format_cuts.cpp format/test_format_fast_decode.cpp format/test_format_fuzz_replay.cpp format/test_format_golden.cpp
  format/test_format_index.cpp format/test_format_inflate.cpp format/test_format_interpolation.cpp format/test_format_range_coder.cpp format/test_format_roundtrip.cpp
  format/test_format_rans.cpp format/test_format_status.cpp format/test_format_stream.cpp format/test_format_streams.cpp
  format/test_format_topo.cpp format/test_format_value.cpp)
pdeanim_test_program(pdeanim_runtime_tests safe LIBS pdeanim_codec pdeanim_runtime pdeanim_format SOURCES
  runtime/test_basis.cpp runtime/test_frame_sampler.cpp runtime/test_decode_compact.cpp runtime/test_decode_evaluator.cpp
  runtime/test_decode_motion.cpp runtime/test_decode_packed_motion.cpp runtime/test_decode_stream.cpp
  runtime/test_decode_value_bounds.cpp runtime/test_decode_window.cpp)
add_custom_target(pdeanim_safe_tests DEPENDS pdeanim_format_tests pdeanim_runtime_tests)

if(PDEANIM_BUILD_TOOLS)
  list(APPEND PDEANIM_TEST_DEFS PDEANIM_BINARY="$<TARGET_FILE:pdeanim>"
    PDEANIM_REGRESSION_DIR="${CMAKE_CURRENT_SOURCE_DIR}/regression"
    PDEANIM_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts" PDEANIM_NODE_TOOLS_DIR="${PROJECT_BINARY_DIR}/node_tools")
  # The C API over encoder-written files (these make their inputs with tools/sim).
  pdeanim_test_program(pdeanim_capi_tests main LIBS pdeanim_tools pdeanim_c SOURCES
    runtime/test_capi_lazy.cpp runtime/test_capi_memory.cpp runtime/test_capi_range.cpp runtime/test_decoder.cpp
    runtime/test_decoder_loads.cpp runtime/test_eval_kernel_paths.cpp runtime/test_packed_knots.cpp
    runtime/test_segment_window.cpp)
  pdeanim_test_program(pdeanim_encoder_tests main LIBS pdeanim_tools pdeanim_paper Eigen3::Eigen SOURCES
    encoder/test_baselines.cpp encoder/test_curves.cpp encoder/test_cuts.cpp encoder/test_encode.cpp
    encoder/test_encode_file.cpp encoder/test_encode_value.cpp encoder/test_fit.cpp encoder/test_motion_fit.cpp
    encoder/test_parameterization.cpp encoder/test_plan.cpp)
  # The CLI with every command (bench, bench-decode and demo need PDEANIM_BUILD_BENCH).
  if(PDEANIM_BUILD_BENCH)
  pdeanim_test_program(pdeanim_cli_tests main LIBS pdeanim_bench pdeanim_tools pdeanim_c SOURCES
    cli/test_bench.cpp cli/test_between_frames.cpp cli/test_cli.cpp cli/test_compare.cpp cli/test_gltf.cpp cli/test_io.cpp cli/test_io_atomic.cpp
    cli/test_gltf_clients.cpp cli/test_hostile.cpp cli/test_reliability.cpp cli/test_sim.cpp
    cli/test_plan_cli.cpp cli/test_sim_cloth.cpp cli/test_size_regression.cpp)
  endif()
endif()

# The fuzz target (tests/fuzz/) when clang's libFuzzer is available.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()

# The C API test, compiled as C, on a file the CLI makes in a ctest fixture.
if(PDEANIM_BUILD_TOOLS)
  add_executable(pdeanim_capi_test runtime/capi/test_capi.c)
  set_target_properties(pdeanim_capi_test PROPERTIES LINKER_LANGUAGE CXX C_STANDARD 99 C_STANDARD_REQUIRED ON)
  target_link_libraries(pdeanim_capi_test PRIVATE pdeanim_c Threads::Threads m)
  set(CAPI_DIR ${CMAKE_CURRENT_BINARY_DIR}/capi_data)
  add_test(NAME capi_make_input COMMAND $<TARGET_FILE:pdeanim> simulate --motion bend --rings 21 --sides 8 --frames 30 --out-dir ${CAPI_DIR})
  add_test(NAME capi_encode COMMAND $<TARGET_FILE:pdeanim> encode --mesh ${CAPI_DIR}/mesh.obj --cache ${CAPI_DIR}/anim.pc2 -o ${CAPI_DIR}/bar.pdeanim --max-segment 8 --quiet)
  add_test(NAME capi_decode COMMAND $<TARGET_FILE:pdeanim> decode ${CAPI_DIR}/bar.pdeanim -o ${CAPI_DIR}/bar_decoded.pc2)
  add_test(NAME capi_c_api COMMAND pdeanim_capi_test ${CAPI_DIR}/bar.pdeanim ${CAPI_DIR}/bar_decoded.pc2)
  set_tests_properties(capi_make_input PROPERTIES FIXTURES_SETUP capi_input LABELS main)
  set_tests_properties(capi_encode PROPERTIES FIXTURES_REQUIRED capi_input FIXTURES_SETUP capi_file LABELS main)
  set_tests_properties(capi_decode PROPERTIES FIXTURES_REQUIRED capi_file FIXTURES_SETUP capi_decoded LABELS main)
  set_tests_properties(capi_c_api PROPERTIES FIXTURES_REQUIRED "capi_file;capi_decoded" LABELS main)

  # spec/ conformance: a decoder written from spec/pdeanim-format.md alone (scripts/spec_decoder,
  # Python) must give the reference CLI's positions bit for bit on every golden file and on
  # an encoder-written file.
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    file(GLOB PDEANIM_GOLDEN_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/data/v*/*.pdeanim)
    add_test(NAME spec_decoder_agrees COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/spec_decoder/check.py
             --pdeanim $<TARGET_FILE:pdeanim> ${PDEANIM_GOLDEN_FILES} ${CAPI_DIR}/bar.pdeanim)
    set_tests_properties(spec_decoder_agrees PROPERTIES FIXTURES_REQUIRED capi_file LABELS main TIMEOUT 300)
  endif()
endif()

# The plan / range / join pipeline run by Dask (scripts/dask_encode.py) on a LocalCluster.
if(PDEANIM_BUILD_TOOLS)
  add_test(NAME dask_encode COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/dask_encode_test.sh $<TARGET_FILE:pdeanim>
           ${CMAKE_CURRENT_BINARY_DIR}/dask_encode)
  set_tests_properties(dask_encode PROPERTIES LABELS main TIMEOUT 300 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
endif()

# cmake --install gives a usable library: a C consumer builds against the installed tree
# with find_package (shared, static) and pkg-config, and agrees with itself.
add_test(NAME install_consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/check.sh ${PROJECT_BINARY_DIR}
         ${CMAKE_CURRENT_SOURCE_DIR}/data/v2.1/motion.pdeanim)
set_tests_properties(install_consumer PROPERTIES LABELS main TIMEOUT 300)

# The Blender add-on (blender/), run in Debian's Blender headless (label "blender").
# A missing Blender is a failing test, not a skipped one: scripts/deps.sh installs it.
if(PDEANIM_BUILD_TOOLS)
  find_program(BLENDER_EXECUTABLE blender)
  set(PDEANIM_BLENDER_TESTS import export gltf_inputs gltf_outputs)
  foreach(t ${PDEANIM_BLENDER_TESTS})
    if(BLENDER_EXECUTABLE)
      add_test(NAME blender_${t}
               COMMAND ${BLENDER_EXECUTABLE} -b --factory-startup --python-exit-code 1
                       --python ${PROJECT_SOURCE_DIR}/blender/tests/test_${t}.py --
                       --cli $<TARGET_FILE:pdeanim> --lib $<TARGET_FILE:pdeanim_shared>
                       --work ${CMAKE_CURRENT_BINARY_DIR}/blender_${t})
    else()
      add_test(NAME blender_${t} COMMAND sh -c "echo 'blender is not installed (scripts/deps.sh installs Debian blender)'; exit 1")
    endif()
    set_tests_properties(blender_${t} PROPERTIES LABELS blender TIMEOUT 300 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
  endforeach()
  if(BLENDER_EXECUTABLE)
    set(ZIP_WORK ${CMAKE_CURRENT_BINARY_DIR}/blender_zip)
    add_test(NAME blender_zip
             COMMAND ${CMAKE_COMMAND} -E env BLENDER_USER_SCRIPTS=${ZIP_WORK}/scripts
                     ${BLENDER_EXECUTABLE} -b --factory-startup --python-exit-code 1
                     --python ${PROJECT_SOURCE_DIR}/blender/tests/test_zip.py --
                     --zip ${PROJECT_BINARY_DIR}/pdeanim_blender.zip --cli $<TARGET_FILE:pdeanim> --work ${ZIP_WORK})
  else()
    add_test(NAME blender_zip COMMAND sh -c "echo 'blender is not installed (scripts/deps.sh installs Debian blender)'; exit 1")
  endif()
  set_tests_properties(blender_zip PROPERTIES LABELS blender TIMEOUT 300 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
endif()

# The browser tests (web/test/run.mjs, label web): the WebAssembly runtime (web/build.sh,
# run by scripts/test.sh before ctest) in headless chromium against the C API's positions
# (pdeanim_capi_hash) on every golden file and on encoder-written files, the three.js
# plugin on a `decode --embed` .glb, damaged files, and a rendered frame. A missing
# browser, node package or wasm build fails the test.
if(PDEANIM_BUILD_TOOLS)
  add_executable(pdeanim_capi_hash ${PROJECT_SOURCE_DIR}/web/test/capi_hash.c)
  set_target_properties(pdeanim_capi_hash PROPERTIES LINKER_LANGUAGE CXX C_STANDARD 99 C_STANDARD_REQUIRED ON)
  target_link_libraries(pdeanim_capi_hash PRIVATE pdeanim_c Threads::Threads m)
  find_program(PDEANIM_NODE node REQUIRED)
  add_test(NAME web_browser COMMAND ${PDEANIM_NODE} ${PROJECT_SOURCE_DIR}/web/test/run.mjs
           --pdeanim $<TARGET_FILE:pdeanim> --capi-hash $<TARGET_FILE:pdeanim_capi_hash>
           --work ${CMAKE_CURRENT_BINARY_DIR}/web_data --validator ${PROJECT_SOURCE_DIR}/scripts/gltf_validate.cjs)
  set_tests_properties(web_browser PROPERTIES LABELS web TIMEOUT 600
                       ENVIRONMENT "PDEANIM_NODE_TOOLS=${PROJECT_BINARY_DIR}/node_tools")
endif()
