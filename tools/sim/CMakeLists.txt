# vfkit::sim: the closed-loop simulation harness of `vfkit run` (a scenario of a simulated
# user, the trace, the statistics) on top of vfkit::core, installed with the SDK. The core,
# which runs in a robot's loop, knows nothing of it.
vfkit_add_library(sim SOURCES src/runner.cpp)
