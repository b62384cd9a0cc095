# Issue 9: the web dashboard in headless Chromium (Debian's chromium, driven
# by playwright-core from npm). Label browser; `ctest -L browser` runs the
# two setup tests first (fixture "browser"): playwright-core into
# build/tests/browser/npm (npm ci, pinned by package-lock.json) and the
# built-in classifier cached in build/tests/browser/cache. Screenshots go to
# build/tests/browser/artifacts. Exit code 77 means skipped: Chromium or
# Node.js could not be installed (deploy/install-deps warns).
set(BROWSER_DIR ${CMAKE_CURRENT_BINARY_DIR})

add_test(NAME browser_setup
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/setup.sh ${CMAKE_CURRENT_SOURCE_DIR} ${BROWSER_DIR}/npm)
set_tests_properties(browser_setup PROPERTIES LABELS browser FIXTURES_SETUP browser SKIP_RETURN_CODE 77 TIMEOUT 300)

add_test(NAME browser_models
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/models.sh $<TARGET_FILE:anchord> ${BROWSER_DIR}/cache)
set_tests_properties(browser_models PROPERTIES LABELS browser FIXTURES_SETUP browser SKIP_RETURN_CODE 77 TIMEOUT 300)

add_test(NAME browser_dashboard
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/dashboard.sh
                 --anchord $<TARGET_FILE:anchord> --web-root ${PROJECT_SOURCE_DIR}/web
                 --models ${BROWSER_DIR}/cache/models --prefix ${BROWSER_DIR}/npm
                 --artifacts ${BROWSER_DIR}/artifacts)
# Alone (RUN_SERIAL): its "anchors within 3 s of start" is a latency a
# user sees, measured on the machine as it is, not under ctest -j2's load.
set_tests_properties(browser_dashboard PROPERTIES LABELS browser FIXTURES_REQUIRED browser SKIP_RETURN_CODE 77 TIMEOUT 180
                     RUN_SERIAL TRUE)
