// A library whose static constructor creates the file $VFKIT_TEST_MARKER_DIR/<VFKIT_TEST_MARKER>:
// the file exists exactly when something opened the library, which the plugin registry must
// not do to a library nobody asked for.
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

struct LeaveMarker {
  LeaveMarker() {
    const char* dir = std::getenv("VFKIT_TEST_MARKER_DIR");
    if (dir == nullptr) return;
    const std::string path = std::string(dir) + "/" + VFKIT_TEST_MARKER;
    if (std::FILE* f = std::fopen(path.c_str(), "w")) {
      std::fputs("opened\n", f);
      std::fclose(f);
    }
  }
};

const LeaveMarker marker;

}  // namespace
