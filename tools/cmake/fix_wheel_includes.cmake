# Passed as -DCMAKE_PROJECT_INCLUDE when building rrp3_msgs against the ROS 2
# PyPI wheels. Their CMake export files keep include paths of the machine that
# built them (/opt/python/cp3XX-cp3XX/...), which makes generation fail with
# "includes non-existent path". At the end of configuration this rewrites
# those paths, on every imported target, to this machine's Python and numpy
# include directories (RRP3_PYTHON_INCLUDE, RRP3_NUMPY_INCLUDE).
# In a real ROS 2 install this file is not used.
function(rrp3_fix_wheel_includes)
  get_directory_property(_targets IMPORTED_TARGETS)
  foreach(_t IN LISTS _targets)
    get_target_property(_inc ${_t} INTERFACE_INCLUDE_DIRECTORIES)
    if(_inc AND "${_inc}" MATCHES "/opt/python/")
      set(_new "")
      foreach(_d IN LISTS _inc)
        if(_d MATCHES "^/opt/python/.*/numpy/")
          set(_d "${RRP3_NUMPY_INCLUDE}")
        elseif(_d MATCHES "^/opt/python/.*/include/python")
          set(_d "${RRP3_PYTHON_INCLUDE}")
        endif()
        list(APPEND _new "${_d}")
      endforeach()
      list(REMOVE_DUPLICATES _new)
      set_target_properties(${_t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_new}")
    endif()
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL rrp3_fix_wheel_includes)
