# Errors, the log, whole-file writes, background jobs, the reactor, where the installed files are.
spheremap_module(core heap_warmup.cpp install_paths.cpp log.cpp reactor.cpp whole_file.cpp)
target_link_libraries(spheremap_core PUBLIC Threads::Threads)
# The binary finds its module and assets relative to its own folder (install_paths.hpp).
set_property(SOURCE install_paths.cpp APPEND PROPERTY COMPILE_DEFINITIONS ${SPHEREMAP_PATH_DEFINITIONS})
