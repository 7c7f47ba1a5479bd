# granpipe_add_plugin(NAME SOURCES src...)
#
# Builds a granpipe measure plugin: a MODULE library named granpipe_<NAME>.so that links
# only the SDK (granpipe::sdk) and exports only its entry symbol. Used in-tree and, through
# find_package(granpipe), by out-of-tree plugins. In-tree plugins land in the build tree's
# plugins/ folder (GRANPIPE_PLUGIN_OUTPUT_DIR) and install into the plugin directory.
function(granpipe_add_plugin name)
  cmake_parse_arguments(ARG "" "" "SOURCES" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "granpipe_add_plugin(${name}): SOURCES is required")
  endif()
  add_library(${name} MODULE ${ARG_SOURCES})
  if(TARGET granpipe::sdk)
    target_link_libraries(${name} PRIVATE granpipe::sdk)
  else()
    target_link_libraries(${name} PRIVATE granpipe_sdk)
  endif()
  set_target_properties(${name} PROPERTIES
    PREFIX ""
    OUTPUT_NAME "granpipe_${name}"
    CXX_STANDARD 20
    CXX_STANDARD_REQUIRED ON
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  if(DEFINED GRANPIPE_PLUGIN_OUTPUT_DIR)
    set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${GRANPIPE_PLUGIN_OUTPUT_DIR}")
  endif()
  if(DEFINED GRANPIPE_INSTALL_PLUGIN_DIR AND PROJECT_NAME STREQUAL "granpipe")
    install(TARGETS ${name} LIBRARY DESTINATION ${GRANPIPE_INSTALL_PLUGIN_DIR})
  endif()
endfunction()
