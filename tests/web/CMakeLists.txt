# Browser tests of the studio (web/): a real `glint serve` on free loopback ports, Debian's
# Chromium driven by playwright-core (tests/web/node_modules, from package-lock.json; see
# web/README.md). Screenshots of every step go to the artifacts folder.
find_program(GLINT_NODE node REQUIRED)
# Chromium and playwright-core are not checked here: scripts/test.sh installs them, and a test
# that cannot find them fails and says so, rather than vanishing from the suite.

# The studio's curve module against core's table of d(theta) (tests/data/polar_curve_table.json),
# under node alone.
add_test(NAME web_curve_table_test
         COMMAND ${GLINT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/curve_table.test.mjs)
set_tests_properties(web_curve_table_test PROPERTIES LABELS web TIMEOUT 60)

# Single-user studio: sketch, re-sketch an arc, brush and gradient, Figure 7 from a blank
# document, light widget, what an edit redraws and the save status, accessibility.
add_test(NAME web_studio_test
         COMMAND ${GLINT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/studio.test.mjs
                 --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR}
                 --artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
# Several people: two editors, undo of one's own op, presence cursors, the view-only link,
# reconnecting.
add_test(NAME web_collab_test
         COMMAND ${GLINT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/collab.test.mjs
                 --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR}
                 --artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
# People (issue 16): each person's own selected key, the author kept across a reload, display
# names and the document's name, undo's conflict and the skip past it.
add_test(NAME web_people_test
         COMMAND ${GLINT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/people.test.mjs
                 --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR}
                 --artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
# Comfort (issue 13): every area on screen at 1280x800, 1600x1000 and 1920x1080, panes that keep
# their sizes, the wheel, gradients as objects, numbers, erase and clear, people's names and
# colours, keyboard operation and an axe-core scan, errors in plain words.
add_test(NAME web_comfort_test
         COMMAND ${GLINT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/comfort.test.mjs
                 --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR}
                 --artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
# Live direct manipulation (issue 13): a control point's, a tangent's, the wheel's and a gradient
# handle's drag stream their ops, the 3D view draws frames during the drag (counted, on the
# dragger's page and another's), the handle stays under the pointer, one undo per drag.
add_test(NAME web_drag_test
         COMMAND ${GLINT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/drag.test.mjs
                 --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR}
                 --artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
# The history panel and version compare (issues 13 and 15): versions with author and op, live;
# preview of a version over the 3D view, restore as one new version, names live on another
# page, compare with the heat map of the difference; keyboard, layout and an axe-core scan.
add_test(NAME web_history_test
         COMMAND ${GLINT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/history.test.mjs
                 --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR}
                 --artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
# Comments pinned to a look (issue 15): two editors and a reviewer; a comment written at a light,
# a view and a point appears for the others, a click moves their view, replies and resolve are
# live, and the comments survive a restart; layout and an axe-core scan.
add_test(NAME web_comments_test
         COMMAND ${GLINT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/comments.test.mjs
                 --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR}
                 --artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
# The artist's tools (issue 13): keys named from the key list (live on another page and in the
# light widget), a key added as a copy, blank or the default key, the 3D view's camera reset,
# framed and saved, the eyedropper on the colour area, the plane view and the 3D view.
add_test(NAME web_artist_tools_test
         COMMAND ${GLINT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/artist_tools.test.mjs
                 --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR}
                 --artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
set_tests_properties(web_studio_test web_collab_test web_people_test web_comfort_test web_drag_test web_artist_tools_test web_history_test web_comments_test PROPERTIES
                     LABELS web RUN_SERIAL TRUE TIMEOUT 300)

# Screenshots of each area of the studio for docs/studio.md (not a test: run it after a UI change,
# look at the pictures, commit them).
add_custom_target(docs-screenshots
  COMMAND ${GLINT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/area_screenshots.mjs
          --glint $<TARGET_FILE:glint> --source ${PROJECT_SOURCE_DIR}
          --out ${PROJECT_SOURCE_DIR}/docs/images
  DEPENDS glint
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  USES_TERMINAL
  COMMENT "Studio screenshots, one per area -> docs/images/studio-*.png")
