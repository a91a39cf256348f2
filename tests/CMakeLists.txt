find_package(GTest REQUIRED)
include(GoogleTest)

# tests/test_format_*.cpp and tests/test_decode_*.cpp: format + codec only. These also
# run under AddressSanitizer/UBSan in .ci (scripts/test.sh), so they must not need tools/.
file(GLOB PDEANIM_SAFE_TESTS CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/test_format_*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/test_decode_*.cpp)
add_executable(pdeanim_safe_tests ${PDEANIM_SAFE_TESTS})
target_link_libraries(pdeanim_safe_tests PRIVATE pdeanim_codec pdeanim_format GTest::gtest_main)
target_compile_definitions(pdeanim_safe_tests PRIVATE
  PDEANIM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  PDEANIM_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus")
gtest_discover_tests(pdeanim_safe_tests PROPERTIES LABELS "safe" DISCOVERY_TIMEOUT 60)

# All other tests/test_*.cpp: may use tools/ (OBJ/PC2 I/O, the CLI pieces).
if(PDEANIM_BUILD_TOOLS)
  file(GLOB PDEANIM_ALL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
  list(REMOVE_ITEM PDEANIM_ALL_TESTS ${PDEANIM_SAFE_TESTS})
  if(PDEANIM_ALL_TESTS)
    add_executable(pdeanim_tests ${PDEANIM_ALL_TESTS})
    target_link_libraries(pdeanim_tests PRIVATE pdeanim_tools pdeanim_c Eigen3::Eigen GTest::gtest_main)
    target_compile_definitions(pdeanim_tests PRIVATE
      PDEANIM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
      PDEANIM_BINARY="$<TARGET_FILE:pdeanim>"
      PDEANIM_REGRESSION_DIR="${CMAKE_CURRENT_SOURCE_DIR}/regression"
      PDEANIM_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts"
      PDEANIM_NODE_TOOLS_DIR="${PROJECT_BINARY_DIR}/node_tools")
    gtest_discover_tests(pdeanim_tests PROPERTIES LABELS "main" DISCOVERY_TIMEOUT 60)
  endif()
endif()

# The fuzz target (tests/fuzz/) when clang's libFuzzer is available.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()

# The C API test, compiled as C, on a file the CLI makes in a ctest fixture.
if(PDEANIM_BUILD_TOOLS)
  add_executable(pdeanim_capi_test capi/test_capi.c)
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
