# build/pdeanim_blender.zip: the add-on as Blender installs it (Edit > Preferences >
# Add-ons > Install...), with libpdeanim.so (import) and the pdeanim CLI (export) inside,
# so that it works without a build tree.
file(GLOB PDEANIM_BLENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pdeanim_blender/*.py)
set(STAGE ${CMAKE_CURRENT_BINARY_DIR}/stage)
set(ZIP ${PROJECT_BINARY_DIR}/pdeanim_blender.zip)
add_custom_command(OUTPUT ${ZIP}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${STAGE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${STAGE}/pdeanim_blender/lib ${STAGE}/pdeanim_blender/bin
  COMMAND ${CMAKE_COMMAND} -E copy ${PDEANIM_BLENDER_SOURCES} ${STAGE}/pdeanim_blender/
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:pdeanim_shared> ${STAGE}/pdeanim_blender/lib/libpdeanim.so
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:pdeanim> ${STAGE}/pdeanim_blender/bin/pdeanim
  COMMAND ${CMAKE_COMMAND} -E chdir ${STAGE} ${CMAKE_COMMAND} -E tar cf ${ZIP} --format=zip pdeanim_blender
  DEPENDS ${PDEANIM_BLENDER_SOURCES} pdeanim_shared pdeanim
  COMMENT "Blender add-on: ${ZIP}")
add_custom_target(blender_addon ALL DEPENDS ${ZIP})
