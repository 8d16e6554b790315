# Pictures in memory, and reading and writing them through the OpenImageIO module.
spheremap_module(image image.cpp pixels.cpp)
target_link_libraries(spheremap_image PUBLIC spheremap_core glm::glm PRIVATE ${CMAKE_DL_LIBS})

# OpenImageIO lives in a module loaded on first use (image_codec.hpp says why): it sees
# only the codec's seam and the pixel types, never the app.
add_library(spheremap_oiio MODULE image_oiio.cpp)
set_target_properties(spheremap_oiio PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${SPHEREMAP_STAGED_MODULE_DIR})
target_include_directories(spheremap_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/app/core)
target_link_libraries(spheremap_oiio PRIVATE PkgConfig::OIIO glm::glm)
add_dependencies(spheremap_image spheremap_oiio)
