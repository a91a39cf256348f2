# tools/: the outside world — OBJ/PC2/glTF, Draco baselines, the CLI.
find_package(CLI11 REQUIRED)
find_package(draco REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(meshoptimizer REQUIRED)

file(GLOB PDEANIM_TOOLS_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_library(pdeanim_tools STATIC ${PDEANIM_TOOLS_SOURCES})
target_include_directories(pdeanim_tools PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pdeanim_tools PUBLIC pdeanim_c pdeanim_paper pdeanim_codec pdeanim_format CLI11::CLI11 draco::draco
  PRIVATE Eigen3::Eigen TinyGLTF::TinyGLTF meshoptimizer::meshoptimizer PkgConfig::ZSTD)

add_executable(pdeanim pdeanim.cpp)
target_link_libraries(pdeanim PRIVATE pdeanim_tools)
install(TARGETS pdeanim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
