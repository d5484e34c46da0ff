# A glTF of 5,000 nodes, each its own box and material (tests/app/many_boxes_gltf.py): the frame's
# display lists are several times longer than the fenced blocks' pool. With the defaults (fenced
# blocks, 6 SPUs) it must render — before the guarantee of progress it hung until the claim
# watchdog — and give the same image as the double buffer.
execute_process(COMMAND python3 ${SRC}/tests/app/many_boxes_gltf.py ${WORKDIR}/many_boxes.gltf 5000 RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cannot write the 5,000-box glTF (${rc})")
endif()
set(hashes "")
foreach(alloc blocks double)
  execute_process(COMMAND ${EXE} render --scene ${WORKDIR}/many_boxes.gltf --size 160x90 --allocator ${alloc}
                          --out ${WORKDIR}/render_many_${alloc} --json --quiet
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "render --allocator ${alloc} of 5,000 boxes failed (${rc}):\n${err}")
  endif()
  string(JSON image GET "${out}" image_hash)
  string(JSON chunks GET "${out}" chunks)
  message(STATUS "${alloc}: image ${image}, ${chunks} chunks")
  list(APPEND hashes "${image}")
endforeach()
list(REMOVE_DUPLICATES hashes)
list(LENGTH hashes n)
if(NOT n EQUAL 1)
  message(FATAL_ERROR "fenced blocks and the double buffer give different images: ${hashes}")
endif()
