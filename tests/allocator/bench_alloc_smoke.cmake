# Runs `cellframe bench alloc --quick --json` (EXE) and checks its output: one JSON object per
# line for every strategy × SPU count of the quick run, each with the benchmark's keys, numbers
# where numbers belong, every list written (no failures, no faults) and a peak memory.
execute_process(COMMAND ${EXE} bench alloc --quick --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 60)
if(NOT "${rc}" STREQUAL "0")
  message(FATAL_ERROR "exit code ${rc}\n--- stdout ---\n${out}\n--- stderr ---\n${err}")
endif()

string(REGEX REPLACE "\n$" "" out "${out}")
string(REPLACE "\n" ";" lines "${out}")
list(LENGTH lines count)
set(expected_count 6)  # (blocks, ring, double) x SPU counts 1, 6 x one block size
if(NOT count EQUAL expected_count)
  message(FATAL_ERROR "expected ${expected_count} JSON lines, got ${count}\n${out}")
endif()

set(seen "")
foreach(line IN LISTS lines)
  foreach(key strategy spus block_size peak_bytes mem_samples stall_mean_us stall_max_us starvation_pct
              latency_mean_frames latency_max_frames claim_ns_median claim_ns_p99 timer_ns timer_ticks_per_ns
              list_failures faults)
    string(JSON value ERROR_VARIABLE error GET "${line}" ${key})
    if(error)
      message(FATAL_ERROR "line without \"${key}\": ${line}\n${error}")
    endif()
  endforeach()
  foreach(key spus block_size peak_bytes stall_mean_us stall_max_us starvation_pct latency_mean_frames
              claim_ns_median claim_ns_p99 timer_ns timer_ticks_per_ns)
    string(JSON type TYPE "${line}" ${key})
    if(NOT type STREQUAL "NUMBER")
      message(FATAL_ERROR "\"${key}\" is not a number: ${line}")
    endif()
  endforeach()
  string(JSON type TYPE "${line}" mem_samples)
  if(NOT type STREQUAL "ARRAY")
    message(FATAL_ERROR "\"mem_samples\" is not an array: ${line}")
  endif()
  string(JSON peak GET "${line}" peak_bytes)
  string(JSON failures GET "${line}" list_failures)
  string(JSON faults GET "${line}" faults)
  if(NOT peak GREATER 0 OR NOT failures EQUAL 0 OR NOT faults EQUAL 0)
    message(FATAL_ERROR "no peak memory, or lists dropped, or an RSX fault: ${line}")
  endif()
  string(JSON strategy GET "${line}" strategy)
  list(APPEND seen ${strategy})
endforeach()

foreach(strategy blocks ring double)
  list(FIND seen ${strategy} found)
  if(found EQUAL -1)
    message(FATAL_ERROR "strategy ${strategy} is missing\n${out}")
  endif()
endforeach()
