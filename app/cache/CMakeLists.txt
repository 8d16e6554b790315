# The decoded-content cache: its entries, decoded maps and models, and the sweep.
spheremap_module(cache cache_entry.cpp cache_sweep.cpp mesh_cache.cpp texture_cache.cpp)
target_link_libraries(spheremap_cache PUBLIC spheremap_core spheremap_image spheremap_mesh)
# XXH3 for keys and checksums, inlined from the header (content_hash.hpp): nothing to link.
target_include_directories(spheremap_cache SYSTEM PUBLIC ${XXHASH_INCLUDE_DIR})
