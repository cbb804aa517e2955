// An ordinary shared library that happens to sit in a plugin folder.
extern "C" int not_a_plugin_function() { return 42; }
