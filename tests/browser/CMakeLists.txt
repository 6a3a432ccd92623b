# The console in a real browser: Debian's headless chromium driven by puppeteer-core (pinned by
# package-lock.json, npm ci into the build folder) against the real rescueplan-server binary.
# The screenshot is left at <build>/tests/browser/console.png.
if(TARGET rescueplan-server)
  add_test(NAME browser_console
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/console_test.sh
      $<TARGET_FILE:rescueplan-server> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(browser_console PROPERTIES LABELS browser TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()
