# format/: bytes only. Never includes codec/.
file(GLOB PDEANIM_FORMAT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(pdeanim_format STATIC ${PDEANIM_FORMAT_SOURCES})
target_include_directories(pdeanim_format PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pdeanim_format PRIVATE PkgConfig::ZSTD PkgConfig::XXHASH meshoptimizer::meshoptimizer)
