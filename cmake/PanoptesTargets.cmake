# panoptes_add_library(<name> SOURCES ... [PUBLIC_LINKS ...] [PRIVATE_LINKS ...])
# Creates panoptes_<name> with the alias panoptes::<name>; the project root is the include root, so
# headers are included as "core/camera/brown_conrady.h".
function(panoptes_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_LINKS;PRIVATE_LINKS" ${ARGN})
  add_library(panoptes_${name} STATIC ${ARG_SOURCES})
  add_library(panoptes::${name} ALIAS panoptes_${name})
  target_include_directories(panoptes_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(panoptes_${name} PUBLIC ${ARG_PUBLIC_LINKS} PRIVATE ${ARG_PRIVATE_LINKS})
  target_compile_options(panoptes_${name} PRIVATE -Wall -Wextra -Wno-unused-parameter)
endfunction()

# panoptes_add_test(<name> SOURCES ... LINKS ... [LABELS unit|e2e])
function(panoptes_add_test name)
  cmake_parse_arguments(ARG "" "LABELS;TIMEOUT" "SOURCES;LINKS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LINKS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    PANOPTES_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    PANOPTES_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT})
endfunction()
