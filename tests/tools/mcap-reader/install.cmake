# Installs the tests' MCAP reader (package.json, package-lock.json, read.js) into DEST with `npm ci`: exactly the
# versions of the lock file, from the npm registry. Skips npm when DEST already holds this lock file's install.
# cmake -DSRC=tests/tools/mcap-reader -DDEST=<build>/tests/tools/mcap-reader -P install.cmake
foreach(f package.json package-lock.json read.js)
  configure_file(${SRC}/${f} ${DEST}/${f} COPYONLY)
endforeach()
find_program(NODE node)
if(NOT NODE)
  message(FATAL_ERROR "node not found: tools/dev deps installs nodejs and npm")
endif()
file(REMOVE ${DEST}/UNREACHABLE)  # what a previous run found says nothing about this one
file(SHA256 ${SRC}/package-lock.json lock_hash)
set(stamp ${DEST}/node_modules/.ev4wd-lock-sha256)
if(EXISTS ${stamp})
  file(READ ${stamp} installed_hash)
  if(installed_hash STREQUAL lock_hash)
    return()
  endif()
endif()
find_program(NPM npm)
if(NOT NPM)
  message(FATAL_ERROR "npm not found: tools/dev deps installs nodejs and npm")
endif()
# First ask the registry whether it answers at all (one try, bounded): a machine that reaches only Debian's archive
# may refuse, drop or answer with a proxy's error page, and none of that is the project's failure. The reader's tests
# are then skipped with the reason (UNREACHABLE, read by test_mcap), loudly.
execute_process(COMMAND ${NPM} ping --fetch-retries=0 --fetch-timeout=20000 WORKING_DIRECTORY ${DEST}
                RESULT_VARIABLE ping_rc OUTPUT_VARIABLE ping_out ERROR_VARIABLE ping_err TIMEOUT 90)
if(NOT ping_rc EQUAL 0)
  string(REGEX MATCH "npm (ERR!|error) code [A-Za-z0-9_]+" why "${ping_out}${ping_err}")
  if(NOT why)
    set(why "npm ping: ${ping_rc}")
  endif()
  file(WRITE ${DEST}/UNREACHABLE "the npm registry does not answer from this machine (${why})")
  message(FATAL_ERROR "ev4wd-skip: the npm registry does not answer from this machine (${why}): the tests that read "
                      "MCAP files with Foxglove's libraries are skipped\n${ping_out}${ping_err}")
endif()
execute_process(COMMAND ${NPM} ci --no-audit --no-fund --ignore-scripts WORKING_DIRECTORY ${DEST} RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 480)
message("${out}${err}")
if(NOT rc EQUAL 0)
  # The registry answered the ping but a download failed on the network (no route, no name, a TLS chain this
  # machine does not trust): skipped as above. Any other npm failure (a lock file that does not install, a package
  # gone) fails the fixture and every test that needs it.
  string(REGEX MATCH "(ENOTFOUND|EAI_AGAIN|ECONNREFUSED|ECONNRESET|ETIMEDOUT|ENETUNREACH|SELF_SIGNED_CERT_IN_CHAIN|UNABLE_TO_GET_ISSUER_CERT_LOCALLY|UNABLE_TO_VERIFY_LEAF_SIGNATURE|CERT_HAS_EXPIRED|DEPTH_ZERO_SELF_SIGNED_CERT)" why "${out}${err}")
  if(why)
    file(WRITE ${DEST}/UNREACHABLE "the npm registry cannot be reached from this machine (npm: ${why})")
    message(FATAL_ERROR "ev4wd-skip: the npm registry cannot be reached from this machine (npm: ${why}): the tests "
                        "that read MCAP files with Foxglove's libraries are skipped")
  endif()
  message(FATAL_ERROR "npm ci in ${DEST} failed (${rc})")
endif()
file(WRITE ${stamp} ${lock_hash})
