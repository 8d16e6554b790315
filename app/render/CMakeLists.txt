# Drawing: the GL table and objects, the camera, the renderer, the render scale, and
# the Display interface platform/ implements.
# GLSL sources live in shaders/ as files; the build embeds them so the binary runs anywhere.
set(SHADERS shaders/object.vert shaders/object.frag shaders/quad.vert shaders/quad.frag)
list(TRANSFORM SHADERS PREPEND ${CMAKE_SOURCE_DIR}/)
string(REPLACE ";" "|" SHADER_LIST "${SHADERS}")  # one command-line argument
add_custom_command(
  OUTPUT ${CMAKE_BINARY_DIR}/generated/shaders.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_BINARY_DIR}/generated/shaders.cpp
          "-DSOURCES=${SHADER_LIST}" -P ${CMAKE_SOURCE_DIR}/cmake/embed_shaders.cmake
  DEPENDS ${SHADERS} ${CMAKE_SOURCE_DIR}/cmake/embed_shaders.cmake
  VERBATIM
  COMMENT "Embedding shaders")

spheremap_module(render camera.cpp gl_api.cpp gl_objects.cpp program_cache.cpp render_scale.cpp renderer.cpp scaled_target.cpp
  ${CMAKE_BINARY_DIR}/generated/shaders.cpp)
target_link_libraries(spheremap_render PUBLIC spheremap_core spheremap_image spheremap_mesh PRIVATE spheremap_cache)
