cellframe_module(common
  SOURCES src/check.cpp src/error.cpp src/trace.cpp
  DEPS Threads::Threads
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
