vfkit_add_plugin(stay_inside_cylinder KIND primitive SOURCES stay_inside_cylinder.cpp
                 TEST stay_inside_cylinder_test.cpp)
