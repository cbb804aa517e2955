# vfkit::client: the robot side of `vfkit serve` (docs/serve.md), installed with the SDK. It
# uses the protocol codec and the UDP socket of the core.
vfkit_add_library(client SOURCES src/client.cpp)
# The Python client (standard library only) and its example, for robots driven from Python.
install(FILES python/vfkit_client.py python/example.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/vfkit/python)
