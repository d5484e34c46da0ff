# Warnings, -Werror and sanitizers for every cellframe target.
option(CELLFRAME_WERROR "Treat warnings as errors" OFF)
set(CELLFRAME_SANITIZE "" CACHE STRING "Build the whole tree with sanitizers: address | thread | undefined | address,undefined")
set_property(CACHE CELLFRAME_SANITIZE PROPERTY STRINGS "" address thread undefined "address,undefined")

add_library(cellframe_warnings INTERFACE)
target_compile_options(cellframe_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor)
if(CELLFRAME_WERROR)
  target_compile_options(cellframe_warnings INTERFACE -Werror)
endif()

string(REPLACE "," ";" _cf_sanitizers "${CELLFRAME_SANITIZE}")
foreach(_cf_san IN LISTS _cf_sanitizers)
  if(_cf_san STREQUAL "address")
    add_compile_options(-fsanitize=address -fno-omit-frame-pointer)
    add_link_options(-fsanitize=address)
  elseif(_cf_san STREQUAL "thread")
    add_compile_options(-fsanitize=thread)
    add_link_options(-fsanitize=thread)
  elseif(_cf_san STREQUAL "undefined")
    add_compile_options(-fsanitize=undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
    add_link_options(-fsanitize=undefined)
  else()
    message(FATAL_ERROR "CELLFRAME_SANITIZE: '${_cf_san}' is not address, thread or undefined")
  endif()
endforeach()

# cellframe_module(<name> [SOURCES ...] [DEPS ...]): a module library with include/<name>/ public
# headers and src/ private files. A module with no sources yet is an INTERFACE target, so the
# graph is already enforced while later issues fill it.
function(cellframe_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  if(M_SOURCES)
    add_library(cellframe_${name} STATIC ${M_SOURCES})
    target_include_directories(cellframe_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_link_libraries(cellframe_${name} PUBLIC ${M_DEPS} PRIVATE cellframe_warnings ${M_PRIVATE_DEPS})
  else()
    add_library(cellframe_${name} INTERFACE)
    target_include_directories(cellframe_${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(cellframe_${name} INTERFACE ${M_DEPS})
  endif()
  add_library(cellframe::${name} ALIAS cellframe_${name})
endfunction()
