# `cellframe render --graph FILE.dot` writes the frame's pass graph; Graphviz's `dot` (DOT) must
# accept it and draw every pass and surface, with sizes, into an SVG.
if(NOT DOT)
  message(FATAL_ERROR "Graphviz's dot was not found at configure time (tools/setup test installs graphviz)")
endif()
set(dotFile ${WORKDIR}/render_graph/frame.dot)
file(REMOVE ${dotFile})
execute_process(COMMAND ${EXE} render --size 160x90 --msaa 2 --detail 0.1 --graph ${dotFile} --quiet --out ${WORKDIR}/render_graph
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 300)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "render --graph failed (${rc}):\n${out}${err}")
endif()
execute_process(COMMAND ${DOT} -Tsvg ${dotFile} -o ${WORKDIR}/render_graph/frame.svg
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 60)
if(NOT rc EQUAL 0 OR NOT "${err}" STREQUAL "")
  message(FATAL_ERROR "dot rejected ${dotFile} (${rc}):\n${out}${err}")
endif()
file(READ ${WORKDIR}/render_graph/frame.svg svg)
foreach(want setup geometry sky lights resolve tonemap "RT0 light accumulation" "depth, stencil" "160x90 x2 samples" "LDR")
  string(FIND "${svg}" "${want}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "the drawn graph has no '${want}'")
  endif()
endforeach()
