# Fuzz targets (libFuzzer). With -DSPHEREMAP_FUZZ=ON (clang++) each is a fuzzer that
# scripts/fuzz runs for a bounded time; in every other build each runs once over its seed
# corpus and its regressions as a unit test (fuzz_replay_NAME).
#
# spheremap_fuzzer(NAME sources...): one target; its sources define LLVMFuzzerTestOneInput.
# Seeds go in corpus/NAME/, inputs that once crashed in regressions/NAME/.
set(SPHEREMAP_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})
if(SPHEREMAP_FUZZ)
  # The libraries' parsers instrumented too, so the fuzzer sees coverage inside them.
  add_library(spheremap_fuzz_libraries OBJECT libraries.cpp)
  target_link_libraries(spheremap_fuzz_libraries PRIVATE tinyobjloader::tinyobjloader TinyGLTF::TinyGLTF)
  target_compile_options(spheremap_fuzz_libraries PRIVATE -w)
endif()

function(spheremap_fuzzer name)
  if(SPHEREMAP_FUZZ)
    add_executable(${name} ${ARGN} $<TARGET_OBJECTS:spheremap_fuzz_libraries>)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${name} ${ARGN} ${SPHEREMAP_FUZZ_DIR}/replay_main.cpp)
  endif()
  target_link_libraries(${name} PRIVATE spheremap_all_modules)
  add_test(NAME fuzz_replay_${name}
           COMMAND ${name} -runs=0 ${SPHEREMAP_FUZZ_DIR}/corpus/${name} ${SPHEREMAP_FUZZ_DIR}/regressions/${name})
  set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS unit)
  set_property(GLOBAL APPEND PROPERTY SPHEREMAP_FUZZERS ${name})
endfunction()

spheremap_fuzzer(fuzz_obj fuzz_mesh.cpp)
spheremap_fuzzer(fuzz_gltf fuzz_mesh.cpp)
target_compile_definitions(fuzz_gltf PRIVATE SPHEREMAP_FUZZ_GLTF=1)
spheremap_fuzzer(fuzz_assimp fuzz_assimp.cpp)
spheremap_fuzzer(fuzz_convert_layout fuzz_convert_layout.cpp)
spheremap_fuzzer(fuzz_settings fuzz_settings.cpp)
spheremap_fuzzer(fuzz_script fuzz_script.cpp)
spheremap_fuzzer(fuzz_cache_entry fuzz_cache_entry.cpp)
spheremap_fuzzer(fuzz_mesh_cache_entry fuzz_mesh_cache_entry.cpp)
# The image header check lives in the OpenImageIO module: its source is compiled in.
spheremap_fuzzer(fuzz_image_header fuzz_image_header.cpp ${PROJECT_SOURCE_DIR}/app/image/image_oiio.cpp)
target_link_libraries(fuzz_image_header PRIVATE PkgConfig::OIIO)

# The list scripts/fuzz runs: written when the project is configured, after every
# spheremap_fuzzer() call in this folder.
cmake_language(DEFER CALL spheremap_write_fuzzer_list)
function(spheremap_write_fuzzer_list)
  get_property(fuzzers GLOBAL PROPERTY SPHEREMAP_FUZZERS)
  list(JOIN fuzzers "\n" lines)
  file(WRITE ${CMAKE_BINARY_DIR}/fuzzers.txt "${lines}\n")
  add_custom_target(fuzzers DEPENDS ${fuzzers})
endfunction()
