# cmdbuf: the RSX command set declared once (methods.inc, enums.inc) and its derived views:
# Method metadata, typed args, CommandWriter, the visitor decoder and the disassembler.
cellframe_module(cmdbuf
  SOURCES src/method.cpp src/writer.cpp src/gcm.cpp src/disasm.cpp
  DEPS cellframe::common)
