find_package(GTest REQUIRED)
include(GoogleTest)

# spheremap_test(NAME LABEL sources...): one GoogleTest program, its tests labelled LABEL
# (unit: pure CPU; render: needs the headless EGL display; vm: boots a virtual machine).
function(spheremap_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE spheremap_all_modules GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # The tests' own code (not the app's, which they link) is built for compile time: -O1
  # with line tables compiles about a third faster than -O2 -g, and that is most of a
  # build. A Debug (sanitizer) build keeps its flags.
  target_compile_options(${name} PRIVATE $<$<CONFIG:RelWithDebInfo,Release,None>:-O1 -g1>)
  # GoogleTest's and the standard library's headers, parsed once for all the tests (the
  # first test made owns the precompiled header; they share their flags).
  get_property(pch_owner GLOBAL PROPERTY SPHEREMAP_TEST_PCH_OWNER)
  if(pch_owner)
    target_precompile_headers(${name} REUSE_FROM ${pch_owner})
  else()
    target_precompile_headers(${name} PRIVATE <gtest/gtest.h> <filesystem> <functional> <map> <string> <vector>)
    set_property(GLOBAL PROPERTY SPHEREMAP_TEST_PCH_OWNER ${name})
  endif()
  target_compile_definitions(${name} PRIVATE
    SPHEREMAP_TESTS="${CMAKE_CURRENT_SOURCE_DIR}"
    SPHEREMAP_SOURCE_ASSETS="${CMAKE_SOURCE_DIR}/assets"
    SPHEREMAP_BINARY="$<TARGET_FILE:spheremap>")
  # PRE_TEST: listed when ctest runs, not at build time (a cross build cannot run them).
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 120 DISCOVERY_MODE PRE_TEST)
endfunction()

# The decoder child's misbehaviours, test-only (decoder_misbehaviour.hpp): the product has
# the seam (app/decode/decoder_faults.hpp) and nothing behind it. spheremap-faulty is the
# program with them registered, in bin/ beside spheremap so that it finds the module and
# the assets as spheremap does; never installed.
add_library(spheremap_test_faults STATIC decoder_misbehaviour.cpp)
target_include_directories(spheremap_test_faults PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(spheremap_test_faults PUBLIC spheremap_decode PRIVATE spheremap_core)
add_executable(spheremap-faulty faulty_spheremap_main.cpp)
target_link_libraries(spheremap-faulty PRIVATE spheremap_cli spheremap_platform spheremap_test_faults)
set_target_properties(spheremap-faulty PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${SPHEREMAP_STAGED_BINDIR})
# spheremap_test_uses_faults(NAME): NAME registers the faults in its own process, or runs
# spheremap-faulty (SPHEREMAP_FAULTY_BINARY), where it needs a decoder child to misbehave.
function(spheremap_test_uses_faults name)
  target_link_libraries(${name} PRIVATE spheremap_test_faults)
  target_compile_definitions(${name} PRIVATE SPHEREMAP_FAULTY_BINARY="$<TARGET_FILE:spheremap-faulty>")
  add_dependencies(${name} spheremap spheremap-faulty)
endfunction()
# ... and the product binary carries none of them (a scan that finds them in spheremap-faulty).
add_test(NAME product_binary_has_no_decoder_faults COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/no_faults_in_product.sh
         $<TARGET_FILE:spheremap> $<TARGET_FILE:spheremap-faulty>)
set_tests_properties(product_binary_has_no_decoder_faults PROPERTIES LABELS unit SKIP_RETURN_CODE 77)

spheremap_test(test_sphere_map unit test_sphere_map.cpp)
spheremap_test(test_mesh unit test_mesh.cpp)
spheremap_test(test_heap_warmup unit test_heap_warmup.cpp)
spheremap_test(test_mesh_hostile unit test_mesh_hostile.cpp)
spheremap_test(test_mesh_formats unit test_mesh_formats.cpp)
spheremap_test(test_mesh_render render test_mesh_render.cpp)
# Debian's assimp-testmodels through the binary (scripts/install-deps installs it).
# The corpus (label corpus): Debian 12's assimp-testmodels through `render --strict`, ~5 min;
# its outcome table is for Debian 12's assimp 5.2, so neither the sanitizer run nor the
# Debian 13 root (assimp 5.4, not yet measured) runs it.
spheremap_test(test_mesh_corpus corpus test_mesh_corpus.cpp)
add_dependencies(test_mesh_corpus spheremap)
spheremap_test(test_bake unit test_bake.cpp)
spheremap_test(test_convert unit test_convert.cpp)
spheremap_test(test_convert_filter unit test_convert_filter.cpp)
spheremap_test(test_convert_command unit test_convert_command.cpp)
spheremap_test(test_convert_settings render test_convert_settings.cpp)
spheremap_test_uses_faults(test_convert_settings)  # a crashing decoder through spheremap-faulty
spheremap_test(test_render_formula render test_render_formula.cpp)
spheremap_test(test_scripted_run render test_scripted_run.cpp)
spheremap_test(test_goldens render test_goldens.cpp)
spheremap_test(test_bad_input render test_bad_input.cpp)
spheremap_test(test_settings unit test_settings.cpp)
spheremap_test(test_show unit test_show.cpp)
spheremap_test(test_assets unit test_assets.cpp)
spheremap_test(test_image unit test_image.cpp)
spheremap_test(test_kms_select unit test_kms_select.cpp)
spheremap_test(test_kms_holders unit test_kms_holders.cpp)
spheremap_test(test_kms_card_wait unit test_kms_card_wait.cpp)
spheremap_test(test_kms_pacing unit test_kms_pacing.cpp)
spheremap_test(test_service_notify unit test_service_notify.cpp)
spheremap_test(test_loop_watchdog render test_loop_watchdog.cpp)
# The show's first frame with a model still being decoded (the child decoder: the binary).
spheremap_test(test_loop_startup render test_loop_startup.cpp)
spheremap_test_uses_faults(test_loop_startup)
# A switch or a reload to maps still being decoded keeps the picture (the child decoder).
spheremap_test(test_environment_arrival render test_environment_arrival.cpp)
spheremap_test_uses_faults(test_environment_arrival)
spheremap_test(test_egl_context unit test_egl_context.cpp)
spheremap_test(test_attract unit test_attract.cpp)
spheremap_test(test_buttons unit test_buttons.cpp)
spheremap_test(test_inputs unit test_inputs.cpp)
spheremap_test(test_settings_input unit test_settings_input.cpp)
spheremap_test(test_input_choice unit test_input_choice.cpp)
spheremap_test(test_packaged_settings unit test_packaged_settings.cpp)
# The settings schema against the reader, the flags, the packaged file, spheremap.toml(5)
# and docs/settings.md; spheremap(1) against the commands and flags (--help: the binary).
spheremap_test(test_settings_schema unit test_settings_schema.cpp test_settings_docs.cpp test_man_page.cpp)
add_dependencies(test_settings_schema spheremap)
# Operating it (issue 9): reload through the loop; journal priorities, --version, exit codes,
# check (render: it runs the binary on the headless display).
spheremap_test(test_reload render test_reload.cpp)
spheremap_test(test_operate render test_operate.cpp)
add_dependencies(test_operate spheremap)
spheremap_test(test_render_scale unit test_render_scale.cpp)
spheremap_test(test_render_scale_gl render test_render_scale_gl.cpp)
spheremap_test(test_schedule unit test_schedule.cpp)
# The modules' layers: compiles a probe with the image module's include directories.
spheremap_test(test_layering unit test_layering.cpp)
target_compile_definitions(test_layering PRIVATE SPHEREMAP_CXX="${CMAKE_CXX_COMPILER}"
  "SPHEREMAP_IMAGE_MODULE_INCLUDES=\"$<JOIN:$<TARGET_PROPERTY:spheremap_image,INCLUDE_DIRECTORIES>,:>\"")
spheremap_test(test_control render test_control.cpp)
add_dependencies(test_control spheremap)  # the ctl test runs the binary
# run()'s messages to systemd ($NOTIFY_SOCKET) and its journal lines; ctl is the binary.
spheremap_test(test_run_notify render test_run_notify.cpp)
add_dependencies(test_run_notify spheremap)

# The systemd unit: systemd-analyze verify is clean, security exposure <= 2.0.
add_test(NAME packaging_unit COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/packaging/unit_test.sh ${CMAKE_SOURCE_DIR})
# Label packaging: it checks the unit with the host's systemd, which a build root lacks.
set_tests_properties(packaging_unit PROPERTIES LABELS packaging SKIP_RETURN_CODE 77)
add_test(NAME packaging_postrm COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/packaging/postrm_test.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(packaging_postrm PROPERTIES LABELS unit)
# The postinst and spheremap-kiosk on pretend machines (stand-ins for systemctl and
# deb-systemd-helper): a desktop is left alone, a kiosk gets the show (issue 21).
add_test(NAME packaging_postinst COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/packaging/postinst_test.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(packaging_postinst PROPERTIES LABELS unit)
add_test(NAME packaging_kiosk COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/packaging/kiosk_test.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(packaging_kiosk PROPERTIES LABELS unit)
add_test(NAME packaging_install_deps COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/packaging/install_deps_test.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(packaging_install_deps PROPERTIES LABELS unit)
add_test(NAME docs_bench COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/docs_bench_test.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(docs_bench PROPERTIES LABELS unit)

# The binary copied out of its build tree, with its image module missing, broken or in
# its installed place (relative to the binary, as GNUInstallDirs lays it out).
add_library(test_not_a_codec MODULE not_a_codec.cpp)
spheremap_test(test_module render test_module.cpp)
# Tens of thousands of frames: a few minutes; SPHEREMAP_SOAK_FRAMES sets the length.
spheremap_test(test_soak soak test_soak.cpp)
add_dependencies(test_module test_not_a_codec spheremap_oiio)
target_compile_definitions(test_module PRIVATE
  SPHEREMAP_MODULE_FROM_BINDIR="${SPHEREMAP_MODULE_FROM_BINDIR}"
  SPHEREMAP_BUILD_TREE="${CMAKE_BINARY_DIR}"
  SPHEREMAP_MODULE="$<TARGET_FILE:spheremap_oiio>"
  SPHEREMAP_NOT_A_MODULE="$<TARGET_FILE:test_not_a_codec>")

# Hostile and damaged images and cache entries; the test makes its files with OpenImageIO and zlib.
find_package(ZLIB REQUIRED)
spheremap_test(test_image_hostile unit test_image_hostile.cpp)
target_link_libraries(test_image_hostile PRIVATE PkgConfig::OIIO ZLIB::ZLIB)
add_dependencies(test_image_hostile spheremap_oiio)

# The child decoder, with the real binary as the child, and spheremap-faulty as one that
# misbehaves (crash, spin, sleep, flood).
spheremap_test(test_decoder unit test_decoder.cpp)
spheremap_test_uses_faults(test_decoder)
spheremap_test(test_decoder_server unit test_decoder_server.cpp)
spheremap_test_uses_faults(test_decoder_server)

# The decoded-mesh cache, and the binary restarted with its decoder children crashing.
spheremap_test(test_mesh_cache unit test_mesh_cache.cpp)
spheremap_test_uses_faults(test_mesh_cache)

# The cache kept within its limit, alone and as the show sweeps it.
spheremap_test(test_cache_sweep unit test_cache_sweep.cpp)

# What a package ships (the binary without its debug info) names no path of this build.
if(NOT SPHEREMAP_DEV_PATHS)
  add_test(NAME release_binary_has_no_build_paths COMMAND sh -c
    "objcopy --strip-debug \"$1\" \"$1.stripped\" && ! strings \"$1.stripped\" | grep -F -e \"$2\" -e \"$3\"; status=$?; rm -f \"$1.stripped\"; exit $status"
    sh $<TARGET_FILE:spheremap> ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(release_binary_has_no_build_paths PROPERTIES LABELS unit)
endif()
# Fuzz targets; outside a fuzzing build each replays its seeds and regressions once.
add_subdirectory(fuzz)

# The KMS display in a QEMU guest (TCG, bochs display, Debian's kernel): tests/vm/README.md.
# Skips (77) without qemu-system-x86_64, busybox-static or a kernel from the package registry.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME vm_kms COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/vm/kms_test.py
           --binary $<TARGET_FILE:spheremap> --source ${CMAKE_SOURCE_DIR}
           --uinput-tests $<TARGET_FILE:test_inputs>)
  set_tests_properties(vm_kms PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
  # GPIO buttons on arm64 (QEMU virt's pl061, line 3 pulsed by QMP system_powerdown), with
  # input_gpio.cpp + buttons.cpp cross-built static: tests/vm/gpio_test.py. Skips (77)
  # without qemu-system-aarch64 (qemu-system-arm) or aarch64-linux-gnu-g++.
  add_test(NAME vm_gpio COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/vm/gpio_test.py
           --source ${CMAKE_SOURCE_DIR})
  set_tests_properties(vm_gpio PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
  # The same with Debian 13's arm64 libgpiod 2, so platform/gpio_chip_v2.cpp meets a real kernel.
  add_test(NAME vm_gpio_libgpiod2 COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/vm/gpio_test.py
           --source ${CMAKE_SOURCE_DIR} --libgpiod-suite trixie)
  set_tests_properties(vm_gpio_libgpiod2 PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
  # The whole system on arm64: Debian 12 from mmdebstrap, the arm64 package installed with apt,
  # systemd, virtio-gpu and the pl061 button: tests/vm/system_test.py. Packages from
  # `dev.sh package arm64`; skips (77) when a tool cannot be installed (a failure under CI=true).
  add_test(NAME vm_system COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/vm/system_test.py
           --binary $<TARGET_FILE:spheremap> --source ${CMAKE_SOURCE_DIR})
  set_tests_properties(vm_system PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 1800 RUN_SERIAL TRUE)
endif()

# The KMS display against a fake card, GBM, EGL and virtual console (tests/fake_kms.hpp):
# the production files link unchanged, their libdrm, GBM, EGL and libc calls redirected
# to the fake by --wrap. A call the fake lacks fails the link (no __wrap_ symbol).
spheremap_test(test_kms_faults unit test_kms_faults.cpp fake_kms_system.cpp fake_kms_drm.cpp fake_kms_gbm_egl.cpp)
set(KMS_FAKE_SYMBOLS
  open close dup isatty ioctl access opendir readdir closedir
  drmGetVersion drmFreeVersion drmModeGetResources drmModeFreeResources drmModeGetConnector drmModeFreeConnector
  drmModeGetEncoder drmModeFreeEncoder drmModeGetCrtc drmModeFreeCrtc drmSetClientCap drmModeGetPlaneResources
  drmModeFreePlaneResources drmModeGetPlane drmModeFreePlane drmModeObjectGetProperties drmModeFreeObjectProperties
  drmModeGetProperty drmModeFreeProperty drmModeCreatePropertyBlob drmModeDestroyPropertyBlob drmModeAddFB2 drmModeRmFB
  drmModeSetCrtc drmModePageFlip drmModeAtomicAlloc drmModeAtomicFree drmModeAtomicAddProperty drmModeAtomicCommit
  drmHandleEvent drmIsMaster drmSetMaster drmModeCreateDumbBuffer drmModeDestroyDumbBuffer
  gbm_create_device gbm_device_destroy gbm_device_get_fd gbm_surface_create gbm_surface_destroy
  gbm_surface_lock_front_buffer gbm_surface_release_buffer gbm_bo_get_handle gbm_bo_get_stride gbm_bo_get_width
  gbm_bo_get_height gbm_bo_get_device gbm_bo_get_user_data gbm_bo_set_user_data
  eglGetProcAddress eglInitialize eglTerminate eglBindAPI eglChooseConfig eglGetConfigAttrib eglCreateContext
  eglDestroyContext eglMakeCurrent eglCreateWindowSurface eglDestroySurface eglSwapBuffers eglGetError)
list(TRANSFORM KMS_FAKE_SYMBOLS PREPEND "LINKER:--wrap=")
target_link_options(test_kms_faults PRIVATE ${KMS_FAKE_SYMBOLS})
