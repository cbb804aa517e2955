// References a function nobody defines: loading with RTLD_NOW must fail, with dlerror's text.
extern "C" int vfkit_test_function_that_does_not_exist();
extern "C" int call_missing() { return vfkit_test_function_that_does_not_exist(); }
