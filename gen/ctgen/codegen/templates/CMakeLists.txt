cmake_minimum_required(VERSION 3.13)
project(@robot@ LANGUAGES C)

# The generated functions of @robot@ as a static library, one object per function (a
# program links only the functions it calls); a firmware or desktop project uses it with
#   add_subdirectory(path/to/@robot@)
#   target_link_libraries(my_app PRIVATE ctgen::@robot@)
# and includes "@robot@.h". No allocation, no global state; libm is the only dependency.
option(@ROBOT@_SINGLE_PRECISION "Compile @robot@ with casadi_real = float" OFF)

add_library(@robot@ STATIC@sources@)
add_library(ctgen::@robot@ ALIAS @robot@)
target_include_directories(@robot@ PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
set_target_properties(@robot@ PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
if(@ROBOT@_SINGLE_PRECISION)
  # PUBLIC: every file that includes @robot@.h must agree on the type.
  target_compile_definitions(@robot@ PUBLIC casadi_real=float)
endif()
if(NOT MSVC)
  target_link_libraries(@robot@ PUBLIC m)
endif()
