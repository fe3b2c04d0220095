# Helpers that give every module the same shape: a library `ace_<module>` with its public
# headers under include/ace/<module>/, and one GoogleTest binary per module labelled with the
# module's name (so `ctest -L physics` runs one module, and the sanitizer build can select).

set(ACE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
                 -Wcast-align -Woverloaded-virtual -Wconversion -Wno-sign-conversion)
# GCC 12 at -O2/-O3 reports -Wrestrict falsely inside std::string concatenation
# (GCC bug 105651); the warning stays on for other compilers.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND ACE_WARNINGS -Wno-restrict)
endif()

# Sanitizer flags apply to everything we compile, generated code included; warnings only to
# the code we write.
add_library(ace_sanitizer_flags INTERFACE)
if(ACE_SANITIZE)
  target_compile_options(ace_sanitizer_flags INTERFACE -fsanitize=address,undefined
                         -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(ace_sanitizer_flags INTERFACE -fsanitize=address,undefined)
endif()

add_library(ace_build_flags INTERFACE)
# No fused multiply-add contraction: results must not depend on the instruction set the
# compiler picks (replay and seeded simulation reproduce bit for bit; docs/building.md).
target_compile_options(ace_build_flags INTERFACE ${ACE_WARNINGS} -ffp-contract=off)
target_link_libraries(ace_build_flags INTERFACE ace_sanitizer_flags)
if(ACE_WERROR)
  target_compile_options(ace_build_flags INTERFACE -Werror)
endif()

# ace_add_module(<name> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
function(ace_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(ace_${name} STATIC ${ARG_SOURCES})
  target_include_directories(ace_${name} PUBLIC ${PROJECT_SOURCE_DIR}/include)
  target_link_libraries(ace_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS}
                        ace_build_flags)
  set_target_properties(ace_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# ace_add_tests(<module> SOURCES ... [DEPS ...] [LABELS ...])
function(ace_add_tests module)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  set(target ace_${module}_tests)
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} GTest::gmock GTest::gtest GTest::gtest_main
                        ace_build_flags)
  target_compile_definitions(${target} PRIVATE ACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             ACE_BINARY_DIR="${CMAKE_BINARY_DIR}")
  include(GoogleTest)
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS "${module};${ARG_LABELS}" TIMEOUT 300)
endfunction()

# ace_add_vm_test(<name> <test target> <gtest filter> <labels>): runs the test binary's matching
# tests in the QEMU VM with Debian's kernel and vcan (tools/can_vm.sh, docs/can.md), with
# ACE_REQUIRE_VCAN set so that a missing vcan fails rather than skips; skipped (77) where QEMU or
# the kernel package cannot be had. The Release tree only: one run is enough, and the VM is slow.
function(ace_add_vm_test name target filter labels)
  if(ACE_SANITIZE)
    return()
  endif()
  add_test(NAME CanVm.${name}
           COMMAND ${PROJECT_SOURCE_DIR}/tools/can_vm.sh $<TARGET_FILE:${target}>
                   --gtest_filter=${filter})
  set_tests_properties(CanVm.${name} PROPERTIES
                       LABELS "${labels};vm" SKIP_RETURN_CODE 77 TIMEOUT 900
                       ENVIRONMENT "ACE_VM_DIR=${CMAKE_BINARY_DIR}/can-vm;ACEVM_ENV=ACE_REQUIRE_VCAN;ACE_REQUIRE_VCAN=1;ACEVM_LOG=${CMAKE_BINARY_DIR}/can-vm/console-${name}.log")
endfunction()
