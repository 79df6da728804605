# CMAKE_PROJECT_INCLUDE of the pip set-up's interface builds (tools/build_interfaces.py).
#
# The PyPI ROS 2 wheels export their *__rosidl_generator_py targets with the include
# directories of the machine that built them (/opt/python/cp311-cp311/include/python3.11 and
# its numpy), which do not exist here: CMake refuses an imported target with a missing
# include directory.  At the end of the package's configuration, every imported target's
# missing include directories are dropped (rosidl_generator_py adds this interpreter's
# Python and NumPy include directories itself).  Nothing else changes: in a ROS install the
# packages build without this file.
function(_shroudfan_drop_missing_includes)
  get_property(_targets DIRECTORY "${CMAKE_SOURCE_DIR}" PROPERTY IMPORTED_TARGETS)
  foreach(_t IN LISTS _targets)
    get_target_property(_dirs ${_t} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT _dirs)
      continue()
    endif()
    set(_kept "")
    foreach(_d IN LISTS _dirs)
      if(_d MATCHES "^\\$<" OR EXISTS "${_d}")
        list(APPEND _kept "${_d}")
      endif()
    endforeach()
    if(NOT "${_kept}" STREQUAL "${_dirs}")
      set_target_properties(${_t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
    endif()
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL _shroudfan_drop_missing_includes)
