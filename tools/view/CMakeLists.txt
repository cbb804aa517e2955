# vfkit_view: the scene, the page and the local HTTP server of `vfkit view`, linked into the
# program. The page's script (web/src/main.js and three.js from the npm registry, pinned by
# web/package-lock.json, installed by tools/install_deps.sh with `npm ci`) is bundled by
# esbuild and embedded in the program, so the page needs no file or network at run time.
set(web ${CMAKE_CURRENT_SOURCE_DIR}/web)
find_program(VFKIT_NODE node)
if(NOT VFKIT_NODE OR NOT EXISTS ${web}/node_modules/three/package.json
   OR NOT EXISTS ${web}/node_modules/esbuild/package.json)
  message(STATUS "vfkit: Node.js or tools/view/web/node_modules missing (tools/install_deps.sh "
                 "installs them); no `vfkit view`")
  set(VFKIT_HAVE_VIEW OFF PARENT_SCOPE)
  return()
endif()
set(VFKIT_HAVE_VIEW ON PARENT_SCOPE)

set(bundle ${CMAKE_CURRENT_BINARY_DIR}/app.js)
set(assets ${CMAKE_CURRENT_BINARY_DIR}/view_assets.cpp)
add_custom_command(OUTPUT ${bundle}
  COMMAND ${VFKIT_NODE} ${web}/build.mjs ${bundle}
  DEPENDS ${web}/build.mjs ${web}/src/main.js ${web}/package-lock.json
  COMMENT "Bundling the page of vfkit view (esbuild)" VERBATIM)
add_custom_command(OUTPUT ${assets}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/embed.py ${web}/index.html ${bundle}
          ${assets}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/embed.py ${web}/index.html ${bundle}
  COMMENT "Embedding the page of vfkit view" VERBATIM)

add_library(vfkit_view STATIC scene.cpp page.cpp http_server.cpp live_view.cpp ${assets})
target_include_directories(vfkit_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(urdfdom REQUIRED)
target_link_libraries(vfkit_view PUBLIC vfkit::core
                                 PRIVATE Boost::headers Threads::Threads urdfdom::urdfdom_model)
set_target_properties(vfkit_view PROPERTIES POSITION_INDEPENDENT_CODE ON)
