find_package(GTest REQUIRED)
include(GoogleTest)

# spheremap_test(NAME LABEL sources...): one GoogleTest program, its tests labelled LABEL
# (unit: pure CPU; render: needs the headless EGL display; vm: boots a virtual machine).
function(spheremap_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE spheremap_platform GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    SPHEREMAP_TESTS="${CMAKE_CURRENT_SOURCE_DIR}"
    SPHEREMAP_BINARY="$<TARGET_FILE:spheremap>")
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 120)
endfunction()

spheremap_test(test_sphere_map unit test_sphere_map.cpp)
spheremap_test(test_mesh unit test_mesh.cpp)
spheremap_test(test_bake unit test_bake.cpp)
spheremap_test(test_render_formula render test_render_formula.cpp)
spheremap_test(test_scripted_run render test_scripted_run.cpp)
spheremap_test(test_goldens render test_goldens.cpp)
spheremap_test(test_bad_input render test_bad_input.cpp)
spheremap_test(test_settings unit test_settings.cpp)
spheremap_test(test_show unit test_show.cpp)
spheremap_test(test_assets unit test_assets.cpp)
spheremap_test(test_image unit test_image.cpp)
spheremap_test(test_kms_select unit test_kms_select.cpp)
spheremap_test(test_kms_pacing unit test_kms_pacing.cpp)
spheremap_test(test_service_notify unit test_service_notify.cpp)
spheremap_test(test_attract unit test_attract.cpp)
spheremap_test(test_buttons unit test_buttons.cpp)
spheremap_test(test_inputs unit test_inputs.cpp)
spheremap_test(test_settings_input unit test_settings_input.cpp)
spheremap_test(test_input_choice unit test_input_choice.cpp)

# The KMS display in a QEMU guest (TCG, bochs display, Debian's kernel): tests/vm/README.md.
# Skips (77) without qemu-system-x86_64, busybox-static or a kernel from the package registry.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME vm_kms COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/vm/kms_test.py
           --binary $<TARGET_FILE:spheremap> --source ${CMAKE_SOURCE_DIR})
  set_tests_properties(vm_kms PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
  # GPIO buttons on arm64 (QEMU virt's pl061, line 3 pulsed by QMP system_powerdown), with
  # input_gpio.cpp + buttons.cpp cross-built static: tests/vm/gpio_test.py. Skips (77)
  # without qemu-system-aarch64 (qemu-system-arm) or aarch64-linux-gnu-g++.
  add_test(NAME vm_gpio COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/vm/gpio_test.py
           --source ${CMAKE_SOURCE_DIR})
  set_tests_properties(vm_gpio PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
  # The whole system on arm64: Debian 12 from mmdebstrap, the arm64 package installed with apt,
  # systemd, virtio-gpu and the pl061 button: tests/vm/system_test.py. Packages from
  # `dev.sh package arm64`; skips (77) when a tool cannot be installed (a failure under CI=true).
  add_test(NAME vm_system COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/vm/system_test.py
           --binary $<TARGET_FILE:spheremap> --source ${CMAKE_SOURCE_DIR})
  set_tests_properties(vm_system PROPERTIES LABELS vm SKIP_RETURN_CODE 77 TIMEOUT 1800 RUN_SERIAL TRUE)
endif()
