# tools/: the outside world — OBJ/PC2/MDD/glTF, the simulator, the CLI; with
# PDEANIM_BUILD_BENCH also the baselines (Draco, glTF morph targets, PCA) and the commands
# that compare against them (bench, bench-decode, demo). Encode and decode need no Draco.
find_package(CLI11 REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(meshoptimizer REQUIRED)

file(GLOB PDEANIM_TOOLS_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
list(REMOVE_ITEM PDEANIM_TOOLS_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/cmd_bench.cpp ${CMAKE_CURRENT_SOURCE_DIR}/cmd_demo.cpp)
add_library(pdeanim_tools STATIC ${PDEANIM_TOOLS_SOURCES} sim_input.cpp)
target_include_directories(pdeanim_tools PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pdeanim_tools PUBLIC pdeanim_c pdeanim_paper pdeanim_codec pdeanim_format CLI11::CLI11
  PRIVATE Eigen3::Eigen TinyGLTF::TinyGLTF meshoptimizer::meshoptimizer PkgConfig::ZSTD)

add_executable(pdeanim pdeanim.cpp)
target_link_libraries(pdeanim PRIVATE pdeanim_tools)
if(PDEANIM_BUILD_BENCH)
  find_package(draco REQUIRED)
  file(GLOB PDEANIM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  add_library(pdeanim_bench STATIC ${PDEANIM_BENCH_SOURCES} cmd_bench.cpp cmd_demo.cpp)
  target_include_directories(pdeanim_bench PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(pdeanim_bench PUBLIC pdeanim_tools draco::draco
    PRIVATE Eigen3::Eigen TinyGLTF::TinyGLTF meshoptimizer::meshoptimizer PkgConfig::ZSTD)
  target_link_libraries(pdeanim PRIVATE pdeanim_bench)
  target_compile_definitions(pdeanim PRIVATE PDEANIM_WITH_BENCH)
endif()
install(TARGETS pdeanim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
