# Runs `cellframe bench raster --peer llvmpipe --case CASE --reps 1 --threads 2 --json` (EXE) for
# each case in CASES and checks that both sides did the same work: the peer ran (a positive
# "llvmpipe_ms" measured now), both submitted the same triangles, and llvmpipe's
# GL_SAMPLES_PASSED agrees with cellframe's zpass count within 0.5 % (the two rasterizers' edge
# rules and 4x sample positions may differ; a changed depth order, test or stencil step moves the
# count by far more: gbuffer-240k-f2b passes 921 600 samples, back to front 3 685 864). A peer
# that cannot set up GL here fails the test with its error.
foreach(case IN LISTS CASES)
  execute_process(COMMAND ${EXE} bench raster --peer llvmpipe --case ${case} --reps 1 --threads 2 --json
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 300)
  if(NOT "${rc}" STREQUAL "0")
    message(FATAL_ERROR "${case}: exit code ${rc}\n--- stdout ---\n${out}\n--- stderr ---\n${err}")
  endif()
  string(REGEX REPLACE "\n$" "" out "${out}")
  string(REPLACE "\n" ";" lines "${out}")
  list(LENGTH lines count)
  if(NOT count EQUAL 1)
    message(FATAL_ERROR "${case}: expected 1 JSON line, got ${count}\n${out}")
  endif()
  foreach(key name llvmpipe_ms ms_median triangles llvmpipe_triangles samples_passed llvmpipe_samples_passed)
    string(JSON v_${key} ERROR_VARIABLE error GET "${out}" ${key})
    if(error)
      message(FATAL_ERROR "${case}: no \"${key}\" in ${out}\n${error}")
    endif()
  endforeach()
  if(NOT v_name STREQUAL case)
    message(FATAL_ERROR "${case}: the line is for '${v_name}': ${out}")
  endif()
  if(NOT v_llvmpipe_ms GREATER 0 OR NOT v_ms_median GREATER 0)
    message(FATAL_ERROR "${case}: the peer did not run (llvmpipe_ms ${v_llvmpipe_ms}): ${out}")
  endif()
  if(NOT v_triangles EQUAL v_llvmpipe_triangles)
    message(FATAL_ERROR "${case}: triangles differ: cellframe ${v_triangles}, llvmpipe ${v_llvmpipe_triangles}")
  endif()
  if(NOT v_samples_passed GREATER 0)
    message(FATAL_ERROR "${case}: cellframe passed no samples: ${out}")
  endif()
  math(EXPR diff "${v_samples_passed} - ${v_llvmpipe_samples_passed}")
  if(diff LESS 0)
    math(EXPR diff "-(${diff})")
  endif()
  math(EXPR allowed "${v_samples_passed} / 200")
  if(diff GREATER allowed)
    message(FATAL_ERROR "${case}: samples passed differ by ${diff} (> ${allowed}, 0.5 %): "
                        "cellframe ${v_samples_passed}, llvmpipe ${v_llvmpipe_samples_passed}")
  endif()
  message(STATUS "${case}: samples cellframe ${v_samples_passed}, llvmpipe ${v_llvmpipe_samples_passed} (diff ${diff}); "
                 "triangles ${v_triangles}; ms ${v_ms_median} vs ${v_llvmpipe_ms}")
endforeach()
